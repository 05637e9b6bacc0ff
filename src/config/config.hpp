// YAML experiment files -> a typed Experiment. Strict: unknown keys, wrong types and
// out-of-range values are usage Errors naming file, line, column and key.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "experiment/experiment.hpp"

namespace uampc {

// One `--set key.path=value` override; value is parsed as YAML (scalar or flow list).
struct Override {
  std::string key;
  std::string value;
};
// Parses "key.path=value"; throws a usage Error on a missing '=' or empty key.
Override parse_override(const std::string& text);

// Reads, overrides, expands the sweep, validates every grid point (including loading
// the robot, checking joint names and the trajectory files). Throws a usage Error.
Experiment load_experiment(const std::filesystem::path& file,
                           const std::vector<Override>& overrides = {});

// One robot key given outside an experiment file: by a command's option, e.g.
// {"robot.urdf", "arm.urdf", "--urdf"}.
struct RobotOption {
  std::string key;     // robot.preset, robot.urdf, robot.root, robot.tip, ...
  std::string value;   // as written (a YAML scalar)
  std::string option;  // the option that gave it, for messages
};
// The robot those options describe, resolved as the robot section of an experiment file
// is (the preset, the URDF's defaults, the same checks): its spec and its initial state.
// Relative paths are relative to the current directory. Throws a usage Error.
RunSettings load_robot_options(const std::vector<RobotOption>& options);

// Human-readable dump of the resolved experiment and its grid (`uampc validate`).
std::string describe_experiment(const Experiment& e);

}  // namespace uampc
