#include "output/report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "output/names.hpp"
#include "output/output.hpp"

namespace uampc {

// RFC 4180: a cell holding a comma, a quote or a line break is quoted, quotes doubled (a
// list-valued sweep axis gives labels like "[0, 0, 0]").
std::string display_label(const std::string& label, bool markdown) {
  std::string out;
  for (const char ch : label) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\r') {
      out += "\\r";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\x{:02x}", u);
    } else if (markdown && ch == '|') {
      out += "\\|";
    } else {
      out += ch;
    }
  }
  return out;
}

std::string csv_cell(const std::string& c) {
  if (c.find_first_of(",\"\r\n") == std::string::npos) return c;
  std::string q = "\"";
  for (char ch : c) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

namespace {

std::string join(const std::vector<std::string>& cells) {
  std::string out;
  for (std::size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + csv_cell(cells[i]);
  return out;
}

constexpr double kQuantiles[] = {0.5, 0.25, 0.75, 0.05, 0.95};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::string format_table_cell(const TableCell& c) {
  if (const auto* text = std::get_if<std::string>(&c)) return csv_cell(*text);
  if (const auto* count = std::get_if<long long>(&c)) return fmt::format("{}", *count);
  return format_cell(std::get<double>(c));
}

TableCells table_cells(const Table& t) {
  const std::size_t n = t.controllers.size(), m = compared_controllers(t).size();
  TableCells out;
  // The header is the names output_names gives: one place builds every name.
  out.header = columns_of(output_names(t), NameSpace::table_csv);
  for (const auto& row : t.rows) {
    const PointStats& s = row.stats;
    std::vector<TableCell> cells(row.labels.begin(), row.labels.end());
    cells.emplace_back(static_cast<long long>(s.trials()));
    for (std::size_t i = 0; i < n; ++i) cells.emplace_back(s.cost[i].mean);
    for (std::size_t j = 0; j < m; ++j) {
      cells.emplace_back(s.cost[s.baseline].mean / s.cost[s.others[j]].mean);
      cells.emplace_back(s.diff[j].mean);
    }
    auto interval_cells = [&cells](const RunningStats& r) {
      const Interval ci = confidence95(r);
      cells.emplace_back(r.stddev());
      cells.emplace_back(r.std_error());
      cells.emplace_back(ci.lo);
      cells.emplace_back(ci.hi);
    };
    for (std::size_t i = 0; i < n; ++i) interval_cells(s.cost[i]);
    for (std::size_t j = 0; j < m; ++j) interval_cells(s.diff[j]);
    for (std::size_t j = 0; j < m; ++j) cells.emplace_back(s.win_fraction(j));
    for (std::size_t i = 0; i < n; ++i)
      for (double p : kQuantiles) cells.emplace_back(s.cost_q[i].quantile(p));
    for (std::size_t j = 0; j < m; ++j) cells.emplace_back(s.diff_q[j].quantile(0.5));
    for (std::size_t i = 0; i < n; ++i) {
      cells.emplace_back(s.limited[i].mean);
      cells.emplace_back(s.unreachable_fraction(i));
    }
    auto mean_cells = [&cells](const RunningStats& r) {
      const Interval ci = confidence95(r);
      cells.emplace_back(r.n > 0 ? r.mean : kNaN);
      cells.emplace_back(ci.lo);
      cells.emplace_back(ci.hi);
    };
    auto mean_and_median_cells = [&](const PartStats& p) {
      mean_cells(p.stats);
      const Interval ci = median_confidence95(p.quantiles);
      cells.emplace_back(p.quantiles.quantile(0.5));
      cells.emplace_back(ci.lo);
      cells.emplace_back(ci.hi);
    };
    // Parts are empty only for statistics added without outcomes: blank, like a row of no trials.
    for (std::size_t i = 0; i < n; ++i)
      for (const PartStats& p : s.parts[i]) mean_and_median_cells(p);
    for (std::size_t j = 0; j < m; ++j)
      for (Part p : kDiffParts) mean_cells(s.part_diff[j][static_cast<std::size_t>(p)]);
    // The plants' measures: blank where the point's plant declares none of that name.
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < t.measures.size(); ++k) mean_and_median_cells(s.measure[i][k]);
    for (std::size_t j = 0; j < m; ++j)
      for (std::size_t k = 0; k < t.measures.size(); ++k) {
        mean_cells(s.measure_diff[j][k]);
        cells.emplace_back(s.measure_lower_fraction(j, k));
      }
    out.rows.push_back(std::move(cells));
  }
  return out;
}

std::string format_table_csv(const Table& t) {
  const TableCells cells = table_cells(t);
  std::string out = join(cells.header) + "\n";
  for (const auto& row : cells.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + format_table_cell(row[i]);
    out += "\n";
  }
  return out;
}

std::string trials_csv_header(const Table& t) {
  return join(columns_of(output_names(t), NameSpace::trials_csv)) + "\n";
}

std::vector<TableCell> trial_cells(const Table& t, const TrialCosts& r) {
  std::vector<TableCell> cells = {static_cast<long long>(r.point)};
  const auto& labels = t.rows[static_cast<std::size_t>(r.point)].labels;
  cells.insert(cells.end(), labels.begin(), labels.end());
  cells.emplace_back(static_cast<long long>(r.trial));
  for (double c : r.cost) cells.emplace_back(c);
  const double b = r.cost[t.baseline];
  for (std::size_t i : compared_controllers(t)) cells.emplace_back(b - r.cost[i]);
  for (const TrialOutcome& o : r.outcome) {
    for (double v : {o.tracking, o.effort, o.max_position_error, o.rms_position_error, o.rms_orientation_error})
      cells.emplace_back(v);
    cells.emplace_back(static_cast<long long>(o.limited_steps));
    cells.emplace_back(o.unreachable ? 1LL : 0LL);
  }
  for (const TrialOutcome& o : r.outcome)
    for (std::size_t k = 0; k < t.measures.size(); ++k) cells.emplace_back(o.measures[k]);
  return cells;
}

std::string format_trial_row(const Table& t, const TrialCosts& r) {
  // A trial's costs are finite (simulate refuses a diverged run), so every number is written
  // with format_double; only a measure the point's plant does not declare (NaN) is blank.
  std::string out;
  bool first = true;
  for (const TableCell& c : trial_cells(t, r)) {
    out += first ? "" : ",";
    first = false;
    if (const double* x = std::get_if<double>(&c)) {
      if (!std::isnan(*x)) out += format_double(*x);
    } else {
      out += format_table_cell(c);
    }
  }
  return out + "\n";
}

std::string steps_file_stem(int point, int trial) { return fmt::format("point{:03}_trial{:05}", point, trial); }

std::string format_steps_csv(const Trace& trace) {
  std::string out =
      "t,x,y,z,roll,pitch,yaw,"
      "nominal_x,nominal_y,nominal_z,nominal_roll,nominal_pitch,nominal_yaw,"
      "ref_x,ref_y,ref_z,ref_roll,ref_pitch,ref_yaw,"
      "e_x,e_y,e_z,e_roll,e_pitch,e_yaw";
  for (int i = 1; i <= trace.inputs; ++i) fmt::format_to(std::back_inserter(out), ",u{}", i);  // u1..um
  out += ",stage_cost,cumulative_cost,stage_tracking,stage_effort";
  // The controller's declared diagnostics follow, named as it declared them; a controller
  // that declares none writes exactly these columns.
  for (const auto& d : trace.columns) out += "," + d.name;
  out += '\n';
  auto append = [&out](const auto& v) {
    for (int i = 0; i < v.size(); ++i) fmt::format_to(std::back_inserter(out), ",{}", v(i));
  };
  for (std::size_t i = 0; i < trace.steps.size(); ++i) {
    const StepRecord& r = trace.steps[i];
    fmt::format_to(std::back_inserter(out), "{}", r.t);
    append(r.pose);
    append(r.nominal);
    append(r.reference);
    append(r.error);
    append(r.u);
    fmt::format_to(std::back_inserter(out), ",{},{},{},{}", r.stage_cost, r.cumulative_cost, r.stage_tracking,
                   r.stage_effort);
    for (const double v : trace.row(i)) fmt::format_to(std::back_inserter(out), ",{}", v);
    out += '\n';
  }
  return out;
}

}  // namespace uampc
