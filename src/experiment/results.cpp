#include "experiment/results.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "error.hpp"
#include "plants/plant.hpp"

#include <fmt/format.h>

namespace uampc {

double part_value(const TrialOutcome& o, Part p) {
  switch (p) {
    case Part::tracking: return o.tracking;
    case Part::effort: return o.effort;
    case Part::rms_position_error: return o.rms_position_error;
    case Part::max_position_error: return o.max_position_error;
    case Part::rms_orientation_error: return o.rms_orientation_error;
  }
  throw std::invalid_argument("part_value: not a Part");
}

PointStats::PointStats(std::size_t controllers, std::size_t baseline_index, std::size_t measures)
    : baseline(baseline_index), cost(controllers), cost_q(controllers), limited(controllers),
      unreachable(controllers, 0), parts(controllers), measure(controllers, std::vector<PartStats>(measures)) {
  for (std::size_t i = 0; i < controllers; ++i)
    if (i != baseline) others.push_back(i);
  diff.resize(others.size());
  diff_q.resize(others.size());
  wins.assign(others.size(), 0);
  part_diff.resize(others.size());
  measure_diff.assign(others.size(), std::vector<RunningStats>(measures));
  measure_lower.assign(others.size(), std::vector<std::int64_t>(measures, 0));
}

void PointStats::add(std::span<const double> costs, std::span<const TrialOutcome> outcomes) {
  for (std::size_t i = 0; i < cost.size(); ++i) {
    cost[i].add(costs[i]);
    cost_q[i].add(costs[i]);
  }
  if (!outcomes.empty() && outcomes.size() != cost.size())
    throw std::invalid_argument(fmt::format("PointStats::add: {} outcomes for {} controllers", outcomes.size(),
                                            cost.size()));
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    limited[i].add(outcomes[i].limited_steps);
    unreachable[i] += outcomes[i].unreachable;
    for (std::size_t p = 0; p < kPartCount; ++p) {
      const double v = part_value(outcomes[i], static_cast<Part>(p));
      parts[i][p].stats.add(v);
      parts[i][p].quantiles.add(v);
    }
  }
  if (!outcomes.empty())
    for (std::size_t j = 0; j < others.size(); ++j)
      for (std::size_t p = 0; p < kPartCount; ++p)
        part_diff[j][p].add(part_value(outcomes[baseline], static_cast<Part>(p)) -
                            part_value(outcomes[others[j]], static_cast<Part>(p)));
  // A measure is NaN where the point's plant does not declare it.
  const std::size_t nm = measure.empty() ? 0 : measure.front().size();
  for (std::size_t i = 0; i < outcomes.size(); ++i)
    for (std::size_t k = 0; k < nm; ++k)
      if (const double v = outcomes[i].measures[k]; !std::isnan(v)) {
        measure[i][k].stats.add(v);
        measure[i][k].quantiles.add(v);
      }
  for (std::size_t j = 0; j < others.size() && !outcomes.empty(); ++j)
    for (std::size_t k = 0; k < nm; ++k) {
      const double b = outcomes[baseline].measures[k], c = outcomes[others[j]].measures[k];
      if (std::isnan(b) || std::isnan(c)) continue;
      measure_diff[j][k].add(b - c);
      if (c < b) ++measure_lower[j][k];
    }
  const double b = costs[baseline];
  for (std::size_t j = 0; j < others.size(); ++j) {
    const double c = costs[others[j]];
    diff[j].add(b - c);
    diff_q[j].add(b - c);
    if (c < b) ++wins[j];
  }
}

void PointStats::merge(const PointStats& o) {
  if (cost.empty()) {
    *this = o;
    return;
  }
  if (o.cost.size() != cost.size() || o.measure_diff.size() != measure_diff.size() ||
      (!measure.empty() && o.measure.front().size() != measure.front().size()))
    throw std::invalid_argument("PointStats::merge: statistics of another layout (controllers or measures)");
  for (std::size_t i = 0; i < cost.size(); ++i) {
    cost[i].merge(o.cost[i]);
    cost_q[i].merge(o.cost_q[i]);
    limited[i].merge(o.limited[i]);
    unreachable[i] += o.unreachable[i];
    for (std::size_t p = 0; p < kPartCount; ++p) {
      parts[i][p].stats.merge(o.parts[i][p].stats);
      parts[i][p].quantiles.merge(o.parts[i][p].quantiles);
    }
    for (std::size_t k = 0; k < measure[i].size(); ++k) {
      measure[i][k].stats.merge(o.measure[i][k].stats);
      measure[i][k].quantiles.merge(o.measure[i][k].quantiles);
    }
  }
  for (std::size_t j = 0; j < others.size(); ++j) {
    diff[j].merge(o.diff[j]);
    diff_q[j].merge(o.diff_q[j]);
    wins[j] += o.wins[j];
    for (std::size_t p = 0; p < kPartCount; ++p) part_diff[j][p].merge(o.part_diff[j][p]);
    for (std::size_t k = 0; k < measure_diff[j].size(); ++k) {
      measure_diff[j][k].merge(o.measure_diff[j][k]);
      measure_lower[j][k] += o.measure_lower[j][k];
    }
  }
}

