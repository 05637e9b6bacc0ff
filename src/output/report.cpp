#include "output/report.hpp"

#include <fmt/format.h>

#include "output/output.hpp"

namespace uampc {

namespace {

bool is_named_axis(const std::string& key) {
  return key == "trajectory" || key == "controller.Q" || key == "human.scale";
}

std::string join(const std::vector<std::string>& cells) { return fmt::format("{}", fmt::join(cells, ",")); }

}  // namespace

std::string format_weight(const Mat6& Q) {
  const double c = Q(0, 0);
  if (Q == c * Mat6::Identity()) return format_double(c);
  std::vector<std::string> cells;
  if (Q.isDiagonal(0.0)) {
    for (int i = 0; i < 6; ++i) cells.push_back(format_double(Q(i, i)));
    return fmt::format("diag({})", fmt::join(cells, " "));
  }
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) cells.push_back(format_double(Q(i, j)));
  return fmt::format("[{}]", fmt::join(cells, " "));
}

Table make_table(const Experiment& e) {
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  for (const auto& axis : e.axes)
    if (!is_named_axis(axis.key)) t.label_header.push_back(axis.key);
  for (const auto& gp : e.grid) {
    TableRow row;
    row.labels = {gp.settings.trajectory, format_weight(gp.settings.controller.weights.Q),
                  format_double(gp.settings.human.scale)};
    for (const auto& c : gp.coordinates)
      if (!is_named_axis(c.key)) row.labels.push_back(c.value);
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::string format_table_csv(const Table& t) {
  std::vector<std::string> header = t.label_header;
  for (const char* h : {"trials", "bhu", "nbhu", "ratio", "diff"}) header.emplace_back(h);
  for (const char* s : {"bhu", "nbhu", "diff"})
    for (const char* f : {"sd", "se", "ci95_lo", "ci95_hi"}) header.push_back(fmt::format("{}_{}", s, f));
  header.emplace_back("bhu_win_fraction");
  std::string out = join(header) + "\n";
  for (const auto& row : t.rows) {
    const PairedStats& s = row.stats;
    std::vector<std::string> cells = row.labels;
    cells.push_back(fmt::format("{}", s.bhu.n));
    cells.push_back(format_cell(s.bhu.mean));
    cells.push_back(format_cell(s.nbhu.mean));
    cells.push_back(format_cell(s.nbhu.mean / s.bhu.mean));
    cells.push_back(format_cell(s.diff.mean));
    for (const RunningStats* r : {&s.bhu, &s.nbhu, &s.diff}) {
      const Interval ci = confidence95(*r);
      cells.push_back(format_cell(r->stddev()));
      cells.push_back(format_cell(r->std_error()));
      cells.push_back(format_cell(ci.lo));
      cells.push_back(format_cell(ci.hi));
    }
    cells.push_back(format_cell(s.win_fraction()));
    out += join(cells) + "\n";
  }
  return out;
}

std::string trials_csv_header(const Table& t) {
  std::vector<std::string> header = {"point"};
  header.insert(header.end(), t.label_header.begin(), t.label_header.end());
  for (const char* h : {"trial", "bhu", "nbhu", "diff"}) header.emplace_back(h);
  return join(header) + "\n";
}

std::string format_trial_row(const Table& t, int point, int trial, double bhu, double nbhu) {
  std::vector<std::string> cells = {fmt::format("{}", point)};
  const auto& labels = t.rows[static_cast<std::size_t>(point)].labels;
  cells.insert(cells.end(), labels.begin(), labels.end());
  cells.push_back(fmt::format("{}", trial));
  cells.push_back(format_double(bhu));
  cells.push_back(format_double(nbhu));
  cells.push_back(format_double(nbhu - bhu));
  return join(cells) + "\n";
}

std::string format_steps_csv(const std::vector<StepRecord>& trace) {
  std::string out =
      "t,x,y,z,roll,pitch,yaw,"
      "nominal_x,nominal_y,nominal_z,nominal_roll,nominal_pitch,nominal_yaw,"
      "ref_x,ref_y,ref_z,ref_roll,ref_pitch,ref_yaw,"
      "e_x,e_y,e_z,e_roll,e_pitch,e_yaw,"
      "u1,u2,u3,u4,u5,u6,u7,u8,u9,stage_cost,cumulative_cost\n";
  auto append = [&out](const auto& v) {
    for (int i = 0; i < v.size(); ++i) fmt::format_to(std::back_inserter(out), ",{}", v(i));
  };
  for (const auto& r : trace) {
    fmt::format_to(std::back_inserter(out), "{}", r.t);
    append(r.pose);
    append(r.nominal);
    append(r.reference);
    append(r.error);
    append(r.u);
    fmt::format_to(std::back_inserter(out), ",{},{}\n", r.stage_cost, r.cumulative_cost);
  }
  return out;
}

}  // namespace uampc
