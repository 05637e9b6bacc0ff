#include "config/config_schema.hpp"

#include <algorithm>
#include <cctype>
#include <limits>
#include <type_traits>

#include <fmt/format.h>

#include "config/yaml_reader.hpp"
#include "experiment/experiment.hpp"
#include "plants/plant.hpp"
#include "robot/robot.hpp"
#include "suggest.hpp"
#include "world/human.hpp"

namespace uampc::config {

namespace {

using K = KeyKind;

// Fields: `get` is a generic lambda returning a reference to the setting, so that one
// lambda serves reading (non-const) and showing (const).
template <typename Get>
Field run_integer(long long lo, long long hi, std::string accepted, Get get) {
  Field f;
  f.read_run = [=](const Reader& r, std::string_view path, RunSettings& s) {
    auto& v = get(s);
    v = static_cast<std::remove_reference_t<decltype(v)>>(r.integer_at(path, v, lo, hi, accepted));
  };
  f.text_run = [=](const RunSettings& s) { return std::to_string(get(s)); };
  return f;
}

template <typename Ok, typename Get>
Field run_real(std::string accepted, Ok ok, Get get) {
  Field f;
  f.read_run = [=](const Reader& r, std::string_view path, RunSettings& s) {
    get(s) = r.real_at(path, get(s), accepted, ok);
  };
  f.text_run = [=](const RunSettings& s) { return real_text(get(s)); };
  return f;
}

template <typename Get>
Field run_name(Get get) {
  Field f;
  f.read_run = [=](const Reader& r, std::string_view path, RunSettings& s) { get(s) = r.text_at(path, get(s)); };
  f.text_run = [=](const RunSettings& s) { return yaml_string(get(s)); };
  return f;
}

// An enum written as one of `choices`; parse and name convert.
template <typename Get, typename Parse, typename Name>
Field run_choice(std::vector<std::string> choices, Get get, Parse parse, Name name) {
  Field f;
  f.read_run = [=](const Reader& r, std::string_view path, RunSettings& s) {
    get(s) = parse(r.choice_at(path, name(get(s)), choices));
  };
  f.text_run = [=](const RunSettings& s) { return std::string(name(get(s))); };
  return f;
}

template <typename Get>
Field run_boolean(Get get) {
  Field f;
  f.read_run = [=](const Reader& r, std::string_view path, RunSettings& s) { get(s) = r.boolean_at(path, get(s)); };
  f.text_run = [=](const RunSettings& s) { return get(s) ? "true" : "false"; };
  return f;
}

template <typename Get>
Field experiment_integer(long long lo, long long hi, std::string accepted, Get get) {
  Field f;
  f.read_experiment = [=](const Reader& r, std::string_view path, Experiment& e) {
    auto& v = get(e);
    v = static_cast<std::remove_reference_t<decltype(v)>>(r.integer_at(path, v, lo, hi, accepted));
  };
  f.text_experiment = [=](const Experiment& e) { return std::to_string(get(e)); };
  return f;
}

template <typename Get, typename Parse, typename Name>
Field experiment_choice(std::vector<std::string> choices, Get get, Parse parse, Name name) {
  Field f;
  f.read_experiment = [=](const Reader& r, std::string_view path, Experiment& e) {
    get(e) = parse(r.choice_at(path, name(get(e)), choices));
  };
  f.text_experiment = [=](const Experiment& e) { return std::string(name(get(e))); };
  return f;
}

template <typename Get>
Field experiment_boolean(Get get) {
  Field f;
  f.read_experiment = [=](const Reader& r, std::string_view path, Experiment& e) {
    get(e) = r.boolean_at(path, get(e));
  };
  f.text_experiment = [=](const Experiment& e) { return get(e) ? "true" : "false"; };
  return f;
}

const auto kAny = [](double) { return true; };
const auto kPositive = [](double v) { return v > 0; };
const auto kNonNegative = [](double v) { return v >= 0; };
// The MuJoCo plant's factors, bounded where a value would make its forces overflow
// (docs/config.md): far beyond any servo or any human hold (a human arm's endpoint
// stiffness is of the order of 10^2 to 10^3 N/m).
constexpr double kMaxServoGain = 1e4;
constexpr double kMaxStiffness = 1e6;
constexpr double kMaxDamping = 1e5;

// Every key of an experiment file. Order is the order of docs/config.md and of the
// resolved dump. A key with a Field is read and dumped from this line alone.
const std::vector<KeyInfo> kKeys = {
    {"robot", K::section, false, false, {}},
    // The robot's defaults (config/presets.hpp): decided by the keys below, so not itself
    // part of the identity.
    {"robot.preset", K::value, false, false, {}, false},
    {"robot.urdf", K::value, true, true, {}},
    {"robot.root", K::value, true, false, run_name([](auto& s) -> auto& { return s.robot.root; })},
    {"robot.tip", K::value, true, false, run_name([](auto& s) -> auto& { return s.robot.tip; })},
    {"robot.locked", K::names, false, false, {}},
    {"robot.base_model", K::value, true, false,
     run_choice({"differential_drive", "unicycle", "heading_only", "fixed", "holonomic"},
                [](auto& s) -> auto& { return s.robot.base_model; },
                parse_base_model, [](BaseModel m) { return to_string(m); })},
    {"robot.track_width", K::value, true, false,
     run_real("a number > 0 (metres between the wheels)", kPositive,
              [](auto& s) -> auto& { return s.robot.track_width; })},
    {"robot.limits", K::value, true, false,
     run_choice({"enforce", "ignore"}, [](auto& s) -> auto& { return s.robot.enforce_limits; },
                [](const std::string& v) { return v == "enforce"; },
                [](bool enforce) { return enforce ? "enforce" : "ignore"; })},
    {"robot.plant", K::value, true, false,
     run_choice(plant_kind_names(), [](auto& s) -> auto& { return s.robot.plant; },
                [](const std::string& v) { return v; }, [](const std::string& v) { return v; })},
    {"robot.max_wheel_speed", K::value, true, false,
     run_real("a number > 0 (m/s, the wheels' surface speed limit)", kPositive,
              [](auto& s) -> auto& { return s.robot.max_wheel_speed; })},
    {"robot.initial", K::section, false, false, {}},
    {"robot.initial.heading", K::value, true, false,
     run_real("a number (rad)", kAny, [](auto& s) -> auto& { return s.initial.theta(0); })},
    {"robot.initial.base", K::value, true, false, {}},
    {"robot.initial.joints", K::value, true, false, {}},  // a list of 7 or a map joint -> value
    // robot.mujoco: read by the mujoco plant only (docs/physics.md).
    {"robot.mujoco", K::section, false, false, {}},
    {"robot.mujoco.model", K::value, true, true, {}},
    {"robot.mujoco.timestep", K::value, true, false,
     run_real("a number > 0 (s, the physics step; it must divide simulation.tau)", kPositive,
              [](auto& s) -> auto& { return s.robot.mujoco.timestep; })},
    {"robot.mujoco.servo_gain", K::value, true, false,
     run_real("a number > 0 and at most 1e4 (the factor on every servo's gain kv)",
              [](double v) { return v > 0 && v <= kMaxServoGain; },
              [](auto& s) -> auto& { return s.robot.mujoco.servo_gain; })},
    {"robot.mujoco.gravity", K::value, true, false, run_boolean([](auto& s) -> auto& { return s.robot.mujoco.gravity; })},
    {"robot.mujoco.coupling", K::value, true, false,
     run_choice({"none", "spring"}, [](auto& s) -> auto& { return s.robot.mujoco.coupling; },
                [](const std::string& v) { return v; }, [](const std::string& v) { return v; })},
    {"robot.mujoco.stiffness", K::value, true, false,
     run_real("a number between 0 and 1e6 (N/m, the human's spring to the tip)",
              [](double v) { return v >= 0 && v <= kMaxStiffness; },
              [](auto& s) -> auto& { return s.robot.mujoco.stiffness; })},
    {"robot.mujoco.damping", K::value, true, false,
     run_real("a number between 0 and 1e5 (N s/m, the human's damper to the tip)",
              [](double v) { return v >= 0 && v <= kMaxDamping; },
              [](auto& s) -> auto& { return s.robot.mujoco.damping; })},
    {"simulation", K::section, false, false, {}},
    {"simulation.steps", K::value, true, false,
     run_integer(1, 100'000'000, "an integer >= 1 (control steps T)", [](auto& s) -> auto& { return s.simulation.steps; })},
    {"simulation.tau", K::value, true, false,
     run_real("a number > 0 (seconds per step)", kPositive, [](auto& s) -> auto& { return s.simulation.tau; })},
    {"simulation.unreachable_error", K::value, true, false,
     run_real("a number > 0 (m: a position error above it counts towards the unreachable flag)", kPositive,
              [](auto& s) -> auto& { return s.simulation.unreachable_error; })},
    {"simulation.unreachable_steps", K::value, true, false,
     run_integer(0, 100'000'000, "an integer >= 0 (consecutive steps above unreachable_error that flag a run)",
                 [](auto& s) -> auto& { return s.simulation.unreachable_steps; })},
    {"controller", K::section, false, false, {}},
    {"controller.horizon", K::value, true, false,
     run_integer(1, kMaxHorizon, fmt::format("an integer between 1 and {} (steps of the MPC horizon H)", kMaxHorizon),
                 [](auto& s) -> auto& { return s.controller.horizon; })},
    {"controller.Q", K::value, true, false, {}},
    {"controller.R", K::value, true, false, {}},
    // controllers.<name>.kind and .<parameter>: the kind's table (controllers/registry.hpp).
    {"controllers", K::names, false, false, {}},
    {"baseline", K::value, false, false, {}},
    {"human", K::section, false, false, {}},
    {"human.process", K::value, true, false,
     run_choice({"random_walk", "offset"}, [](auto& s) -> auto& { return s.human.process; }, parse_human_process,
                [](HumanProcess p) { return to_string(p); })},
    {"human.mu", K::value, true, false, {}},
    {"human.stddev", K::value, true, false, {}},
    {"human.covariance", K::value, true, false, {}},
    {"human.scale", K::value, true, false,
     run_real("a number >= 0 (q, multiplies the covariance)", kNonNegative,
              [](auto& s) -> auto& { return s.human.scale; })},
    {"human.segments", K::value, true, false, {}},
    {"human.replay", K::value, true, true, {}},
    {"human.draws", K::value, false, false,
     experiment_choice({"common", "independent"}, [](auto& e) -> auto& { return e.draws; },
                       [](const std::string& v) { return v == "independent" ? HumanDraws::independent : HumanDraws::common; },
                       [](HumanDraws d) { return d == HumanDraws::independent ? "independent" : "common"; })},
    {"trajectories", K::names, false, true, {}},
    {"trajectory", K::value, true, false, {}},
    {"seed", K::value, false, false, {}},
    {"trials", K::value, false, false,
     experiment_integer(1, std::numeric_limits<int>::max(), "an integer >= 1 (Monte Carlo trials per grid point)",
                        [](auto& e) -> auto& { return e.trials; })},
    {"sweep", K::names, false, false, {}},
    {"output", K::section, false, false, {}},
    // Shards share OUT but may be started with other --out paths to it (a shared disk
    // mounted elsewhere): where the files go decides nothing in them.
    {"output.directory", K::value, false, true, {}, false},
    {"output.per_step", K::value, false, false,
     experiment_boolean([](auto& e) -> auto& { return e.output.per_step; })},
    {"output.trials", K::value, false, false, experiment_boolean([](auto& e) -> auto& { return e.output.trials; })},
    {"output.reference", K::value, false, true, {}},
};

// Symbols of the paper that users type for keys of another name.
struct Alias {
  std::string_view word;
  std::string_view key;
};
const Alias kAliases[] = {
    {"Sigma", "human.covariance"}, {"sigma", "human.covariance"}, {"q", "human.scale"},
    {"T", "simulation.steps"},     {"H", "controller.horizon"},   {"dt", "simulation.tau"},
    {"std", "human.stddev"},
};

const char* kNamedParents[] = {"robot.locked", "robot.initial.joints", "trajectories", "controllers"};

std::vector<std::string> children_of(std::string_view parent) {
  std::vector<std::string> out;
  for (const auto& k : kKeys) {
    if (parent_of(k.path) == parent) out.emplace_back(leaf_of(k.path));
  }
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

const std::vector<KeyInfo>& all_keys() { return kKeys; }

const KeyInfo* find_key(std::string_view path) {
  for (const auto& k : kKeys) {
    if (k.path == path) return &k;
  }
  return nullptr;
}

std::string_view parent_of(std::string_view path) {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? std::string_view{} : path.substr(0, dot);
}

std::string_view leaf_of(std::string_view path) {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    parts.emplace_back(path.substr(start, dot == std::string_view::npos ? path.npos : dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

std::optional<std::string_view> named_entry_parent(std::string_view path) {
  for (const char* p : kNamedParents) {
    const std::string_view parent = p;
    if (path.size() > parent.size() + 1 && path.substr(0, parent.size()) == parent &&
        path[parent.size()] == '.') {
      const auto name = path.substr(parent.size() + 1);
      if (name.find('.') == std::string_view::npos) return parent;
    }
  }
  return std::nullopt;
}

std::optional<std::string_view> controller_parameter(std::string_view path) {
  const auto parts = split_path(path);
  // controllers.NAME.KEY, or controllers.NAME.GROUP.KEY for a grouped parameter (pose.every).
  if (parts.size() != 3 && parts.size() != 4) return std::nullopt;
  if (parts[0] != "controllers" || parts[1].empty() || parts[2].empty()) return std::nullopt;
  if (parts.size() == 4 && parts[3].empty()) return std::nullopt;
  return leaf_of(path);
}

bool is_sweepable(std::string_view path) {
  if (const auto* k = find_key(path)) return k->sweepable;
  if (const auto p = controller_parameter(path)) return *p != "kind";
  const auto parent = named_entry_parent(path);
  return parent && *parent != "trajectories" && *parent != "controllers";
}

bool is_settable(std::string_view path) {
  for (const auto& part : split_path(path)) {
    if (part.empty()) return false;
  }
  if (find_key(path) || named_entry_parent(path)) return true;
  if (const auto parts = split_path(path); parts.size() == 3 && parts[0] == "trajectories" &&
                                           (parts[2] == "shape" || parts[2] == "scale" || parts[2] == "orientation"))
    return true;  // a key of a placed shape (sections/trajectories.cpp checks the rest)
  if (path.substr(0, 12) == "controllers.") return true;  // checked against the kind when read
  if (path.substr(0, 6) == "sweep.") {
    // Known keys that cannot be swept are let through to the axis check, which says why.
    const auto axis = path.substr(6);
    return is_sweepable(axis) || find_key(axis) || axis.substr(0, 12) == "controllers.";
  }
  return false;
}

std::string unknown_key_hint(std::string_view path) {
  const auto parent = parent_of(path);
  const auto leaf = leaf_of(path);
  const auto siblings = children_of(parent);
  const auto full = [&](const std::string& leaf_name) {
    return parent.empty() ? leaf_name : fmt::format("{}.{}", parent, leaf_name);
  };
  // Only the case differs: certainly the sibling.
  for (const auto& s : siblings) {
    if (edit_distance(leaf, s) == 0) return did_you_mean(full(s));
  }
  for (const auto& a : kAliases) {
    if (a.word == leaf) return did_you_mean(a.key);
  }
  // The right key in the wrong section.
  for (const auto& k : kKeys) {
    if (leaf_of(k.path) == leaf && parent_of(k.path) != parent)
      return did_you_mean(k.path);
  }
  if (auto n = nearest(leaf, siblings)) return did_you_mean(full(*n));
  if (parent.empty()) return fmt::format(" (valid top-level keys: {})", join(siblings));
  return fmt::format(" (valid keys of {}: {})", parent, join(siblings));
}

std::string unknown_path_hint(std::string_view path, bool sweep_axis) {
  std::vector<std::string> candidates;
  for (const auto& k : kKeys) {
    if (!sweep_axis || k.sweepable) candidates.emplace_back(k.path);
  }
  if (auto n = nearest(path, candidates)) return did_you_mean(*n);
  // A misspelt section: search the keys of the nearest section.
  const auto parts = split_path(path);
  if (parts.size() == 2) {
    std::vector<std::string> sections;
    for (const auto& k : kKeys) {
      if (k.kind == KeyKind::section && parent_of(k.path).empty()) sections.emplace_back(k.path);
    }
    if (auto s = nearest(parts[0], sections)) {
      const std::string guess = fmt::format("{}.{}", *s, parts[1]);
      if (find_key(guess)) return did_you_mean(guess);
    }
  }
  for (const auto& a : kAliases) {
    if (a.word == leaf_of(path)) return did_you_mean(a.key);
  }
  return sweep_axis ? " (a sweep axis is a key of robot, simulation, controller or human, trajectory, or a "
                      "parameter of a controller, controllers.NAME.KEY)"
                    : " (see docs/config.md for the keys)";
}

}  // namespace uampc::config
