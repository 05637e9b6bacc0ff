#include "output/compare.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <array>
#include <set>
#include <sstream>

#include <fmt/ranges.h>

#include <fmt/format.h>

#include "error.hpp"
#include "numbers.hpp"
#include "output/output.hpp"

namespace uampc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The figures of one statistic as Markdown (below format_comparison_md).
std::string figures_md(const Comparison& c, const std::string& stat, bool one_trial);
// The one-draw figures as Markdown (after them).
std::string one_draw_md(const Comparison& c);

double to_number(const std::string& s) {
  const auto v = parse_real(s);
  return v ? *v : kNaN;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string num(double x, int digits = 1) {
  return std::isfinite(x) ? fmt::format("{:.{}f}", x, digits) : std::string("-");
}

// Rows of one group (e.g. one trajectory and Q), keyed by the group's free variable.
template <typename Key, typename Select>
std::map<Key, std::map<double, const ComparisonRow*>> group(const std::vector<ComparisonRow>& rows,
                                                            Select select) {
  std::map<Key, std::map<double, const ComparisonRow*>> g;
  for (const auto& r : rows) {
    auto [key, x] = select(r);
    if (std::isfinite(x)) g[key][x] = &r;
  }
  return g;
}

struct Tally {
  int holds = 0, total = 0;
  std::string text(const char* what) const {
    return total == 0 ? std::string("not applicable (no such rows)")
                      : fmt::format("{} of {} {}", holds, total, what);
  }
  bool all() const { return total > 0 && holds == total; }
};

Verdict verdict_every_row(const std::vector<ComparisonRow>& rows) {
  Tally ours, paper, sure;
  for (const auto& r : rows) {
    ++ours.total;
    ours.holds += r.bhu < r.nbhu;
    if (r.trials > 1) {
      ++sure.total;
      sure.holds += r.gap_ci_lo > 0.0;
    }
    if (r.paper) {
      ++paper.total;
      paper.holds += r.paper->bhu < r.paper->nbhu;
    }
  }
  Verdict v{"(1) BHU costs less than N-BHU in every row", ours.text("rows"), paper.text("rows"),
            ours.all(), paper.all()};
  if (sure.total > 0)
    v.ours += fmt::format("; the 95% CI of the paired gap excludes 0 in {} of {}", sure.holds, sure.total);
  return v;
}

// Claims (2) and (3): the cost moves in one direction along one variable within groups.
template <typename Select>
Verdict verdict_monotone(const std::vector<ComparisonRow>& rows, const std::string& claim,
                         Select select, bool rising) {
  Tally ours, paper;
  for (const auto& [key, series] : group<std::string>(rows, select)) {
    if (series.size() < 2) continue;
    for (int c = 0; c < 2; ++c) {  // bhu, nbhu
      bool ok = true, ok_paper = true, have_paper = true;
      const ComparisonRow* prev = nullptr;
      for (const auto& [x, r] : series) {
        if (prev) {
          const double a = c == 0 ? prev->bhu : prev->nbhu, b = c == 0 ? r->bhu : r->nbhu;
          ok = ok && (rising ? b > a : b < a);
          if (prev->paper && r->paper) {
            const double pa = c == 0 ? prev->paper->bhu : prev->paper->nbhu;
            const double pb = c == 0 ? r->paper->bhu : r->paper->nbhu;
            ok_paper = ok_paper && (rising ? pb > pa : pb < pa);
          } else {
            have_paper = false;
          }
        }
        prev = r;
      }
      ++ours.total;
      ours.holds += ok;
      if (have_paper) {
        ++paper.total;
        paper.holds += ok_paper;
      }
    }
  }
  return Verdict{claim, ours.text("series (controller x group)"), paper.text("series (controller x group)"),
                 ours.all(), paper.all()};
}

Verdict verdict_gap(const std::vector<ComparisonRow>& rows) {
  // Mean gap nbhu - bhu by Q and by q, ours and the paper's.
  std::map<double, std::pair<double, int>> byQ, byq, pQ, pq;
  for (const auto& r : rows) {
    const double g = r.nbhu - r.bhu;
    auto add = [](auto& m, double k, double v) {
      auto& e = m[k];
      e.first += v;
      ++e.second;
    };
    if (std::isfinite(r.Qv)) add(byQ, r.Qv, g);
    if (std::isfinite(r.qv)) add(byq, r.qv, g);
    if (r.paper) {
      add(pQ, r.paper->Q, r.paper->nbhu - r.paper->bhu);
      add(pq, r.paper->q, r.paper->nbhu - r.paper->bhu);
    }
  }
  auto describe = [](const auto& m, const char* name) {
    std::vector<std::string> parts;
    for (const auto& [k, e] : m) parts.push_back(fmt::format("{}={}: {}", name, k, num(e.first / e.second)));
    return fmt::format("{}", fmt::join(parts, ", "));
  };
  auto text = [&](const auto& mq, const auto& mQ) {
    if (mq.empty() && mQ.empty()) return std::string("not applicable");
    return fmt::format("mean gap by q [{}]; by Q [{}]", describe(mq, "q"), describe(mQ, "Q"));
  };
  auto grows = [](const auto& m) {
    if (m.size() < 2) return false;
    double prev = -std::numeric_limits<double>::infinity();
    for (const auto& [k, e] : m) {
      const double g = e.first / e.second;
      if (!(g > prev)) return false;
      prev = g;
    }
    return true;
  };
  return Verdict{"(4) the gap nbhu - bhu (grows with q and with Q?)", text(byq, byQ), text(pq, pQ),
                 grows(byq) && grows(byQ), grows(pq) && grows(pQ)};
}

// ---- Error figures --------------------------------------------------------------------

// A row's two costs under one statistic, ours and the paper's.
struct Pair {
  double bhu, nbhu;
};
Pair ours_of(const ComparisonRow& r, bool median) {
  return median ? Pair{r.bhu_median, r.nbhu_median} : Pair{r.bhu, r.nbhu};
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

// ln(a / b) when both are positive and finite, else nothing.
std::optional<double> log_ratio(double a, double b) {
  if (!(a > 0.0) || !(b > 0.0) || !std::isfinite(a) || !std::isfinite(b)) return std::nullopt;
  return std::log(a / b);
}

// Least-squares slope of y in x with one intercept per series: sum (x - xbar_s)(y - ybar_s)
// / sum (x - xbar_s)^2 over the series s. NaN without spread in x.
double pooled_slope(const std::vector<std::vector<std::pair<double, double>>>& series) {
  double sxy = 0.0, sxx = 0.0;
  for (const auto& s : series) {
    if (s.size() < 2) continue;
    double xb = 0.0, yb = 0.0;
    for (const auto& [x, y] : s) xb += x, yb += y;
    xb /= static_cast<double>(s.size());
    yb /= static_cast<double>(s.size());
    for (const auto& [x, y] : s) sxy += (x - xb) * (y - yb), sxx += (x - xb) * (x - xb);
  }
  return sxx > 0.0 ? sxy / sxx : kNaN;
}

void add_figures(Comparison& c, bool median) {
  const std::string stat = median ? "median" : "mean";
  auto push = [&](std::string figure, std::string controller, std::string trajectory, std::string Q,
                  std::string q, double ours, double paper, int n) {
    c.figures.push_back(Figure{stat, std::move(figure), std::move(controller), std::move(trajectory),
                               std::move(Q), std::move(q), ours, paper, n});
  };

  // E36, E_BHU, E_NBHU, E18 over the rows matched with the paper.
  std::vector<double> eb, en, er;
  for (const auto& r : c.rows) {
    if (!r.paper) continue;
    const Pair o = ours_of(r, median);
    if (auto l = log_ratio(o.bhu, r.paper->bhu)) eb.push_back(*l);
    if (auto l = log_ratio(o.nbhu, r.paper->nbhu)) en.push_back(*l);
    if (auto l = log_ratio(o.nbhu / o.bhu, r.paper->nbhu / r.paper->bhu)) er.push_back(*l);
  }
  std::vector<double> all = eb;
  all.insert(all.end(), en.begin(), en.end());
  push("E36", "", "", "", "", rms(all), kNaN, static_cast<int>(all.size()));
  push("E_BHU", "bhu", "", "", "", rms(eb), kNaN, static_cast<int>(eb.size()));
  push("E_NBHU", "nbhu", "", "", "", rms(en), kNaN, static_cast<int>(en.size()));
  push("E18", "", "", "", "", rms(er), kNaN, static_cast<int>(er.size()));

  // Series along q: one per (trajectory, Q), in row order of first appearance.
  struct Series {
    std::string trajectory, Q;
    double Qv;
    std::vector<const ComparisonRow*> rows;  // ascending q
  };
  std::vector<Series> series;
  for (const auto& r : c.rows) {
    if (!std::isfinite(r.qv)) continue;
    auto it = std::find_if(series.begin(), series.end(),
                           [&](const Series& s) { return s.trajectory == r.trajectory && s.Q == r.Q; });
    if (it == series.end()) it = series.insert(series.end(), Series{r.trajectory, r.Q, r.Qv, {}});
    it->rows.push_back(&r);
  }
  for (auto& s : series)
    std::stable_sort(s.rows.begin(), s.rows.end(),
                     [](const ComparisonRow* a, const ComparisonRow* b) { return a->qv < b->qv; });

  // q-slopes per series, then pooled per (controller, Q).
  for (const char* controller : {"bhu", "nbhu"}) {
    const bool b = controller == std::string("bhu");
    std::map<std::string, std::pair<std::vector<std::vector<std::pair<double, double>>>,
                                    std::vector<std::vector<std::pair<double, double>>>>>
        byQ;  // Q -> (ours, paper) series
    std::vector<std::string> Q_order;
    for (const auto& s : series) {
      std::vector<std::pair<double, double>> ours, paper;
      bool have_paper = true;
      for (const ComparisonRow* r : s.rows) {
        const Pair o = ours_of(*r, median);
        ours.emplace_back(r->qv, b ? o.bhu : o.nbhu);
        if (r->paper)
          paper.emplace_back(r->qv, b ? r->paper->bhu : r->paper->nbhu);
        else
          have_paper = false;
      }
      if (ours.size() < 2) continue;
      if (!have_paper) paper.clear();
      push("q_slope", controller, s.trajectory, s.Q, "", pooled_slope({ours}),
           paper.empty() ? kNaN : pooled_slope({paper}), static_cast<int>(ours.size()));
      if (!byQ.count(s.Q)) Q_order.push_back(s.Q);
      auto& e = byQ[s.Q];
      e.first.push_back(ours);
      if (!paper.empty()) e.second.push_back(paper);
    }
    for (const auto& Q : Q_order) {
      const auto& e = byQ[Q];
      const bool paper_complete = e.second.size() == e.first.size();
      push("q_slope", controller, "", Q, "", pooled_slope(e.first), paper_complete ? pooled_slope(e.second) : kNaN,
           static_cast<int>(e.first.size()));
    }
  }

  // The gap N-BHU - BHU averaged over rows by q and by Q.
  auto gap_by = [&](const char* figure, auto key_of, auto value_of) {
    std::vector<std::string> order;
    std::map<std::string, std::array<double, 4>> acc;  // ours sum, n, paper sum, paper n
    for (const auto& r : c.rows) {
      const std::string k = key_of(r);
      if (!acc.count(k)) order.push_back(k), acc[k] = {0, 0, 0, 0};
      const Pair o = ours_of(r, median);
      auto& a = acc[k];
      a[0] += o.nbhu - o.bhu, a[1] += 1;
      if (r.paper) a[2] += r.paper->nbhu - r.paper->bhu, a[3] += 1;
    }
    std::sort(order.begin(), order.end(), [&](const std::string& a, const std::string& b) {
      return value_of(a) < value_of(b);
    });
    for (const auto& k : order) {
      const auto& a = acc[k];
      const bool q_axis = figure == std::string("gap_by_q");
      push(figure, "", "", q_axis ? "" : k, q_axis ? k : "", a[0] / a[1], a[3] == a[1] ? a[2] / a[3] : kNaN,
           static_cast<int>(a[1]));
    }
  };
  gap_by("gap_by_q", [](const ComparisonRow& r) { return r.q; }, [](const std::string& k) { return to_number(k); });
  gap_by("gap_by_Q", [](const ComparisonRow& r) { return r.Q; }, [](const std::string& k) { return to_number(k); });

  // Does the gap rise with q within each (trajectory, Q) series?
  int grows = 0, grows_paper = 0, counted = 0;
  bool paper_all = true;
  for (const auto& s : series) {
    if (s.rows.size() < 2) continue;
    bool ok = true, ok_paper = true, have_paper = true;
    for (std::size_t i = 1; i < s.rows.size(); ++i) {
      const Pair a = ours_of(*s.rows[i - 1], median), b = ours_of(*s.rows[i], median);
      ok = ok && (b.nbhu - b.bhu > a.nbhu - a.bhu);
      const auto& pa = s.rows[i - 1]->paper;
      const auto& pb = s.rows[i]->paper;
      if (pa && pb)
        ok_paper = ok_paper && (pb->nbhu - pb->bhu > pa->nbhu - pa->bhu);
      else
        have_paper = false;
    }
    ++counted;
    grows += ok;
    grows_paper += have_paper && ok_paper;
    paper_all = paper_all && have_paper;
    push("gap_grows_with_q", "", s.trajectory, s.Q, "", ok ? 1.0 : 0.0,
         have_paper ? (ok_paper ? 1.0 : 0.0) : kNaN, static_cast<int>(s.rows.size()));
  }
  push("gap_grows_with_q", "", "", "", "", grows, paper_all ? grows_paper : kNaN, counted);
}

// Claim (5), from the conclusion (section V): BHU tracks better and spends less energy
// than N-BHU. Per row and in total (the sums over rows), on the rows' tracking and effort
// fields. Table I has no breakdown, so the paper's side cannot be checked.
Verdict verdict_parts(const std::vector<ComparisonRow>& rows) {
  Tally tracking, effort, sure_t, sure_u;
  double tb = 0, tn = 0, ub = 0, un = 0;
  for (const auto& r : rows) {
    if (!std::isfinite(r.bhu_tracking) || !std::isfinite(r.nbhu_tracking)) continue;
    ++tracking.total, ++effort.total;
    tracking.holds += r.bhu_tracking < r.nbhu_tracking;
    effort.holds += r.bhu_effort < r.nbhu_effort;
    tb += r.bhu_tracking, tn += r.nbhu_tracking, ub += r.bhu_effort, un += r.nbhu_effort;
    if (r.trials > 1) {
      ++sure_t.total, ++sure_u.total;
      sure_t.holds += r.tracking_gap_ci.lo > 0.0;  // of nbhu - bhu
      sure_u.holds += r.effort_gap_ci.lo > 0.0;
    }
  }
  Verdict v{"(5) BHU has lower tracking cost and lower effort than N-BHU",
            "not applicable (no outcomes)", "claimed in section V; Table I does not break the cost down", false, false,
            false};
  if (tracking.total == 0) return v;
  v.ours = fmt::format("tracking lower in {}, effort lower in {}; in total tracking {} vs {}, effort {} vs {}",
                       tracking.text("rows"), effort.text("rows"), num(tb), num(tn), num(ub), num(un));
  if (sure_t.total > 0)
    v.ours += fmt::format("; the 95% CI of the paired difference is above 0 in {} of {} rows (tracking), {} of {} (effort)",
                          sure_t.holds, sure_t.total, sure_u.holds, sure_u.total);
  v.holds_ours = tracking.all() && effort.all() && tb < tn && ub < un;
  return v;
}

// The paper's claims judged on the rows' bhu / nbhu (and part) fields.
std::vector<Verdict> verdicts(const std::vector<ComparisonRow>& rows) {
  std::vector<Verdict> v;
  v.push_back(verdict_every_row(rows));
  v.push_back(verdict_monotone(
      rows, "(2) the cost rises with q for both controllers",
      [](const ComparisonRow& r) { return std::pair{r.trajectory + "|" + r.Q, r.qv}; }, true));
  v.push_back(verdict_monotone(
      rows, "(3) Q = 5000 costs less than Q = 10000",
      [](const ComparisonRow& r) { return std::pair{r.trajectory + "|" + r.q, r.Qv}; }, true));
  v.push_back(verdict_gap(rows));
  v.push_back(verdict_parts(rows));
  return v;
}

}  // namespace

const Figure* find_figure(const Comparison& c, const std::string& statistic, const std::string& figure,
                          const std::string& controller, const std::string& trajectory, const std::string& Q,
                          const std::string& q) {
  for (const auto& f : c.figures)
    if (f.statistic == statistic && f.figure == figure && f.controller == controller &&
        f.trajectory == trajectory && f.Q == Q && f.q == q)
      return &f;
  return nullptr;
}

std::vector<ReferenceRow> read_reference_table(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw usage_error("{}: cannot read the reference table (missing file?)", file.string());
  std::string line;
  int n = 0;
  if (!std::getline(in, line) || (++n, line != "trajectory,Q,q,bhu,nbhu"))
    throw usage_error("{}:1: a reference table starts with the header 'trajectory,Q,q,bhu,nbhu'",
                      file.string());
  std::vector<ReferenceRow> rows;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const auto cells = split_csv(line);
    ReferenceRow r;
    if (cells.size() != 5)
      throw usage_error("{}:{}: expected 5 fields (trajectory,Q,q,bhu,nbhu), got {}", file.string(), n,
                        cells.size());
    r.trajectory = cells[0];
    double* fields[] = {&r.Q, &r.q, &r.bhu, &r.nbhu};
    for (int i = 0; i < 4; ++i) {
      *fields[i] = to_number(cells[static_cast<std::size_t>(i + 1)]);
      if (!std::isfinite(*fields[i]))
        throw usage_error("{}:{}: field {} must be a finite number, got '{}'", file.string(), n, i + 2,
                          cells[static_cast<std::size_t>(i + 1)]);
    }
    rows.push_back(r);
  }
  return rows;
}

