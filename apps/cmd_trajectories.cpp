// Placeholder until the trajectories subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_trajectories(CLI::App& root) {
  auto* sub = root.add_subcommand("trajectories", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc trajectories is unavailable in this build"); }};
}
}  // namespace uampc::app
