// trajectories and trajectory: the nominal trajectories and the one a run follows.
#include "config/sections/sections.hpp"

#include "world/trajectory.hpp"

namespace uampc::config {

void read_trajectories(const Reader& r, Caches& c, RunSettings& s) {
  const auto entries = r.entries_at("trajectories", "name -> trajectory CSV file");
  if (entries.empty())
    r.fail("trajectories", r.get("trajectories"),
           "trajectories must name at least one trajectory CSV file (e.g. trajectories: {{A: A.csv}})");
  std::vector<std::string> names;
  std::string list;
  for (const auto& e : entries) {
    const auto shown = "trajectories." + e.name;
    const auto file = r.resolve(shown, e.value, shown);
    r.require_file(shown, e.value, shown, file);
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
      d.out += fmt::format("  {}: {}{}\n", yaml_string(entry.name),
                           yaml_string(r.resolve(shown, entry.value, shown).string()), d.mark(shown));
    }
  } else if (key == "trajectory") {
    d.line("trajectory", yaml_string(e.grid.front().settings.trajectory));
  }
}

void identify_trajectories(Identity& id, std::string_view key, const Experiment&, const RunSettings& s) {
  // Of the trajectories, the one a point follows decides its numbers: its contents.
  if (key == "trajectories") id.file(s.trajectory_file);
  if (key == "trajectory") id.text(s.trajectory);
}

}  // namespace uampc::config