void check_comparable(const Table& table) {
  for (std::size_t j = 3; j < table.label_header.size(); ++j) {
    std::vector<std::string> values;
    for (const auto& row : table.rows)
      if (std::find(values.begin(), values.end(), row.labels[j]) == values.end()) values.push_back(row.labels[j]);
    if (values.size() < 2) continue;
    const std::string& key = table.label_header[j];
    throw usage_error("output.reference: the comparison with a published table takes one row per trajectory, Q and "
                      "q, but this grid also sweeps {} ({} values: {}), and its rows would be mixed; compare one "
                      "value at a time (--set {}=VALUE) or leave output.reference out",
                      key, values.size(), fmt::join(values, ", "), key);
  }
}

Comparison compare_with_reference(const Table& table, const std::vector<ReferenceRow>& reference) {
  check_comparable(table);
  Comparison c;
  // The paper's N-BHU column is our baseline; its BHU column the first controller compared
  // with it (file order). Tables without a compared controller have nothing to compare.
  if (table.controllers.size() < 2)
    throw usage_error("output.reference: the comparison with a published table needs a controller besides the "
                      "baseline '{}'",
                      table.controllers.empty() ? "" : table.controllers[table.baseline]);
  c.controller = table.controllers[table.rows.empty() ? 0 : table.rows.front().stats.others.front()];
  c.baseline = table.controllers[table.baseline];
  for (const auto& row : table.rows) {
    ComparisonRow r;
    r.trajectory = row.labels[0];
    r.Q = row.labels[1];
    r.q = row.labels[2];
    r.Qv = to_number(r.Q);
    r.qv = to_number(r.q);
    const PointStats& st = row.stats;
    r.bhu = st.cost[st.others.front()].mean;
    r.nbhu = st.cost[st.baseline].mean;
    r.bhu_median = st.cost_q[st.others.front()].quantile(0.5);
    r.nbhu_median = st.cost_q[st.baseline].quantile(0.5);
    r.trials = st.trials();
    // Parts exist only for trials added with their outcomes.
    if (!st.parts.empty() && st.parts[st.baseline][0].stats.n == st.trials() && st.trials() > 0) {
      const auto& b = st.parts[st.others.front()];
      const auto& n = st.parts[st.baseline];
      const auto t = static_cast<std::size_t>(Part::tracking), u = static_cast<std::size_t>(Part::effort);
      r.bhu_tracking = b[t].stats.mean, r.nbhu_tracking = n[t].stats.mean;
      r.bhu_effort = b[u].stats.mean, r.nbhu_effort = n[u].stats.mean;
      r.bhu_tracking_median = b[t].quantiles.quantile(0.5), r.nbhu_tracking_median = n[t].quantiles.quantile(0.5);
      r.bhu_effort_median = b[u].quantiles.quantile(0.5), r.nbhu_effort_median = n[u].quantiles.quantile(0.5);
      r.tracking_gap_ci = confidence95(st.part_diff.front()[t]);
      r.effort_gap_ci = confidence95(st.part_diff.front()[u]);
    } else {
      r.bhu_tracking = r.nbhu_tracking = r.bhu_effort = r.nbhu_effort = kNaN;
      r.bhu_tracking_median = r.nbhu_tracking_median = r.bhu_effort_median = r.nbhu_effort_median = kNaN;
      r.tracking_gap_ci = r.effort_gap_ci = Interval{kNaN, kNaN};
    }
    const Interval ci = confidence95(st.diff.front());
    r.gap_ci_lo = ci.lo;
    r.gap_ci_hi = ci.hi;
    for (const auto& p : reference)
      if (p.trajectory == r.trajectory && p.Q == r.Qv && p.q == r.qv) r.paper = p;
    c.rows.push_back(r);
  }
  c.verdicts = verdicts(c.rows);
  add_figures(c, true);
  add_figures(c, false);
  // The verdicts as figures too (1 holds, 0 does not), so a script reads every result of a
  // comparison from one file: on the means (those of comparison.md) and on the medians.
  std::vector<ComparisonRow> medians = c.rows;
  for (auto& r : medians) {
    r.bhu = r.bhu_median, r.nbhu = r.nbhu_median;
    r.bhu_tracking = r.bhu_tracking_median, r.nbhu_tracking = r.nbhu_tracking_median;
    r.bhu_effort = r.bhu_effort_median, r.nbhu_effort = r.nbhu_effort_median;
  }
  for (const auto& [stat, vs] : {std::pair{"median", verdicts(medians)}, std::pair{"mean", c.verdicts}})
    for (std::size_t i = 0; i < vs.size(); ++i)
      c.figures.push_back(Figure{stat, fmt::format("claim_{}", i + 1), "", "", "", "", vs[i].holds_ours ? 1.0 : 0.0,
                                 !vs[i].paper_checkable ? kNaN : vs[i].holds_paper ? 1.0 : 0.0, 1});
  return c;
}

