// One reader and one dumper per section of an experiment file, side by side in
// sections/<section>.cpp; the table in sections/table.cpp lists them in the order they are
// read and dumped. The keys themselves, and whether they may be swept, are in
// config_schema.cpp.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/expand.hpp"
#include "config/identity.hpp"
#include "config/presets.hpp"
#include "config/yaml_reader.hpp"
#include "experiment/experiment.hpp"
#include "robot/robot.hpp"
#include "robot/urdf.hpp"

namespace uampc::config {

// What reading a grid point may keep for the next: loaded robots, rows of files.
struct Caches {
  std::map<std::string, Preset> presets;                       // by name
  std::map<std::string, std::optional<std::string>> urdf_presets;  // URDF path -> the preset of its bytes
  std::map<std::string, UrdfTree> urdf_trees;                  // by URDF path
  std::map<std::string, Robot> robots;
  const Robot* robot = nullptr;  // the robot of the point being read (read_robot sets it)
  std::map<std::string, int> trajectory_steps;
  std::map<std::string, std::size_t> replay_rows;
};

// The resolved experiment as YAML, key by key: every key with its value, marked
// `# default` (not given), `# preset NAME` or `# from the URDF` (a robot value not given,
// taken from the robot preset or read from the URDF), `# swept` (an axis; grid point 0
// shown) or `# --set`.
class Dump {
 public:
  Dump(const Reader& r, const std::vector<Axis>& swept) : reader(r), axes(swept) {}

  std::string mark(const std::string& key) const;
  bool swept(const std::string& key) const;  // the key, or a map above it, is a sweep axis
  // "key: value  # mark" and "key:", indented by the key's depth.
  void line(const std::string& key, const std::string& value);
  void head(const std::string& key);

  const Reader& reader;             // the tree of grid point 0
  const std::vector<Axis>& axes;
  // Where the robot values the file does not give came from, at grid point 0: their mark
  // ("# preset fetch", "# from the URDF") in place of "# default".
  const RobotOrigins* robot_origins = nullptr;
  std::string out;
};

// A section: the top-level keys it holds, and its own code for the keys that are not plain
// Fields of the schema table (config_schema.cpp). Its plain keys are read before its own
// code runs, and dumped in table order with the others.
struct Section {
  std::vector<std::string_view> keys;
  // Reads the rest of the section's settings of one grid point (null: nothing).
  void (*read_run)(const Reader&, Caches&, RunSettings&);
  // Reads what the section says about the whole experiment, after every grid point is read
  // (e.grid is complete; r is the tree of grid point 0). Null: nothing.
  void (*read_experiment)(const Reader&, Experiment&);
  // Dumps one key that is not a plain Field (nothing, for a key to leave out).
  void (*dump_key)(Dump&, std::string_view key, const Experiment&);
  // Writes the exact text of one key that is not a plain Field at the grid point `s`, for
  // the experiment's identity (config/identity.hpp): every such key must write something
  // (a key of the whole experiment writes the same at every point).
  void (*identify_key)(Identity&, std::string_view key, const Experiment&, const RunSettings& s);
};

// Every section, in reading and dump order: a section may use what the ones before it read.
const std::vector<Section>& sections();

// Reads one grid point / the whole experiment, section by section; and dumps it all.
void read_run_sections(const Reader& r, Caches& c, RunSettings& s);
// The robot section alone, as read_run_sections reads it.
void read_robot_section(const Reader& r, Caches& c, RunSettings& s);
void read_experiment_sections(const Reader& r, Experiment& e);
void dump_sections(Dump& d, const Experiment& e);
// Every key of the table into `id`, grid point by grid point, but those the table marks
// as outside the identity; throws std::logic_error for a key that writes nothing.
// `point_done`, when given, is called after each grid point's keys are written (with `id`
// still at that point: Identity::value).
void identify_sections(Identity& id, const Experiment& e,
                       const std::function<void(const GridPoint&)>& point_done = nullptr);

// The defaults the command line may modify before they are read (see TreeDefault).
std::vector<TreeDefault> tree_defaults();

// Per section (sections/<name>.cpp); the simulation section is plain keys only.
void read_robot(const Reader& r, Caches& c, RunSettings& s);
void read_robot_experiment(const Reader& r, Experiment& e);
void dump_robot(Dump& d, std::string_view key, const Experiment& e);
void identify_robot(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
void read_controller(const Reader& r, Caches& c, RunSettings& s);
void dump_controller(Dump& d, std::string_view key, const Experiment& e);
void identify_controller(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
void read_controllers(const Reader& r, Caches& c, RunSettings& s);
void read_baseline(const Reader& r, Experiment& e);
void dump_controllers(Dump& d, std::string_view key, const Experiment& e);
void identify_controllers(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
std::vector<TreeDefault> controllers_defaults();
void read_human(const Reader& r, Caches& c, RunSettings& s);
void dump_human(Dump& d, std::string_view key, const Experiment& e);
void identify_human(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
void read_trajectories(const Reader& r, Caches& c, RunSettings& s);
void dump_trajectories(Dump& d, std::string_view key, const Experiment& e);
void identify_trajectories(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
void read_runs(const Reader& r, Experiment& e);
void dump_runs(Dump& d, std::string_view key, const Experiment& e);
void identify_runs(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
void dump_sweep(Dump& d, std::string_view key, const Experiment& e);
void identify_sweep(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);
void read_output(const Reader& r, Experiment& e);
void dump_output(Dump& d, std::string_view key, const Experiment& e);
void identify_output(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s);

}  // namespace uampc::config
