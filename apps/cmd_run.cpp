// Placeholder until the run subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_run(CLI::App& root) {
  auto* sub = root.add_subcommand("run", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc run is unavailable in this build"); }};
}
}  // namespace uampc::app