// ---- One draw -------------------------------------------------------------------------

namespace {

// The records of CSV text (RFC 4180: a quoted cell may hold commas, doubled quotes and
// line breaks), each as its cells.
std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string cell;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (quoted) {
      if (ch != '"') cell += ch;
      else if (i + 1 < text.size() && text[i + 1] == '"') cell += '"', ++i;
      else quoted = false;
    } else if (ch == '"') {
      quoted = true, any = true;
    } else if (ch == ',') {
      row.push_back(std::move(cell)), cell.clear(), any = true;
    } else if (ch == '\n') {
      row.push_back(std::move(cell)), cell.clear();
      rows.push_back(std::move(row)), row.clear(), any = false;
    } else if (ch != '\r') {
      cell += ch, any = true;
    }
  }
  if (any) row.push_back(std::move(cell)), rows.push_back(std::move(row));
  return rows;
}

// Wilson's score interval (95%) of a binomial fraction k / n; k may hold halves (ties).
Interval wilson95(double k, double n) {
  if (!(n > 0)) return Interval{kNaN, kNaN};
  constexpr double z = 1.959963984540054;
  const double p = k / n, z2n = z * z / n;
  const double centre = (p + z2n / 2) / (1 + z2n);
  const double half = z / (1 + z2n) * std::sqrt(p * (1 - p) / n + z2n / (4 * n));
  // At k = 0 (k = n) the bound is exactly 0 (1); rounding would leave a trace.
  return Interval{k <= 0 ? 0.0 : std::max(0.0, centre - half), k >= n ? 1.0 : std::min(1.0, centre + half)};
}

