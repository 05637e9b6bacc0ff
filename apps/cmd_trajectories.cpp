// uampc trajectories: writes the shipped shapes A, B, C as trajectory files, each starting
// at the tip pose of a robot in its initial state: by default the Fetch preset's, which
// regenerates data/trajectories/ byte for byte; with the chain options and --scale, the
// shapes placed for any robot (docs/trajectories.md).
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "config/config.hpp"
#include "error.hpp"
#include "output/output.hpp"
#include "robot/robot.hpp"
#include "world/trajectory_shapes.hpp"

namespace uampc::app {

namespace {

struct TrajectoriesOptions {
  std::string out = "data/trajectories";  // relative: run from the source tree to rewrite them
  std::string preset, urdf, robot, root, tip;
  std::vector<std::string> sets;  // robot.key=value
  double scale = 1.0;
  std::string orientation = "start";
};

int run_trajectories(const TrajectoriesOptions& o) {
  namespace fs = std::filesystem;
  if (!o.urdf.empty() && !o.robot.empty())
    throw usage_error("--robot is the former name of --urdf: give one of them, not both");
  std::vector<RobotOption> chain;
  const auto add = [&](const char* key, const std::string& value, const char* option) {
    if (!value.empty()) chain.push_back({key, value, option});
  };
  add("robot.preset", o.preset, "--preset");
  add("robot.urdf", o.urdf, "--urdf");
  add("robot.urdf", o.robot, "--robot");
  add("robot.root", o.root, "--root");
  add("robot.tip", o.tip, "--tip");
  for (const auto& text : o.sets) {
    const Override kv = parse_override(text);
    chain.push_back({kv.key, kv.value, "--set"});
  }
  const RunSettings s = load_robot_options(chain);
  ShapePlacement place;
  place.scale = o.scale;
  place.hold_orientation = o.orientation == "start";
  place.heading = s.initial.theta(0);
  place.start = Robot::load(s.robot).pose(s.initial);

  const fs::path dir = o.out;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw run_error("{}: cannot create the output directory: {}", dir.string(), ec.message());

  for (const std::string& name : shipped_trajectory_names()) {
    place.shape = name;
    const Trajectory traj = placed_trajectory(place, name, kShippedSteps, kShippedTau);
    const fs::path file = dir / (name + ".csv");
    write_file_atomic(file, format_trajectory(traj));
    fmt::print("wrote {} ({} steps of {} s)\n", file.string(), traj.steps(), kShippedTau);
  }
  return 0;
}

}  // namespace

Command add_trajectories(CLI::App& root) {
  auto opts = std::make_shared<TrajectoriesOptions>();
  auto* sub = root.add_subcommand(
      "trajectories", "Write the shipped trajectory shapes A, B, C (T = 400, tau = 0.1 s) from a robot's start pose");
  sub->add_option("--out", opts->out, "Directory to write A.csv, B.csv, C.csv into")
      ->capture_default_str();
  sub->add_option("--preset", opts->preset,
                  "Robot preset (robot.preset) whose initial tip pose starts them (default: fetch, without --urdf)");
  sub->add_option("--urdf", opts->urdf, "Robot URDF (robot.urdf); without a preset give --tip");
  sub->add_option("--robot", opts->robot, "The former name of --urdf");
  sub->add_option("--root", opts->root, "Root link of the arm chain (robot.root)");
  sub->add_option("--tip", opts->tip, "Tip link of the arm chain (robot.tip)");
  sub->add_option("--set", opts->sets,
                  "Any other robot key: robot.key=value, e.g. robot.initial.joints=[...] or robot.track_width=0.4 "
                  "(repeatable)");
  sub->add_option("--scale", opts->scale, "Factor on each shape's displacement (> 0; e.g. 0.1 for an arm's reach)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--orientation", opts->orientation,
                  "start: hold the start pose's orientation; level: roll = pitch = yaw = 0 (the shipped files)")
      ->check(CLI::IsMember({"start", "level"}))
      ->capture_default_str();
  return {sub, [opts]() -> int { return run_trajectories(*opts); }};
}

}  // namespace uampc::app