double PointStats::measure_lower_fraction(std::size_t other, std::size_t k) const {
  const auto n = measure_diff[other][k].n;
  return n == 0 ? std::numeric_limits<double>::quiet_NaN()
                : static_cast<double>(measure_lower[other][k]) / static_cast<double>(n);
}

double PointStats::win_fraction(std::size_t other) const {
  const auto n = trials();
  return n == 0 ? std::numeric_limits<double>::quiet_NaN()
                : static_cast<double>(wins[other]) / static_cast<double>(n);
}

double PointStats::unreachable_fraction(std::size_t controller) const {
  const auto n = trials();
  return n == 0 ? std::numeric_limits<double>::quiet_NaN()
                : static_cast<double>(unreachable[controller]) / static_cast<double>(n);
}

bool is_named_axis(const std::string& key) {
  return key == "trajectory" || key == "controller.Q" || key == "human.scale";
}

namespace {

std::string real_label(double x) { return fmt::format("{}", x); }

}  // namespace

std::string format_weight(const Mat6& Q) {
  const double c = Q(0, 0);
  if (Q == c * Mat6::Identity()) return real_label(c);
  std::vector<std::string> cells;
  if (Q.isDiagonal(0.0)) {
    for (int i = 0; i < 6; ++i) cells.push_back(real_label(Q(i, i)));
    return fmt::format("diag({})", fmt::join(cells, " "));
  }
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) cells.push_back(real_label(Q(i, j)));
  return fmt::format("[{}]", fmt::join(cells, " "));
}

void require_finite_statistics(const Table& t) {
  for (std::size_t p = 0; p < t.rows.size(); ++p) {
    const PointStats& s = t.rows[p].stats;
    if (s.trials() == 0) continue;
    auto fail = [&](const std::string& what) {
      throw run_error("grid point {} ({}): the {} is not finite (costs beyond double precision); nothing was written",
                      p, fmt::join(t.rows[p].labels, ", "), what)
          .stating_nothing_written();
    };
    for (std::size_t i = 0; i < s.cost.size(); ++i)
      if (!std::isfinite(s.cost[i].mean) || !std::isfinite(s.cost[i].m2))
        fail(fmt::format("mean or variance of controller '{}'", t.controllers[i]));
    for (std::size_t j = 0; j < s.diff.size(); ++j)
      if (!std::isfinite(s.diff[j].mean) || !std::isfinite(s.diff[j].m2))
        fail(fmt::format("paired difference {} - {}", t.controllers[s.baseline], t.controllers[s.others[j]]));
    // The parts are bounded by the cost, but their variances can overflow on their own.
    auto part_ok = [](const RunningStats& r) { return r.n == 0 || (std::isfinite(r.mean) && std::isfinite(r.m2)); };
    for (std::size_t i = 0; i < s.parts.size(); ++i)
      for (std::size_t k = 0; k < kPartCount; ++k)
        if (!part_ok(s.parts[i][k].stats))
          fail(fmt::format("mean or variance of the {} of controller '{}'", kPartNames[k], t.controllers[i]));
    for (std::size_t j = 0; j < s.part_diff.size(); ++j)
      for (std::size_t k = 0; k < kPartCount; ++k)
        if (!part_ok(s.part_diff[j][k]))
          fail(fmt::format("paired difference of the {} {} - {}", kPartNames[k], t.controllers[s.baseline],
                           t.controllers[s.others[j]]));
    for (std::size_t i = 0; i < s.measure.size(); ++i)
      for (std::size_t k = 0; k < s.measure[i].size(); ++k)
        if (!part_ok(s.measure[i][k].stats))
          fail(fmt::format("mean or variance of the {} of controller '{}'", t.measures[k], t.controllers[i]));
    for (std::size_t j = 0; j < s.measure_diff.size(); ++j)
      for (std::size_t k = 0; k < s.measure_diff[j].size(); ++k)
        if (!part_ok(s.measure_diff[j][k]))
          fail(fmt::format("paired difference of the {} {} - {}", t.measures[k], t.controllers[s.baseline],
                           t.controllers[s.others[j]]));
  }
}

Table make_layout(const Experiment& e) {
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = e.controller_names;
  t.baseline = e.baseline;
  for (const auto& axis : e.axes)
    if (!is_named_axis(axis.key)) t.label_header.push_back(axis.key);
  t.measures = e.measures;
  return t;
}

std::vector<std::string> table_measures(const Experiment& e) {
  std::vector<std::string> out;
  for (const auto& gp : e.grid)
    for (const auto& m : plant_measures(gp.settings.robot))
      if (std::find(out.begin(), out.end(), m.name) == out.end()) out.push_back(m.name);
  return out;
}

std::vector<std::string> point_labels(const GridPoint& gp) {
  std::vector<std::string> labels = {gp.settings.trajectory, format_weight(gp.settings.controller.weights.Q),
                                     real_label(gp.settings.human.scale)};
  for (const auto& c : gp.coordinates)
    if (!is_named_axis(c.key)) labels.push_back(c.value);
  return labels;
}

Table make_table(const Experiment& e) {
  Table t = make_layout(e);
  for (const auto& gp : e.grid) {
    TableRow row;
    row.labels = point_labels(gp);
    row.stats = PointStats(t.controllers.size(), t.baseline, t.measures.size());
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace uampc