// Below-count of x among v, ties counting one half (NaN values left out), and the count.
std::pair<double, double> rank_of(double x, const std::vector<double>& v) {
  double below = 0, n = 0;
  for (double y : v) {
    if (std::isnan(y)) continue;
    ++n;
    below += y < x ? 1.0 : y == x ? 0.5 : 0.0;
  }
  return {below, n};
}

}  // namespace

std::vector<TrialPair> read_trial_pairs(const Table& table, const Comparison& c, const std::string& trials_csv) {
  const auto index = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(table.controllers.begin(), table.controllers.end(), name) -
                                    table.controllers.begin());
  };
  const std::size_t labels = table.label_header.size();
  const std::size_t b = 2 + labels + index(c.controller), n = 2 + labels + index(c.baseline);
  const auto rows = csv_rows(trials_csv);
  std::vector<TrialPair> out;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const auto cell_integer = [&](std::size_t j) -> long long {
      const auto v = j < r.size() ? parse_integer<long long>(r[j]) : std::nullopt;
      return v ? *v : -1;
    };
    const long long point = cell_integer(0), trial = cell_integer(1 + labels);
    const double cb = r.size() > b ? to_number(r[b]) : kNaN, cn = r.size() > n ? to_number(r[n]) : kNaN;
    if (point < 0 || trial < 0 || static_cast<std::size_t>(point) >= table.rows.size() || std::isnan(cb) ||
        std::isnan(cn))
      throw run_error("trials.csv: record {} is not a trial row of this table (point, {} labels, trial, the costs "
                      "of {} and {})",
                      i + 1, labels, c.controller, c.baseline);
    out.push_back(TrialPair{static_cast<int>(point), static_cast<int>(trial), cb, cn});
  }
  return out;
}

