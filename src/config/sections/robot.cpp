// robot: the URDF, the arm chain, the base model and the initial state.
#include "config/sections/sections.hpp"
#include "plants/mujoco.hpp"
#include "world/data_dir.hpp"

#include <array>

namespace uampc::config {

namespace {

const Robot& load_robot(const Reader& r, Caches& c, const RobotSpec& spec) {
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
    if (ex.subject() == "chain")  // the problem says what to change
      throw usage_error("{}: robot: {}: the chain {}", r.where(r.given("robot.locked") ? "robot.locked" : fallback),
                        file, ex.problem());
    if (ex.subject() == "locked") throw usage_error("{}: robot: {}", r.where(at), ex.what());
    throw usage_error("{}: robot: {}: {} {}", r.where(at), file, setting, ex.problem());
  } catch (const Error& ex) {
    throw usage_error("{}: robot: {}", r.where(r.given("robot.urdf") ? "robot.urdf" : "robot"), ex.what());
  }
}

// robot.mujoco.model, and the model itself when this point's plant steps it: a file
// MuJoCo rejects, or one that is not the robot of robot.urdf, fails here with its message.
void read_mujoco(const Reader& r, Caches& c, RobotSpec& spec, const Robot& robot) {
  const auto model = r.path_at("robot.mujoco.model");
  if (!model && !c.default_mujoco_model) c.default_mujoco_model = data_file("fetch_mujoco.xml").lexically_normal();
  spec.mujoco.model = model ? *model : *c.default_mujoco_model;
  if (spec.plant != "mujoco") return;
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
  auto differs = [&](std::string_view key) {
    if (key == "robot.mujoco.model") return first.model != data_file("fetch_mujoco.xml").lexically_normal();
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

void read_robot(const Reader& r, Caches& c, RunSettings& s) {
  RobotSpec& spec = s.robot;
  const auto urdf = r.path_at("robot.urdf");
  if (!urdf && !c.default_urdf) c.default_urdf = data_file("fetch.urdf").lexically_normal();
  spec.urdf = urdf ? *urdf : *c.default_urdf;
  r.require_file("robot.urdf", r.get("robot.urdf"), "robot.urdf", spec.urdf);
  if (r.get("robot.locked").IsDefined()) {
    spec.locked.clear();
    for (const auto& e : r.entries_at("robot.locked", "joint name -> position (m or rad)")) {
      const auto shown = "robot.locked." + e.name;
      spec.locked.push_back({e.name, r.real(shown, e.value, shown, "a joint position (m or rad)")});
    }
  }

  const Robot& robot = load_robot(r, c, spec);
  read_mujoco(r, c, spec, robot);
  RobotState& x = s.initial;  // the heading is a plain key, read already
  x.base = r.vector_at<2>("robot.initial.base", x.base, "x_b, y_b in metres");
  const int n = robot.dims().joints;
  if (x.theta.size() != robot.dims().theta()) {  // another chain than the default state's: joints at 0
    const double heading = x.theta(0);
    x.theta = robot.rest_state().theta;
    x.theta(0) = heading;
  }

  const auto joints = r.get("robot.initial.joints");
  std::array<YAML::Node, kMaxJoints> written;  // per joint, where its value was given
  if (joints.IsDefined() && joints.IsMap()) {
    for (const auto& e : r.entries_at("robot.initial.joints", "joint name -> position (rad)")) {
      const auto shown = "robot.initial.joints." + e.name;
      const int j = robot.joint_index(e.name);
      if (j < 0) {
        std::vector<std::string> names;
        std::string list;
        for (const auto& info : robot.joints()) {
          names.push_back(info.name);
          list += (list.empty() ? "" : ", ") + info.name;
        }
        const auto near = nearest(e.name, names);
        r.fail(shown, e.key, "'{}' is not a joint of the chain {} -> {}{} (joints: {})", e.name, spec.root,
               spec.tip, near ? fmt::format("; did you mean '{}'?", *near) : "", list);
      }
      x.theta(1 + j) = r.real(shown, e.value, shown, "a joint position (rad)");
      written[static_cast<std::size_t>(j)] = e.value;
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
    }
  }
  for (int j = 0; j < n; ++j) {
    const auto& info = robot.joints()[static_cast<std::size_t>(j)];
    const double q = x.theta(1 + j);
    if (info.continuous || (q >= info.lower && q <= info.upper)) continue;
    const auto& node = written[static_cast<std::size_t>(j)];
    r.fail("robot.initial.joints", node.IsDefined() ? node : joints,
           "robot.initial.joints: {} = {} is outside the joint's limits [{}, {}]{}", info.name, real_text(q),
           real_text(info.lower), real_text(info.upper), node.IsDefined() ? "" : " (the default position)");
  }
}

void dump_robot(Dump& d, std::string_view key, const Experiment& e) {
  const RunSettings& s = e.grid.front().settings;
  if (key == "robot.urdf") {
    d.line("robot.urdf", yaml_string(s.robot.urdf.string()));
  } else if (key == "robot.mujoco.model") {
    d.line("robot.mujoco.model", yaml_string(s.robot.mujoco.model.string()));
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
