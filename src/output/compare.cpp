#include "output/compare.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "error.hpp"
#include "numbers.hpp"
#include "output/output.hpp"

namespace uampc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

}  // namespace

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

Comparison compare_with_reference(const Table& table, const std::vector<ReferenceRow>& reference) {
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
    r.trials = st.trials();
    const Interval ci = confidence95(st.diff.front());
    r.gap_ci_lo = ci.lo;
    r.gap_ci_hi = ci.hi;
    for (const auto& p : reference)
      if (p.trajectory == r.trajectory && p.Q == r.Qv && p.q == r.qv) r.paper = p;
    c.rows.push_back(r);
  }
  c.verdicts.push_back(verdict_every_row(c.rows));
  c.verdicts.push_back(verdict_monotone(
      c.rows, "(2) the cost rises with q for both controllers",
      [](const ComparisonRow& r) { return std::pair{r.trajectory + "|" + r.Q, r.qv}; }, true));
  c.verdicts.push_back(verdict_monotone(
      c.rows, "(3) Q = 5000 costs less than Q = 10000",
      [](const ComparisonRow& r) { return std::pair{r.trajectory + "|" + r.q, r.Qv}; }, true));
  c.verdicts.push_back(verdict_gap(c.rows));
  return c;
}

std::string format_comparison_csv(const Comparison& c) {
  std::string out =
      "trajectory,Q,q,trials,bhu,nbhu,ratio,gap,gap_ci95_lo,gap_ci95_hi,paper_bhu,paper_nbhu,paper_ratio,"
      "paper_gap\n";
  for (const auto& r : c.rows) {
    const double pb = r.paper ? r.paper->bhu : kNaN, pn = r.paper ? r.paper->nbhu : kNaN;
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_cell(r.trajectory), csv_cell(r.Q),
                       csv_cell(r.q), r.trials,
                       format_cell(r.bhu), format_cell(r.nbhu), format_cell(r.nbhu / r.bhu),
                       format_cell(r.nbhu - r.bhu), format_cell(r.gap_ci_lo), format_cell(r.gap_ci_hi),
                       format_cell(pb), format_cell(pn), format_cell(pn / pb), format_cell(pn - pb));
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
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.trajectory, r.Q, r.q,
                       num(r.bhu), num(r.nbhu), num(r.nbhu / r.bhu, 3), num(pb), num(pn),
                       num(pn / pb, 3));
  }
  out += "\n| claim | ours | paper | holds (ours / paper) |\n|---|---|---|---|\n";
  for (const auto& v : c.verdicts) {
    out += fmt::format("| {} | {} | {} | {} / {} |\n", v.claim, v.ours, v.paper, v.holds_ours ? "yes" : "no",
                       v.holds_paper ? "yes" : "no");
  }
  return out;
}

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
      out += label_cell(i, row.labels[i], i < table.label_header.size() ? table.label_header[i] : std::string());
    for (const auto& c : s.cost) out += fmt::format(" {:>14}", num(c.mean, 3));
    for (std::size_t j = 0; j < s.others.size(); ++j)
      out += fmt::format(" {:>8}", num(s.cost[s.baseline].mean / s.cost[s.others[j]].mean, 4));
    out += "\n";
  }
  return out;
}

}  // namespace uampc
