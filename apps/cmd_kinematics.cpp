// Placeholder until the kinematics subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_kinematics(CLI::App& root) {
  auto* sub = root.add_subcommand("kinematics", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc kinematics is unavailable in this build"); }};
}
}  // namespace uampc::app
