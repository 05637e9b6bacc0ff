// Placeholder until the merge subcommand lands.
#include "commands.hpp"
#include "error.hpp"

namespace uampc::app {
Command add_merge(CLI::App& root) {
  auto* sub = root.add_subcommand("merge", "(unavailable in this build)");
  return {sub, [] () -> int { throw run_error("uampc merge is unavailable in this build"); }};
}
}  // namespace uampc::app
