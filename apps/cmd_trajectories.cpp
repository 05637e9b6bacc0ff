// uampc trajectories: regenerates the shipped nominal trajectories A, B, C, each
// starting at the tip pose of the default robot in its default initial state.
#include <filesystem>
#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "error.hpp"
#include "experiment/experiment.hpp"
#include "output/output.hpp"
#include "robot/robot.hpp"
#include "world/data_dir.hpp"
#include "world/trajectory_shapes.hpp"

namespace uampc::app {

namespace {

struct TrajectoriesOptions {
  std::string out = "data/trajectories";  // relative: run from the source tree to rewrite them
  std::string urdf;                       // empty: fetch.urdf of the data directory
};

int run_trajectories(const TrajectoriesOptions& o) {
  namespace fs = std::filesystem;
  RobotSpec spec;
  spec.urdf = o.urdf.empty() ? data_file("fetch.urdf") : fs::path(o.urdf);
  const Robot robot = Robot::load(spec);
  const Vec6 start = robot.pose(default_initial_state());

  const fs::path dir = o.out;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw run_error("{}: cannot create the output directory: {}", dir.string(), ec.message());

  for (const std::string& name : shipped_trajectory_names()) {
    const Trajectory traj = shipped_trajectory(name, start);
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
      "trajectories", "Regenerate the shipped nominal trajectories A, B, C (T = 400, tau = 0.1 s)");
  sub->add_option("--out", opts->out, "Directory to write A.csv, B.csv, C.csv into")
      ->capture_default_str();
  sub->add_option("--robot", opts->urdf,
                  "URDF whose default initial tip pose starts them (default: fetch.urdf of the data "
                  "directory)");
  return {sub, [opts]() -> int { return run_trajectories(*opts); }};
}

}  // namespace uampc::app