void add_one_draw_figures(Comparison& c, const std::vector<TrialPair>& trials) {
  // The grid points the paper holds, and per point each trial's costs by trial index.
  std::vector<std::size_t> matched;
  for (std::size_t i = 0; i < c.rows.size(); ++i)
    if (c.rows[i].paper) matched.push_back(i);
  c.one_draw_trials = 0;
  if (matched.empty()) {
    c.one_draw_note = "no grid point of the run is in the published table";
    return;
  }
  std::vector<std::map<int, std::pair<double, double>>> by_point(c.rows.size());
  for (const auto& t : trials)
    if (t.point >= 0 && static_cast<std::size_t>(t.point) < c.rows.size()) by_point[t.point][t.trial] = {t.bhu, t.nbhu};
  std::vector<int> common;
  for (const auto& [k, v] : by_point[matched.front()]) {
    (void)v;
    if (std::all_of(matched.begin(), matched.end(), [&](std::size_t i) { return by_point[i].count(k) > 0; }))
      common.push_back(k);
  }
  const int N = static_cast<int>(common.size());
  if (N < kOneDrawMinTrials) {
    c.one_draw_note = fmt::format("{} one-trial tables (trial indices present at every grid point of the paper's); "
                                  "they need at least {}",
                                  N, kOneDrawMinTrials);
    return;
  }
  c.one_draw_trials = N;
  c.one_draw_note.clear();
  auto push = [&](const std::string& figure, const std::string& controller, const ComparisonRow* r, double ours,
                  Interval ci, double paper, int n) {
    const std::string t = r ? r->trajectory : "", Q = r ? r->Q : "", q = r ? r->q : "";
    c.figures.push_back(Figure{"one_draw", figure, controller, t, Q, q, ours, paper, n});
    c.figures.push_back(Figure{"one_draw_ci95_lo", figure, controller, t, Q, q, ci.lo, paper, n});
    c.figures.push_back(Figure{"one_draw_ci95_hi", figure, controller, t, Q, q, ci.hi, paper, n});
  };
  auto fraction = [&](const std::string& figure, double k, double paper) {
    const Interval w = wilson95(k, N);
    push(figure, "", nullptr, k / N, w, paper, N);
  };

  // Per cell: the percentile of the paper's value among the one-trial values.
  // Cells beyond the band below and above, and those whose interval lies wholly beyond it
  // (sure) or reaches beyond it (reach).
  int below = 0, above = 0, sure_below = 0, reach_below = 0, sure_above = 0, reach_above = 0, cells = 0;
  auto cell = [&](const std::string& figure, const std::string& controller, const ComparisonRow& r,
                  const std::vector<double>& values, double paper) {
    const auto [k, n] = rank_of(paper, values);
    const Interval w = wilson95(k, n);
    const double p = 100 * k / n, lo = 100 * w.lo, hi = 100 * w.hi;
    push(figure, controller, &r, p, Interval{lo, hi}, paper, static_cast<int>(n));
    ++cells;
    below += p < 0.5;
    above += p > 99.5;
    sure_below += hi < 0.5, reach_below += lo < 0.5;
    sure_above += lo > 99.5, reach_above += hi > 99.5;
  };
  for (std::size_t i : matched) {
    const ComparisonRow& r = c.rows[i];
    std::vector<double> b, n, ratio;
    for (int k : common) {
      const auto& [cb, cn] = by_point[i].at(k);
      b.push_back(cb), n.push_back(cn), ratio.push_back(cn / cb);
    }
    cell("cell_percentile", "bhu", r, b, r.paper->bhu);
    cell("cell_percentile", "nbhu", r, n, r.paper->nbhu);
    cell("ratio_percentile", "", r, ratio, r.paper->nbhu / r.paper->bhu);
  }
  const auto span = [](int a, int b) { return Interval{static_cast<double>(a), static_cast<double>(b)}; };
  push("cells_below_band", "", nullptr, below, span(sure_below, reach_below), kNaN, cells);
  push("cells_above_band", "", nullptr, above, span(sure_above, reach_above), kNaN, cells);
  push("cells_outside_band", "", nullptr, below + above, span(sure_below + sure_above, reach_below + reach_above), kNaN,
       cells);

  // The (trajectory, Q) series along q and the smallest and largest q, over the matched rows.
  std::vector<std::vector<std::size_t>> series;
  std::map<std::string, std::size_t> series_of;
  double qmin = std::numeric_limits<double>::infinity(), qmax = -qmin;
  for (std::size_t i : matched) {
    const ComparisonRow& r = c.rows[i];
    if (!std::isfinite(r.qv)) continue;
    const auto [it, fresh] = series_of.emplace(r.trajectory + "\x1f" + r.Q, series.size());
    if (fresh) series.emplace_back();
    series[it->second].push_back(i);
    qmin = std::min(qmin, r.qv), qmax = std::max(qmax, r.qv);
  }
  for (auto& s : series)
    std::stable_sort(s.begin(), s.end(), [&](std::size_t a, std::size_t b) { return c.rows[a].qv < c.rows[b].qv; });
  // A table's count of series in which the gap rises strictly with q, and its growth.
  auto count_rising = [&](const auto& gap) {
    int rising = 0;
    for (const auto& s : series) {
      if (s.size() < 2) continue;
      bool up = true;
      for (std::size_t j = 1; j < s.size(); ++j) up = up && gap(s[j]) > gap(s[j - 1]);
      rising += up;
    }
    return rising;
  };
  auto growth = [&](const auto& gap) {
    double lo = 0, hi = 0;
    int nlo = 0, nhi = 0;
    for (std::size_t i : matched) {
      if (c.rows[i].qv == qmin) lo += gap(i), ++nlo;
      if (c.rows[i].qv == qmax) hi += gap(i), ++nhi;
    }
    if (nlo == 0 || nhi == 0 || !(qmax > qmin)) return kNaN;
    lo /= nlo, hi /= nhi;
    return (hi - lo) / std::abs(lo);
  };
  const auto paper_gap = [&](std::size_t i) { return c.rows[i].paper->nbhu - c.rows[i].paper->bhu; };
  const int paper_rising = count_rising(paper_gap);
  const double paper_growth = growth(paper_gap);

  // Per one-trial table: its verdicts, its rising series and its growth.
  std::array<int, 4> agree{};
  std::vector<int> rising_count(series.size() + 1, 0);
  int at_least = 0;
  std::vector<double> growths;
  for (int k : common) {
    std::vector<ComparisonRow> rows;
    for (std::size_t i : matched) {
      ComparisonRow r = c.rows[i];
      r.bhu = r.bhu_median = by_point[i].at(k).first;
      r.nbhu = r.nbhu_median = by_point[i].at(k).second;
      r.trials = 1;
      r.bhu_tracking = r.nbhu_tracking = r.bhu_effort = r.nbhu_effort = kNaN;
      rows.push_back(r);
    }
    const auto vs = verdicts(rows);
    for (std::size_t j = 0; j < agree.size(); ++j) agree[j] += vs[j].holds_ours == c.verdicts[j].holds_paper;
    const auto gap = [&](std::size_t i) { return by_point[i].at(k).second - by_point[i].at(k).first; };
    const int rising = count_rising(gap);
    ++rising_count[static_cast<std::size_t>(rising)];
    at_least += rising >= paper_rising;
    growths.push_back(growth(gap));
  }
  for (std::size_t j = 0; j < agree.size(); ++j)
    fraction(fmt::format("claim_{}", j + 1), agree[j], c.verdicts[j].holds_paper ? 1.0 : 0.0);
  for (std::size_t K = 0; K < rising_count.size(); ++K)
    fraction(fmt::format("gap_rises_in_series_{}", K), rising_count[K], kNaN);
  fraction("gap_rises_at_least_paper", at_least, paper_rising);
  const auto [k, n] = rank_of(paper_growth, growths);
  const Interval w = wilson95(k, n);
  push("gap_growth_percentile", "", nullptr, 100 * k / n, Interval{100 * w.lo, 100 * w.hi}, paper_growth,
       static_cast<int>(n));
}

