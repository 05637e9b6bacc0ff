// Placeholder until the estimate subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_estimate(CLI::App& root) {
  auto* sub = root.add_subcommand("estimate", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc estimate is unavailable in this build"); }};
}
}  // namespace uampc::app
