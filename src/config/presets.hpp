// Robot presets: data/presets/<name>.yaml in the data directory, each the robot.* values
// of one robot (docs/robots.md). A config takes a preset's value for every robot key it
// does not give; `robot.preset` names the preset (default: fetch, when robot.urdf is not
// given either; or the preset whose URDF has the bytes of the given robot.urdf).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "robot/robot.hpp"

namespace uampc::config {

namespace fs = std::filesystem;

// The preset of a config that names neither robot.preset nor robot.urdf.
inline constexpr const char* kDefaultPreset = "fetch";

// initial.joints of a preset: a list in chain order or a map joint name -> position.
struct PresetJoints {
  std::vector<double> list;
  std::vector<std::pair<std::string, double>> named;
  std::string where;  // file:line:col of the value, for messages
};

// Every value is optional but urdf: what a preset leaves out is as if it had no preset.
struct Preset {
  std::string name;
  fs::path file;
  fs::path urdf;  // resolved, relative paths from the preset's directory
  std::optional<std::string> root, tip;
  std::optional<std::vector<LockedJoint>> locked;
  std::optional<BaseModel> base_model;
  std::optional<double> track_width, max_wheel_speed;
  std::optional<PresetJoints> joints;
  std::optional<fs::path> mujoco_model;
};

// The presets directory of the data directory, and the names of the presets in it
// (the stems of its *.yaml files), sorted.
fs::path preset_dir();
std::vector<std::string> preset_names();

// Reads the preset `name`; throws a usage Error naming the preset file, line and key for
// a bad preset, and one listing the presets found for an unknown name (the caller says
// which key named it: `key` starts the message).
Preset load_preset(const std::string& name, const std::string& key = "robot.preset");

// The name of the preset whose URDF holds exactly the bytes of `urdf`, if any (none when
// `urdf` cannot be read: the caller reports that).
std::optional<std::string> preset_of_urdf(const fs::path& urdf);

}  // namespace uampc::config