std::string format_comparison_csv(const Comparison& c) {
  std::string out =
      "trajectory,Q,q,trials,bhu,nbhu,ratio,gap,gap_ci95_lo,gap_ci95_hi,paper_bhu,paper_nbhu,paper_ratio,"
      "paper_gap,bhu_median,nbhu_median,bhu_tracking,nbhu_tracking,bhu_effort,nbhu_effort,bhu_tracking_median,"
      "nbhu_tracking_median,bhu_effort_median,nbhu_effort_median\n";
  for (const auto& r : c.rows) {
    const double pb = r.paper ? r.paper->bhu : kNaN, pn = r.paper ? r.paper->nbhu : kNaN;
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},", csv_cell(r.trajectory),
                       csv_cell(r.Q), csv_cell(r.q), r.trials, format_cell(r.bhu), format_cell(r.nbhu),
                       format_cell(r.nbhu / r.bhu), format_cell(r.nbhu - r.bhu), format_cell(r.gap_ci_lo),
                       format_cell(r.gap_ci_hi), format_cell(pb), format_cell(pn), format_cell(pn / pb),
                       format_cell(pn - pb), format_cell(r.bhu_median), format_cell(r.nbhu_median));
    out += fmt::format("{},{},{},{},{},{},{},{}\n", format_cell(r.bhu_tracking), format_cell(r.nbhu_tracking),
                       format_cell(r.bhu_effort), format_cell(r.nbhu_effort), format_cell(r.bhu_tracking_median),
                       format_cell(r.nbhu_tracking_median), format_cell(r.bhu_effort_median),
                       format_cell(r.nbhu_effort_median));
  }
  return out;
}

