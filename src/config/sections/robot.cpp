// robot: the URDF, the arm chain, the base model and the initial state; each value the
// config does not give from the robot preset (config/presets.hpp) or the URDF, or refused.
#include "config/sections/sections.hpp"
#include "plants/mujoco.hpp"

#include <algorithm>
#include <array>
#include <set>

namespace uampc::config {

namespace {

const UrdfTree& urdf_tree(Caches& c, const fs::path& urdf);
std::vector<std::string> leaves_below(const UrdfTree& tree, const std::string& root);

const Robot& load_robot(const Reader& r, Caches& c, const RobotSpec& spec, const RobotOrigins& origins) {
  std::string key = fmt::format("{}\n{}\n{}\n{}\n{}\n{}", spec.urdf.string(), spec.root, spec.tip,
                                to_string(spec.base_model), spec.track_width, spec.max_wheel_speed);
  for (const auto& l : spec.locked) key += fmt::format("\n{}={}", l.name, l.value);
  if (auto it = c.robots.find(key); it != c.robots.end()) return it->second;
  try {
    return c.robots.emplace(key, Robot::load(spec)).first->second;
  } catch (const InputError& ex) {
    // The input the loader rejected, as the key that holds it; pointed at when the file gives it.
    const std::string setting = "robot." + ex.subject();
    const char* fallback = r.given("robot.urdf") ? "robot.urdf" : "robot";
    const std::string at = r.given(setting) ? setting : fallback;
    const std::string file = spec.urdf.string();
    // A value the file did not give: whose it is, and how to replace it.
    std::string note;
    if (const auto it = origins.of.find(setting); it != origins.of.end() && !r.given(setting))
      note = fmt::format(" ({} not given: the value is {}; give {} to change it)", setting,
                         it->second == "from the URDF" ? "the URDF's" : "the " + it->second + "'s", setting);
    if (ex.subject() == "chain")  // the problem says what to change
      throw usage_error("{}: robot: {}: the chain {}", r.where(r.given("robot.locked") ? "robot.locked" : fallback),
                        file, ex.problem());
    if (ex.subject() == "locked") throw usage_error("{}: robot: {}{}", r.where(at), ex.what(), note);
    // A tip is accepted when it is a link below the root: list those that end a chain.
    if (ex.subject() == "tip") {
      std::string ends;
      try {
        ends = fmt::format("; robot.tip must be a link below robot.root '{}' (links that end a chain below it: {})",
                           spec.root, fmt::join(leaves_below(urdf_tree(c, spec.urdf), spec.root), ", "));
      } catch (const Error&) {
      }
      throw usage_error("{}: robot: {}: {} {}{}{}", r.where(at), file, setting, ex.problem(), ends, note);
    }
    throw usage_error("{}: robot: {}: {} {}{}", r.where(at), file, setting, ex.problem(), note);
  } catch (const Error& ex) {
    throw usage_error("{}: robot: {}", r.where(r.given("robot.urdf") ? "robot.urdf" : "robot"), ex.what());
  }
}

// robot.mujoco.model, and the model itself when this point's plant steps it: a file
// MuJoCo rejects, or one that is not the robot of robot.urdf, fails here with its message.
void read_mujoco(const Reader& r, RobotSpec& spec, const Robot& robot, const Preset* preset,
                 RobotOrigins& origins) {
  const auto model = r.path_at("robot.mujoco.model");
  if (model) {
    spec.mujoco.model = *model;
  } else if (preset && preset->mujoco_model) {
    spec.mujoco.model = *preset->mujoco_model;
    origins.of["robot.mujoco.model"] = "preset " + preset->name;
  } else {
    spec.mujoco.model.clear();  // none; only the mujoco plant needs one
  }
  if (spec.plant != "mujoco") return;
  if (spec.mujoco.model.empty())
    r.fail("robot.mujoco.model", r.get("robot.mujoco.model"),
           "robot.mujoco.model must be given for robot.plant: mujoco, an MJCF file of the robot of robot.urdf "
           "(docs/physics.md): {}",
           preset ? fmt::format("the preset {} gives none", preset->name)
                  : fmt::format("no robot preset gives one for {}", spec.urdf.string()));
  r.require_file("robot.mujoco.model", r.get("robot.mujoco.model"), "robot.mujoco.model", spec.mujoco.model);
  try {
    load_mujoco_model(robot, spec);
  } catch (const Error& ex) {
    const char* at = r.given("robot.mujoco.model") ? "robot.mujoco.model" : "robot.plant";
    throw usage_error("{}: {}", r.where(at), ex.what());
  }
}

}  // namespace

void read_robot_experiment(const Reader& r, Experiment& e) {
  bool used = false;
  for (const auto& gp : e.grid) {
    const RunSettings& s = gp.settings;
    if (s.robot.plant != "mujoco") continue;
    used = true;
    const std::int64_t n = physics_steps_per_control_step(s.simulation.tau, s.robot.mujoco.timestep);
    if (n == 0 || n > kMaxPhysicsStepsPerControlStep) {
      std::string where;
      for (const auto& k : gp.coordinates) where += fmt::format("{}{} = {}", where.empty() ? " (at " : ", ", k.key, k.value);
      if (!where.empty()) where += ")";
      if (n == 0)
        r.fail("robot.mujoco.timestep", r.get("robot.mujoco.timestep"),
               "robot.mujoco.timestep = {} s must divide simulation.tau = {} s into a whole number of physics steps{}",
               real_text(s.robot.mujoco.timestep), real_text(s.simulation.tau), where);
      r.fail("robot.mujoco.timestep", r.get("robot.mujoco.timestep"),
             "robot.mujoco.timestep = {} s makes {} physics steps per control step of simulation.tau = {} s{}; at "
             "most {} are accepted (a timestep of at least {:.3g} s)",
             real_text(s.robot.mujoco.timestep), n, real_text(s.simulation.tau), where, kMaxPhysicsStepsPerControlStep,
             s.simulation.tau / static_cast<double>(kMaxPhysicsStepsPerControlStep));
    }
  }
  // A robot.mujoco key that would change something where nothing reads it is refused; one
  // at its default (as the resolved dump writes every key) changes nothing and passes.
  const MujocoSpec defaults, &first = e.grid.front().settings.robot.mujoco;
  // The model the preset of grid point 0 gives, if any: a given model equal to it changes nothing.
  const auto& origins0 = e.grid.front().settings.robot_origins;
  fs::path preset_model;
  if (origins0.preset != "none") {
    if (const auto m = load_preset(origins0.preset).mujoco_model) preset_model = *m;
  }
  auto differs = [&](std::string_view key) {
    if (key == "robot.mujoco.model") return first.model != preset_model;
    if (key == "robot.mujoco.timestep") return first.timestep != defaults.timestep;
    if (key == "robot.mujoco.servo_gain") return first.servo_gain != defaults.servo_gain;
    if (key == "robot.mujoco.gravity") return first.gravity != defaults.gravity;
    if (key == "robot.mujoco.coupling") return first.coupling != defaults.coupling;
    if (key == "robot.mujoco.stiffness") return first.stiffness != defaults.stiffness;
    return first.damping != defaults.damping;
  };
  bool spring = false;
  for (const auto& gp : e.grid)
    spring = spring || (gp.settings.robot.plant == "mujoco" && gp.settings.robot.mujoco.coupling == "spring");
  if (used && !spring) {
    for (const char* key : {"robot.mujoco.stiffness", "robot.mujoco.damping"}) {
      if (r.given(key) && differs(key))
        r.fail(key, r.get(key), "{} is the spring of robot.mujoco.coupling: spring, which no grid point uses", key);
    }
  }
  if (used) return;
  for (const char* key : {"robot.mujoco.model", "robot.mujoco.timestep", "robot.mujoco.servo_gain",
                          "robot.mujoco.gravity", "robot.mujoco.coupling", "robot.mujoco.stiffness",
                          "robot.mujoco.damping"}) {
    if (!r.given(key) || !differs(key)) continue;
    r.fail(key, r.get(key),
           "{} configures the mujoco plant, which no grid point uses (robot.plant is {}): remove it or set "
           "robot.plant: mujoco",
           key, e.grid.front().settings.robot.plant);
  }
}

namespace {

std::string list_of(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "none" : out;
}

const Preset& preset_named(const Reader& r, Caches& c, const std::string& name) {
  if (auto it = c.presets.find(name); it != c.presets.end()) return it->second;
  const bool given = r.given("robot.preset");
  try {
    return c.presets.emplace(name, load_preset(name, given ? "robot.preset" : "robot.preset (the default)"))
        .first->second;
  } catch (const Error& ex) {
    if (!given) throw usage_error("{}: {}", r.file(), ex.what());
    r.fail("robot.preset", r.get("robot.preset"), "{}", ex.what());
  }
}

// The preset of this point: the one named; else, with robot.urdf given, the one whose URDF
// has its bytes (the robot named is that preset's), else none; else the default preset.
const Preset* choose_preset(const Reader& r, Caches& c, RobotOrigins& origins) {
  if (r.given("robot.preset")) {
    const std::string name = r.text("robot.preset", r.get("robot.preset"), "robot.preset");
    if (name == "none") return nullptr;
    return &preset_named(r, c, name);
  }
  if (r.given("robot.urdf")) {
    const std::string urdf = r.path_at("robot.urdf")->string();
    auto it = c.urdf_presets.find(urdf);
    if (it == c.urdf_presets.end()) it = c.urdf_presets.emplace(urdf, preset_of_urdf(urdf)).first;
    if (!it->second) return nullptr;
    origins.of["robot.preset"] = "from the URDF";
    return &preset_named(r, c, *it->second);
  }
  return &preset_named(r, c, kDefaultPreset);
}

const UrdfTree& urdf_tree(Caches& c, const fs::path& urdf) {
  if (auto it = c.urdf_trees.find(urdf.string()); it != c.urdf_trees.end()) return it->second;
  return c.urdf_trees.emplace(urdf.string(), read_urdf_tree(urdf)).first->second;
}

// The links below `root` that are no link's parent: where an arm chain from it may end.
std::vector<std::string> leaves_below(const UrdfTree& tree, const std::string& root) {
  std::set<std::string> parents;
  for (const auto& [child, parent] : tree.parent) parents.insert(parent);
  std::vector<std::string> out;
  for (const auto& link : tree.links) {
    if (parents.count(link) || link == root) continue;
    // Up from the link to the root, at most one step per link (a cycle ends the walk).
    std::string at = link;
    for (std::size_t steps = 0; steps <= tree.links.size() && at != root; ++steps) {
      const auto up = tree.parent.find(at);
      if (up == tree.parent.end()) break;
      at = up->second;
    }
    if (at == root) out.push_back(link);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

void read_robot(const Reader& r, Caches& c, RunSettings& s) {
  RobotSpec& spec = s.robot;
  RobotOrigins& origins = s.robot_origins;
  origins = RobotOrigins{};
  const Preset* preset = choose_preset(r, c, origins);
  if (preset) origins.preset = preset->name;
  const std::string from_preset = preset ? "preset " + preset->name : "";
  const auto from = [&](const char* key, const std::string& origin) { origins.of[key] = origin; };
  // Why a value must be given: no preset, or one without it.
  const auto none_gives = [&](const char* what) {
    return preset ? fmt::format("the preset {} {} none", preset->name, what)
                  : fmt::format("no robot preset {} one for {}", what, spec.urdf.string());
  };

  if (const auto urdf = r.path_at("robot.urdf")) {
    spec.urdf = *urdf;
    r.require_file("robot.urdf", r.get("robot.urdf"), "robot.urdf", spec.urdf);
  } else if (preset) {
    spec.urdf = preset->urdf;
    from("robot.urdf", from_preset);
  } else {
    r.fail("robot.urdf", r.get("robot.preset"),
           "robot.urdf must be given with robot.preset: none (the URDF file of the robot; or name a preset: {})",
           list_of(preset_names()));
  }

  if (!r.given("robot.root")) {
    if (preset && preset->root) {
      spec.root = *preset->root;
      from("robot.root", from_preset);
    } else {
      spec.root = urdf_tree(c, spec.urdf).root;
      from("robot.root", "from the URDF");
    }
  }
  if (!r.given("robot.tip")) {
    if (!preset || !preset->tip)
      r.fail("robot.tip", r.get("robot.tip"),
             "robot.tip must be given, the link that ends the arm chain below robot.root '{}' (links that end a "
             "chain below it: {}): {}",
             spec.root, list_of(leaves_below(urdf_tree(c, spec.urdf), spec.root)), none_gives("names"));
    spec.tip = *preset->tip;
    from("robot.tip", from_preset);
  }
  if (r.get("robot.locked").IsDefined()) {
    spec.locked.clear();
    for (const auto& e : r.entries_at("robot.locked", "joint name -> position (m or rad)")) {
      const auto shown = "robot.locked." + e.name;
      spec.locked.push_back({e.name, r.real(shown, e.value, shown, "a joint position (m or rad)")});
    }
  } else if (preset && preset->locked) {
    spec.locked = *preset->locked;
    from("robot.locked", from_preset);
  } else {
    spec.locked.clear();  // the default: no joint locked
  }
  if (!r.given("robot.base_model") && preset && preset->base_model) {
    spec.base_model = *preset->base_model;
    from("robot.base_model", from_preset);
  }
  // A wheeled base has no size or speed a URDF of the arm would say: the preset's, or given.
  const auto wheel_value = [&](const char* key, double& value, const std::optional<double>& preset_value,
                               const char* what) {
    if (r.given(key) || spec.base_model == BaseModel::fixed) return;  // a fixed base has no wheels
    if (!preset_value)
      r.fail(key, r.get(key), "{} must be given for the base model {}, {}: {}", key, to_string(spec.base_model), what,
             none_gives("gives"));
    value = *preset_value;
    from(key, from_preset);
  };
  wheel_value("robot.track_width", spec.track_width, preset ? preset->track_width : std::nullopt,
              "a number > 0, the metres between the wheels");
  wheel_value("robot.max_wheel_speed", spec.max_wheel_speed, preset ? preset->max_wheel_speed : std::nullopt,
              "a number > 0, the wheels' surface speed limit in m/s");

  const Robot& robot = load_robot(r, c, spec, origins);
  c.robot = &robot;
  read_mujoco(r, spec, robot, preset, origins);
  RobotState& x = s.initial;  // the heading is a plain key, read already
  x.base = r.vector_at<2>("robot.initial.base", x.base, "x_b, y_b in metres");
  const int n = robot.dims().joints;
  if (x.theta.size() != robot.dims().theta()) {  // another chain than the default state's: joints at 0
    const double heading = x.theta(0);
    x.theta = robot.rest_state().theta;
    x.theta(0) = heading;
  }

  // Each joint's start: the config's, else the preset's, else the URDF's zero clipped into
  // the joint's limits.
  enum class From { config, preset_default, urdf_default };
  std::array<From, kMaxJoints> origin{};
  for (int j = 0; j < n; ++j) {
    const auto& info = robot.joints()[static_cast<std::size_t>(j)];
    x.theta(1 + j) = info.continuous ? 0.0 : std::clamp(0.0, info.lower, info.upper);
    origin[static_cast<std::size_t>(j)] = From::urdf_default;
  }
  const auto joint_list = [&] {
    std::string list;
    for (const auto& info : robot.joints()) list += (list.empty() ? "" : ", ") + info.name;
    return list;
  };
  if (preset && preset->joints) {
    const PresetJoints& pj = *preset->joints;
    if (!pj.named.empty()) {
      for (const auto& [name, q] : pj.named) {
        const int j = robot.joint_index(name);
        if (j < 0)
          throw usage_error("{}: robot: preset {} ({}): initial.joints names '{}', not a joint of the chain {} -> {} "
                            "(joints: {}); give robot.initial.joints",
                            r.where("robot.initial.joints"), preset->name, pj.where, name, spec.root, spec.tip,
                            joint_list());
        x.theta(1 + j) = q;
        origin[static_cast<std::size_t>(j)] = From::preset_default;
      }
    } else {
      if (pj.list.size() != static_cast<std::size_t>(n))
        throw usage_error("{}: robot: preset {} ({}): initial.joints lists {} positions, but the chain {} -> {} has {} "
                          "joints; give robot.initial.joints",
                          r.where("robot.initial.joints"), preset->name, pj.where, pj.list.size(), spec.root,
                          spec.tip, n);
      for (int j = 0; j < n; ++j) {
        x.theta(1 + j) = pj.list[static_cast<std::size_t>(j)];
        origin[static_cast<std::size_t>(j)] = From::preset_default;
      }
    }
  }

  const auto joints = r.get("robot.initial.joints");
  std::array<YAML::Node, kMaxJoints> written;  // per joint, where its value was given
  if (joints.IsDefined() && joints.IsMap()) {
    for (const auto& e : r.entries_at("robot.initial.joints", "joint name -> position (rad)")) {
      const auto shown = "robot.initial.joints." + e.name;
      const int j = robot.joint_index(e.name);
      if (j < 0) {
        std::vector<std::string> names;
        for (const auto& info : robot.joints()) names.push_back(info.name);
        const auto near = nearest(e.name, names);
        r.fail(shown, e.key, "'{}' is not a joint of the chain {} -> {}{} (joints: {})", e.name, spec.root,
               spec.tip, near ? fmt::format("; did you mean '{}'?", *near) : "", joint_list());
      }
      x.theta(1 + j) = r.real(shown, e.value, shown, "a joint position (rad)");
      written[static_cast<std::size_t>(j)] = e.value;
      origin[static_cast<std::size_t>(j)] = From::config;
    }
  } else if (joints.IsDefined()) {
    if (!joints.IsSequence() || joints.size() != static_cast<std::size_t>(n))
      r.fail("robot.initial.joints", joints,
             "robot.initial.joints must be a list of {} joint positions (rad or m, one per joint of the chain) or a "
             "map joint name -> position, got {}",
             n, value_text(joints));
    for (int j = 0; j < n; ++j) {
      x.theta(1 + j) = r.real("robot.initial.joints", joints[j], fmt::format("robot.initial.joints[{}]", j),
                              "a joint position (rad)");
      written[static_cast<std::size_t>(j)] = joints[j];
      origin[static_cast<std::size_t>(j)] = From::config;
    }
  }
  const auto any = [&](From f) { return std::find(origin.begin(), origin.begin() + n, f) != origin.begin() + n; };
  if (any(From::preset_default)) from("robot.initial.joints", from_preset);
  else if (any(From::urdf_default)) from("robot.initial.joints", "from the URDF");
  for (int j = 0; j < n; ++j) {
    const auto& info = robot.joints()[static_cast<std::size_t>(j)];
    const double q = x.theta(1 + j);
    if (info.continuous || (q >= info.lower && q <= info.upper)) continue;
    // (A default-made YAML::Node is defined, a null: whether the file wrote it is origin's.)
    const auto& node = written[static_cast<std::size_t>(j)];
    if (origin[static_cast<std::size_t>(j)] == From::config)
      r.fail("robot.initial.joints", node, "robot.initial.joints: {} = {} is outside the joint's limits [{}, {}]",
             info.name, real_text(q), real_text(info.lower), real_text(info.upper));
    // Only a preset's position can be out of range (the URDF's is clipped into it): say
    // whose it is and how to replace it.
    throw usage_error("{}: robot.initial.joints: {} = {} is outside the joint's limits [{}, {}] in {}: not given, the "
                      "position is the preset {}'s ({}); give robot.initial.joints, a list of {} positions (rad) or "
                      "a map joint name -> position, within the limits",
                      r.file(), info.name, real_text(q), real_text(info.lower), real_text(info.upper),
                      spec.urdf.string(), preset->name, preset->joints->where, n);
  }
}

void dump_robot(Dump& d, std::string_view key, const Experiment& e) {
  const RunSettings& s = e.grid.front().settings;
  if (key == "robot.preset") {
    d.line("robot.preset", yaml_string(s.robot_origins.preset));
  } else if (key == "robot.urdf") {
    d.line("robot.urdf", yaml_string(s.robot.urdf.string()));
  } else if (key == "robot.mujoco.model") {
    d.line("robot.mujoco.model", s.robot.mujoco.model.empty() ? "null" : yaml_string(s.robot.mujoco.model.string()));
  } else if (key == "robot.locked") {
    std::string locked = "{";
    for (const auto& l : s.robot.locked)
      locked += fmt::format("{}{}: {}", locked.size() > 1 ? ", " : "", yaml_string(l.name), real_text(l.value));
    d.line("robot.locked", locked + "}");
  } else if (key == "robot.initial.base") {
    d.line("robot.initial.base", list_text(s.initial.base));
  } else if (key == "robot.initial.joints") {
    d.line("robot.initial.joints", list_text(s.initial.theta.tail(s.initial.theta.size() - 1)));
  }
}

void identify_robot(Identity& id, std::string_view key, const Experiment&, const RunSettings& s) {
  if (key == "robot.urdf") {
    id.file(s.robot.urdf);
  } else if (key == "robot.mujoco.model") {
    // The model's bytes when a point steps it; otherwise only that it is not read.
    // The files it includes and names count too: MuJoCo reads them.
    if (s.robot.plant == "mujoco") id.mujoco_model(s.robot.mujoco.model);
    else id.text("unused");
  } else if (key == "robot.locked") {
    id.integer(static_cast<long long>(s.robot.locked.size()));
    for (const auto& l : s.robot.locked) id.text(l.name).real(l.value);
  } else if (key == "robot.initial.base") {
    id.matrix(s.initial.base);
  } else if (key == "robot.initial.joints") {
    id.matrix(s.initial.theta.tail(s.initial.theta.size() - 1));
  }
}

}  // namespace uampc::config
