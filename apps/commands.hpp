// Each subcommand of the uampc executable registers itself on the root app and
// returns the function that runs it once the command line has been parsed.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace uampc::app {

using Runner = std::function<int()>;

struct Command {
  CLI::App* app;
  Runner run;
};

Command add_kinematics(CLI::App& root);
Command add_run(CLI::App& root);
Command add_validate(CLI::App& root);
Command add_estimate(CLI::App& root);
Command add_trajectories(CLI::App& root);
Command add_merge(CLI::App& root);
Command add_verify(CLI::App& root);

}  // namespace uampc::app
