#include "config/presets.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "config/yaml_reader.hpp"
#include "error.hpp"
#include "suggest.hpp"
#include "world/data_dir.hpp"

namespace uampc::config {

namespace {

// The keys a preset may hold: those of the robot section that describe the robot itself
// (not the plant, the limits switch or where the run starts in the world).
const std::vector<std::string> kPresetKeys = {"urdf",      "root",           "tip",    "locked", "base_model",
                                              "track_width", "max_wheel_speed", "initial", "mujoco"};

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::optional<std::string> slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  if (!in && !in.eof()) return std::nullopt;
  return s.str();
}

// Unknown keys of the map at `path` ("" for the top) of a preset file.
void check_keys(const Reader& r, const std::string& path, const std::vector<std::string>& keys) {
  const YAML::Node node = path.empty() ? r.root() : r.get(path);
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsMap())
    r.fail(path, node, "{} must be a map of keys ({}), got {}", path.empty() ? "a preset" : path, join(keys),
           value_text(node));
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = it->first.IsScalar() ? it->first.Scalar() : value_text(it->first);
    if (std::find(keys.begin(), keys.end(), name) != keys.end()) continue;
    const std::string full = path.empty() ? name : path + "." + name;
    const auto near = nearest(name, keys);
    r.fail(full, it->first, "unknown key '{}' in a robot preset{} (keys of a preset: {})", full,
           near ? fmt::format("; did you mean '{}'?", path.empty() ? *near : path + "." + *near) : "", join(keys));
  }
}

}  // namespace

fs::path preset_dir() { return data_dir() / "presets"; }

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(preset_dir(), ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() == ".yaml" && it->is_regular_file(ec)) names.push_back(it->path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Preset load_preset(const std::string& name, const std::string& key) {
  const auto names = preset_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    const auto near = nearest(name, names);
    throw usage_error("{} '{}' is not a robot preset{} (presets found in {}: {}; or none, for a robot described "
                      "by robot.urdf and the robot keys alone)",
                      key, visible_text(name), near ? fmt::format("; did you mean '{}'?", *near) : "",
                      preset_dir().string(), names.empty() ? "none" : join(names));
  }
  Preset p;
  p.name = name;
  p.file = (preset_dir() / (name + ".yaml")).lexically_normal();
  const std::string file = p.file.string();
  const auto text = slurp(p.file);
  if (!text) throw usage_error("{}: cannot read the robot preset", file);
  Tree tree;
  try {
    tree.root = YAML::Load(*text);
  } catch (const YAML::Exception& ex) {
    throw usage_error("{}: robot preset {}: not valid YAML: {}", mark_text(file, ex.mark), name, ex.msg);
  }
  if (!tree.root.IsDefined() || tree.root.IsNull()) tree.root = YAML::Node(YAML::NodeType::Map);
  const Reader r(file, p.file.parent_path(), std::move(tree));
  check_keys(r, "", kPresetKeys);
  check_keys(r, "initial", {"joints"});
  check_keys(r, "mujoco", {"model"});

  const auto urdf = r.path_at("urdf");
  if (!urdf) r.fail("urdf", r.get("urdf"), "a robot preset must name its URDF: urdf: FILE (relative to the preset)");
  r.require_file("urdf", r.get("urdf"), "urdf", *urdf);
  p.urdf = *urdf;
  if (r.get("root").IsDefined()) p.root = r.text("root", r.get("root"), "root");
  if (r.get("tip").IsDefined()) p.tip = r.text("tip", r.get("tip"), "tip");
  if (r.get("locked").IsDefined()) {
    p.locked.emplace();
    for (const auto& e : r.entries_at("locked", "joint name -> position (m or rad)"))
      p.locked->push_back({e.name, r.real("locked." + e.name, e.value, "locked." + e.name, "a joint position (m or rad)")});
  }
  if (r.get("base_model").IsDefined())
    p.base_model = parse_base_model(r.choice("base_model", r.get("base_model"), {"differential_drive", "unicycle", "heading_only"}));
  const auto positive = [](double v) { return v > 0; };
  if (r.get("track_width").IsDefined())
    p.track_width = r.real_at("track_width", 0.0, "a number > 0 (metres between the wheels)", positive);
  if (r.get("max_wheel_speed").IsDefined())
    p.max_wheel_speed = r.real_at("max_wheel_speed", 0.0, "a number > 0 (m/s, the wheels' surface speed limit)", positive);
  if (const auto joints = r.get("initial.joints"); joints.IsDefined()) {
    PresetJoints j;
    j.where = mark_text(file, joints.Mark());
    if (joints.IsMap()) {
      for (const auto& e : r.entries_at("initial.joints", "joint name -> position (rad)"))
        j.named.emplace_back(e.name, r.real("initial.joints." + e.name, e.value, "initial.joints." + e.name,
                                            "a joint position (rad)"));
    } else if (joints.IsSequence()) {
      for (std::size_t i = 0; i < joints.size(); ++i)
        j.list.push_back(r.real("initial.joints", joints[i], fmt::format("initial.joints[{}]", i), "a joint position (rad)"));
    } else {
      r.fail("initial.joints", joints,
             "initial.joints must be a list of joint positions (rad) in chain order or a map joint name -> position, "
             "got {}",
             value_text(joints));
    }
    p.joints = std::move(j);
  }
  if (const auto model = r.path_at("mujoco.model")) {
    r.require_file("mujoco.model", r.get("mujoco.model"), "mujoco.model", *model);
    p.mujoco_model = *model;
  }
  return p;
}

std::optional<std::string> preset_of_urdf(const fs::path& urdf) {
  const auto bytes = slurp(urdf);
  if (!bytes) return std::nullopt;
  for (const auto& name : preset_names()) {
    const Preset p = load_preset(name);
    if (const auto theirs = slurp(p.urdf); theirs && *theirs == *bytes) return name;
  }
  return std::nullopt;
}

}  // namespace uampc::config
