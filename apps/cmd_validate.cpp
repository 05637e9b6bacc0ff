// Placeholder until the validate subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_validate(CLI::App& root) {
  auto* sub = root.add_subcommand("validate", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc validate is unavailable in this build"); }};
}
}  // namespace uampc::app