std::string format_comparison_md(const Comparison& c) {
  std::string out;
  if (c.controller != "bhu" || c.baseline != "nbhu")
    out += fmt::format("Ours: BHU is controller '{}', N-BHU is the baseline '{}'.\n\n", c.controller, c.baseline);
  out +=
      "| traj | Q | q | BHU | N-BHU | ratio | paper BHU | paper N-BHU | paper ratio |\n"
      "|---|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : c.rows) {
    const double pb = r.paper ? r.paper->bhu : kNaN, pn = r.paper ? r.paper->nbhu : kNaN;
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", display_label(r.trajectory, true),
                       display_label(r.Q, true), display_label(r.q, true),
                       num(r.bhu), num(r.nbhu), num(r.nbhu / r.bhu, 3), num(pb), num(pn),
                       num(pn / pb, 3));
  }
  out += "\n| claim | ours | paper | holds (ours / paper) |\n|---|---|---|---|\n";
  for (const auto& v : c.verdicts) {
    out += fmt::format("| {} | {} | {} | {} / {} |\n", v.claim, v.ours, v.paper, v.holds_ours ? "yes" : "no",
                       !v.paper_checkable ? "-" : v.holds_paper ? "yes" : "no");
  }
  // One trial per point: the median is the mean, so the figures are shown once.
  const bool one_trial =
      std::all_of(c.rows.begin(), c.rows.end(), [](const ComparisonRow& r) { return r.trials <= 1; });
  out += figures_md(c, "median", one_trial);
  if (!one_trial) out += figures_md(c, "mean", false);
  out += one_draw_md(c);
  return out;
}

std::string format_figures_csv(const Comparison& c) {
  std::string out = "statistic,figure,controller,trajectory,Q,q,n,ours,paper\n";
  for (const auto& f : c.figures)
    out += fmt::format("{},{},{},{},{},{},{},{},{}\n", f.statistic, f.figure, f.controller, csv_cell(f.trajectory),
                       csv_cell(f.Q), csv_cell(f.q), f.n, format_cell(f.ours), format_cell(f.paper));
  return out;
}

