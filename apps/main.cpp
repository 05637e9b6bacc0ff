// uampc: command-line experiment runner for human-uncertainty-aware MPC.
#include <cstdio>
#include <exception>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "error.hpp"
#include "uampc/version.hpp"

int main(int argc, char** argv) {
  using namespace uampc;
  CLI::App root{"uampc: human-uncertainty-aware MPC experiments (BHU vs N-BHU)"};
  root.set_version_flag("--version", fmt::format("uampc {} ({})", kVersion, kGitRevision));
  root.require_subcommand(1);

  std::vector<app::Command> commands = {
      app::add_run(root),     app::add_validate(root),     app::add_kinematics(root),
      app::add_estimate(root), app::add_trajectories(root), app::add_merge(root),
  };

  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    root.exit(e);  // prints the message
    return 2;
  }

  try {
    for (const auto& c : commands) {
      if (c.app->parsed()) return c.run();
    }
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "uampc: error: %s\n", e.what());
    return e.exit_status();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uampc: error: %s\n", e.what());
    return 1;
  }
}
