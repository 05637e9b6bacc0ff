// Placeholder until the compare subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_compare(CLI::App& root) {
  auto* sub = root.add_subcommand("compare", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc compare is unavailable in this build"); }};
}
}  // namespace uampc::app