namespace {

std::string figures_md(const Comparison& c, const std::string& stat, bool one_trial) {
  auto get = [&](const std::string& figure, const std::string& controller = "", const std::string& trajectory = "",
                 const std::string& Q = "", const std::string& q = "") {
    return find_figure(c, stat, figure, controller, trajectory, Q, q);
  };
  std::string out = one_trial ? std::string("\nAgainst the paper (one trial per point, so medians and means coincide):\n\n")
                              : fmt::format("\nAgainst the paper, from the per-point {}s:\n\n", stat);
  out += "| E36 | E_BHU | E_NBHU | E18 |\n|---:|---:|---:|---:|\n";
  auto e = [&](const char* name) {
    const Figure* f = get(name, name == std::string("E_BHU") ? "bhu" : name == std::string("E_NBHU") ? "nbhu" : "");
    return f ? num(f->ours, 3) : std::string("-");
  };
  out += fmt::format("| {} | {} | {} | {} |\n\n", e("E36"), e("E_BHU"), e("E_NBHU"), e("E18"));
  std::vector<std::string> parts;
  for (const auto& f : c.figures)
    if (f.statistic == stat && f.figure == "q_slope" && f.trajectory.empty())
      parts.push_back(fmt::format("{} Q={}: {} (paper {})", f.controller == "bhu" ? "BHU" : "N-BHU", f.Q,
                                  num(f.ours), num(f.paper)));
  if (!parts.empty()) out += fmt::format("- slope of the cost in q: {}\n", fmt::join(parts, "; "));
  for (const char* figure : {"gap_by_q", "gap_by_Q"}) {
    parts.clear();
    for (const auto& f : c.figures)
      if (f.statistic == stat && f.figure == figure)
        parts.push_back(fmt::format("{}={}: {} (paper {})", f.q.empty() ? "Q" : "q", f.q.empty() ? f.Q : f.q,
                                    num(f.ours), num(f.paper)));
    if (!parts.empty())
      out += fmt::format("- gap N-BHU - BHU by {}: {}\n", figure == std::string("gap_by_q") ? "q" : "Q",
                         fmt::join(parts, "; "));
  }
  if (const Figure* g = get("gap_grows_with_q"))
    out += fmt::format("- the gap rises with q in {} of {} (trajectory, Q) series (paper {})\n", num(g->ours, 0), g->n,
                       num(g->paper, 0));
  return out;
}

std::string one_draw_md(const Comparison& c) {
  if (c.one_draw_trials == 0) return fmt::format("\nOne draw against the paper: not computed ({}).\n", c.one_draw_note);
  auto get = [&](const std::string& stat, const std::string& figure, const std::string& controller = "",
                 const ComparisonRow* r = nullptr) {
    const Figure* f = find_figure(c, stat, figure, controller, r ? r->trajectory : "", r ? r->Q : "", r ? r->q : "");
    return f ? f->ours : kNaN;
  };
  auto with_ci = [&](const std::string& figure, int digits, const std::string& controller = "",
                     const ComparisonRow* r = nullptr) {
    return fmt::format("{} [{}, {}]", num(get("one_draw", figure, controller, r), digits),
                       num(get("one_draw_ci95_lo", figure, controller, r), digits),
                       num(get("one_draw_ci95_hi", figure, controller, r), digits));
  };
  const Figure* outside = find_figure(c, "one_draw", "cells_outside_band");
  std::string out = fmt::format(
      "\nOne draw against the paper: each of the {} trial indices as a one-trial table (trial k of every grid point "
      "the paper holds); [a, b] is a 95% interval (Wilson's, over the trials):\n\n",
      c.one_draw_trials);
  out += fmt::format(
      "- the paper's cells outside the central 99% band of the one-trial values (percentile below 0.5 or above "
      "99.5): {} of {} ({} below, {} above; by the intervals between {} and {})\n",
      num(get("one_draw", "cells_outside_band"), 0), outside ? outside->n : 0, num(get("one_draw", "cells_below_band"), 0),
      num(get("one_draw", "cells_above_band"), 0), num(get("one_draw_ci95_lo", "cells_outside_band"), 0),
      num(get("one_draw_ci95_hi", "cells_outside_band"), 0));
  std::vector<std::string> parts;
  for (int j = 1; j <= 4; ++j) parts.push_back(fmt::format("({}) {}", j, with_ci(fmt::format("claim_{}", j), 3)));
  out += fmt::format("- one-trial tables with the paper's verdict on claims (1)-(4): {}\n", fmt::join(parts, "; "));
  parts.clear();
  for (int K = 0;; ++K) {
    const Figure* f = find_figure(c, "one_draw", fmt::format("gap_rises_in_series_{}", K));
    if (!f) break;
    parts.push_back(fmt::format("{}: {}", K, num(f->ours, 3)));
  }
  const Figure* least = find_figure(c, "one_draw", "gap_rises_at_least_paper");
  out += fmt::format("- series (trajectory, Q) in which the gap rises with q, fraction of one-trial tables: {}; at "
                     "least the paper's {}: {}\n",
                     fmt::join(parts, ", "), least ? num(least->paper, 0) : "-", with_ci("gap_rises_at_least_paper", 3));
  const Figure* growth = find_figure(c, "one_draw", "gap_growth_percentile");
  out += fmt::format("- percentile of the paper's relative growth of the mean gap from the smallest to the largest q "
                     "({}) among the one-trial tables': {}\n\n",
                     growth ? fmt::format("{:+.0f}%", 100 * growth->paper) : "-", with_ci("gap_growth_percentile", 1));
  out += "| traj | Q | q | percentile of paper BHU | of paper N-BHU | of paper ratio |\n|---|---|---|---:|---:|---:|\n";
  for (const auto& r : c.rows) {
    if (!r.paper) continue;
    out += fmt::format("| {} | {} | {} | {} | {} | {} |\n", display_label(r.trajectory, true), display_label(r.Q, true),
                       display_label(r.q, true), with_ci("cell_percentile", 1, "bhu", &r),
                       with_ci("cell_percentile", 1, "nbhu", &r), with_ci("ratio_percentile", 1, "", &r));
  }
  return out;
}

}  // namespace

std::string format_summary(const Table& table) {
  // Every controller's mean cost, then the ratio baseline / controller of each compared one.
  // Every label: trajectory, Q, q, then any other sweep axis, each as wide as its key.
  auto label_cell = [](std::size_t i, const std::string& text, const std::string& key) {
    if (i == 0) return fmt::format("{:<12}", text);
    const std::size_t width = i == 1 ? 10 : i == 2 ? 6 : std::max<std::size_t>(10, key.size());
    return fmt::format(" {:>{}}", text, width);
  };
  std::string out;
  for (std::size_t i = 0; i < table.label_header.size(); ++i)
    out += label_cell(i, table.label_header[i], table.label_header[i]);
  for (const auto& c : table.controllers) out += fmt::format(" {:>14}", c);
  for (std::size_t j = 0; j < table.controllers.size() - 1; ++j) out += fmt::format(" {:>8}", ratio_column(table, j));
  out += "\n";
  for (const auto& row : table.rows) {
    const PointStats& s = row.stats;
    for (std::size_t i = 0; i < row.labels.size(); ++i)
      out += label_cell(i, display_label(row.labels[i]),
                        i < table.label_header.size() ? table.label_header[i] : std::string());
    for (const auto& c : s.cost) out += fmt::format(" {:>14}", num(c.mean, 3));
    for (std::size_t j = 0; j < s.others.size(); ++j)
      out += fmt::format(" {:>8}", num(s.cost[s.baseline].mean / s.cost[s.others[j]].mean, 4));
    out += "\n";
  }
  return out;
}

}  // namespace uampc
