#include "config/sections/sections.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace uampc::config {

const std::vector<Section>& sections() {
  static const std::vector<Section> table = {
      {{"robot"}, read_robot, read_robot_experiment, dump_robot, identify_robot},
      {{"simulation"}, nullptr, nullptr, nullptr, nullptr},
      {{"controller"}, read_controller, nullptr, dump_controller, identify_controller},
      {{"controllers", "baseline"}, read_controllers, read_baseline, dump_controllers, identify_controllers},
      {{"human"}, read_human, nullptr, dump_human, identify_human},
      {{"trajectories", "trajectory"}, read_trajectories, nullptr, dump_trajectories, identify_trajectories},
      {{"seed", "trials"}, nullptr, read_runs, dump_runs, identify_runs},
      {{"sweep"}, nullptr, nullptr, dump_sweep, identify_sweep},
      {{"output"}, nullptr, read_output, dump_output, identify_output},
  };
  return table;
}

std::vector<TreeDefault> tree_defaults() { return controllers_defaults(); }

namespace {

// The keys of the table that belong to `s`, in table order (worked out once: every grid
// point asks).
const std::vector<const KeyInfo*>& keys_of(const Section& s) {
  static const auto by_section = [] {
    std::map<const Section*, std::vector<const KeyInfo*>> out;
    for (const auto& section : sections()) {
      auto& keys = out[&section];
      for (const auto& k : all_keys()) {
        const auto top = split_path(k.path).front();
        if (std::find(section.keys.begin(), section.keys.end(), top) != section.keys.end()) keys.push_back(&k);
      }
    }
    return out;
  }();
  return by_section.at(&s);
}

}  // namespace

void read_run_sections(const Reader& r, Caches& c, RunSettings& s) {
  for (const auto& section : sections()) {
    for (const auto* k : keys_of(section)) {
      if (k->field.read_run) k->field.read_run(r, k->path, s);
    }
    if (section.read_run) section.read_run(r, c, s);
  }
}

void read_robot_section(const Reader& r, Caches& c, RunSettings& s) {
  const Section& robot = sections().front();
  for (const auto* k : keys_of(robot)) {
    if (k->field.read_run) k->field.read_run(r, k->path, s);
  }
  robot.read_run(r, c, s);
}

void read_experiment_sections(const Reader& r, Experiment& e) {
  for (const auto& section : sections()) {
    for (const auto* k : keys_of(section)) {
      if (k->field.read_experiment) k->field.read_experiment(r, k->path, e);
    }
    if (section.read_experiment) section.read_experiment(r, e);
  }
}

void dump_sections(Dump& d, const Experiment& e) {
  const RunSettings& s = e.grid.front().settings;
  d.robot_origins = &s.robot_origins;
  for (const auto& section : sections()) {
    for (const auto* k : keys_of(section)) {
      const std::string key(k->path);
      if (k->kind == KeyKind::section) d.head(key);
      else if (k->field.text_run) d.line(key, k->field.text_run(s));
      else if (k->field.text_experiment) d.line(key, k->field.text_experiment(e));
      else if (section.dump_key) section.dump_key(d, key, e);
    }
  }
}

void identify_sections(Identity& id, const Experiment& e, const std::function<void(const GridPoint&)>& point_done) {
  std::vector<std::size_t> lengths;
  for (const auto& a : e.axes) lengths.push_back(a.values.size());
  id.axes(lengths);
  for (const auto& gp : e.grid) {
    // The point's digit on each axis (the last axis varies fastest).
    std::vector<std::size_t> digits(lengths.size());
    std::size_t rest = static_cast<std::size_t>(gp.index);
    for (std::size_t k = lengths.size(); k-- > 0;) {
      digits[k] = rest % lengths[k];
      rest /= lengths[k];
    }
    id.next_point(std::move(digits));
    for (const auto& section : sections()) {
      for (const auto* k : keys_of(section)) {
        if (k->kind == KeyKind::section || !k->in_identity) continue;
        id.at(k->path);
        const std::size_t before = id.pieces(k->path);
        if (k->field.text_run) id.text(k->field.text_run(gp.settings));
        else if (k->field.text_experiment) id.text(k->field.text_experiment(e));
        else if (section.identify_key) section.identify_key(id, k->path, e, gp.settings);
        if (id.pieces(k->path) == before)
          throw std::logic_error(fmt::format(
              "config key {} has no text in the experiment identity: give it a Field in config_schema.cpp or "
              "write it in its section's identify function (config/sections/)",
              k->path));
      }
    }
    if (point_done) point_done(gp);
  }
}

bool Dump::swept(const std::string& key) const {
  for (const auto& a : axes) {
    if (a.key == key || is_under(key, a.key)) return true;
  }
  return false;
}

std::string Dump::mark(const std::string& key) const {
  if (swept(key)) return "  # swept";
  if (!reader.given(key)) {
    if (robot_origins) {
      if (const auto it = robot_origins->of.find(key); it != robot_origins->of.end()) return "  # " + it->second;
    }
    return "  # default";
  }
  if (reader.command_line_origin(key)) return "  # --set";
  return "";
}

namespace {
int indent_of(const std::string& key) { return 2 * static_cast<int>(std::count(key.begin(), key.end(), '.')); }
}  // namespace

void Dump::line(const std::string& key, const std::string& value) {
  out += fmt::format("{:{}}{}: {}{}\n", "", indent_of(key), config::leaf_of(key), value, mark(key));
}

void Dump::head(const std::string& key) { out += fmt::format("{:{}}{}:\n", "", indent_of(key), config::leaf_of(key)); }

}  // namespace uampc::config
