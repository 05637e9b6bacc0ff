#include "config/sections/sections.hpp"

#include <fmt/format.h>

namespace uampc::config {

const std::vector<Section>& sections() {
  static const std::vector<Section> table = {
      {"robot", read_robot, nullptr, dump_robot},
      {"simulation", read_simulation, nullptr, dump_simulation},
      {"controller", read_controller, nullptr, dump_controller},
      {"controllers", read_controllers, read_baseline, dump_controllers},  // and baseline
      {"human", read_human, nullptr, dump_human},
      {"trajectories", read_trajectories, nullptr, dump_trajectories},  // and trajectory
      {"runs", nullptr, read_runs, dump_runs},                          // seed, trials
      {"sweep", nullptr, nullptr, dump_sweep},
      {"output", nullptr, read_output, dump_output},
  };
  return table;
}

std::vector<TreeDefault> tree_defaults() { return controllers_defaults(); }

std::string Dump::mark(const std::string& key) const {
  for (const auto& a : axes) {
    if (a.key == key || is_under(key, a.key)) return "  # swept";
  }
  if (!reader.given(key)) return "  # default";
  if (reader.command_line_origin(key)) return "  # --set";
  return "";
}

void Dump::line(int indent, const std::string& key, const std::string& value) {
  out += fmt::format("{:{}}{}: {}{}\n", "", indent, config::leaf_of(key), value, mark(key));
}

void Dump::head(int indent, const std::string& key) {
  out += fmt::format("{:{}}{}:\n", "", indent, config::leaf_of(key));
}

}  // namespace uampc::config
