// trajectories and trajectory: the nominal trajectories and the one a run follows.
#include "config/sections/sections.hpp"

#include "world/trajectory.hpp"
#include "world/trajectory_shapes.hpp"

namespace uampc::config {

namespace {

// trajectories.NAME: {shape, scale, orientation}, a shipped shape placed at the robot's
// start (docs/trajectories.md). The start pose is left to the caller.
ShapePlacement read_shape(const Reader& r, const std::string& shown, const YAML::Node& n) {
  static const std::vector<std::string> keys = {"shape", "scale", "orientation"};
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : value_text(it->first);
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
    const auto near = nearest(key, keys);
    r.fail(shown, it->first, "unknown key '{}' in {}{} (a placed shape has shape, scale and orientation)", key, shown,
           near ? fmt::format("; did you mean '{}'?", *near) : "");
  }
  ShapePlacement p;
  const auto shape = lookup(n, "shape");
  if (!shape.IsDefined())
    r.fail(shown, n, "{} must name its shape: {}.shape, one of {} (or give a trajectory CSV file instead of a map)",
           shown, shown, fmt::join(shipped_trajectory_names(), " | "));
  p.shape = r.choice(shown + ".shape", shape, shipped_trajectory_names());
  if (const auto scale = lookup(n, "scale"); scale.IsDefined()) {
    p.scale = r.real(shown + ".scale", scale, shown + ".scale", "a number > 0 (the factor on the shape's displacement)");
    if (!(p.scale > 0))
      r.fail(shown + ".scale", scale, "{}.scale must be a number > 0 (the factor on the shape's displacement), got {}",
             shown, value_text(scale));
  }
  if (const auto o = lookup(n, "orientation"); o.IsDefined()) p.hold_orientation = r.choice(shown + ".orientation", o, {"start", "level"}) == "start";
  return p;
}

std::string shape_text(const ShapePlacement& p) {
  return fmt::format("{{shape: {}, scale: {}, orientation: {}}}", p.shape, real_text(p.scale),
                     p.hold_orientation ? "start" : "level");
}

}  // namespace

void read_trajectories(const Reader& r, Caches& c, RunSettings& s) {
  const auto entries = r.entries_at("trajectories", "name -> trajectory CSV file or placed shape");
  if (entries.empty())
    r.fail("trajectories", r.get("trajectories"),
           "trajectories must name at least one trajectory CSV file (e.g. trajectories: {{A: A.csv}}) or placed shape "
           "(e.g. trajectories: {{A: {{shape: A, scale: 0.1}}}})");
  std::vector<std::string> names;
  std::string list;
  for (const auto& e : entries) {
    const auto shown = "trajectories." + e.name;
    if (e.value.IsMap()) {
      read_shape(r, shown, e.value);
    } else {
      const auto file = r.resolve(shown, e.value, shown);
      r.require_file(shown, e.value, shown, file);
    }
    names.push_back(e.name);
    list += (list.empty() ? "" : ", ") + e.name;
  }
  const auto n = r.get("trajectory");
  if (!n.IsDefined()) {
    if (entries.size() > 1)
      r.fail("trajectory", n,
             "trajectory is required when several trajectories are defined ({}): choose one, or sweep "
             "over trajectory",
             list);
    s.trajectory = entries.front().name;
  } else {
    s.trajectory = r.text("trajectory", n, "trajectory");
    if (std::find(names.begin(), names.end(), s.trajectory) == names.end()) {
      const auto near = nearest(s.trajectory, names);
      r.fail("trajectory", n, "unknown trajectory '{}'{} (defined in trajectories: {})", visible_text(s.trajectory),
             near ? fmt::format("; did you mean '{}'?", *near) : "", list);
    }
  }
  const auto& e = *std::find_if(entries.begin(), entries.end(), [&](const auto& x) { return x.name == s.trajectory; });
  const auto shown = "trajectories." + e.name;
  s.trajectory_shape.reset();
  s.trajectory_file.clear();
  if (e.value.IsMap()) {
    // Placed at the tip pose of the robot at its initial state, in the frame of its heading.
    ShapePlacement p = read_shape(r, shown, e.value);
    p.start = c.robot->pose(s.initial);
    p.heading = s.initial.theta(0);
    s.trajectory_shape = p;
    return;
  }
  s.trajectory_file = r.resolve(shown, e.value, shown);
  int steps = 0;
  if (auto it = c.trajectory_steps.find(s.trajectory_file.string()); it != c.trajectory_steps.end()) {
    steps = it->second;
  } else {
    try {
      steps = uampc::read_trajectory(s.trajectory_file, s.trajectory).steps();
    } catch (const Error& ex) {
      r.fail(shown, e.value, "{}: {}", shown, ex.what());
    }
    c.trajectory_steps[s.trajectory_file.string()] = steps;
  }
  if (steps != s.simulation.steps)
    r.fail(shown, e.value,
           "trajectory '{}' ({}) holds r(0..{}), {} rows, but simulation.steps is {}: it must hold r(0..T), {} rows",
           e.name, s.trajectory_file.string(), steps, steps + 1, s.simulation.steps, s.simulation.steps + 1);
}

void dump_trajectories(Dump& d, std::string_view key, const Experiment& e) {
  const Reader& r = d.reader;
  if (key == "trajectories") {
    d.head("trajectories");
    for (const auto& entry : r.entries_at("trajectories", "")) {
      const auto shown = "trajectories." + entry.name;
      const std::string value = entry.value.IsMap() ? shape_text(read_shape(r, shown, entry.value))
                                                     : yaml_string(r.resolve(shown, entry.value, shown).string());
      d.out += fmt::format("  {}: {}{}\n", yaml_string(entry.name), value, d.mark(shown));
    }
  } else if (key == "trajectory") {
    d.line("trajectory", yaml_string(e.grid.front().settings.trajectory));
  }
}

void identify_trajectories(Identity& id, std::string_view key, const Experiment&, const RunSettings& s) {
  // Of the trajectories, the one a point follows decides its numbers: its contents.
  if (key == "trajectories") {
    if (s.trajectory_shape) id.text(shape_text(*s.trajectory_shape));  // its start follows from the robot keys
    else id.file(s.trajectory_file);
  }
  if (key == "trajectory") id.text(s.trajectory);
}

}  // namespace uampc::config
