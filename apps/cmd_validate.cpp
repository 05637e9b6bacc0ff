// uampc validate CONFIG [--set key=value ...]: load and check an experiment exactly as
// `uampc run` would, print the resolved experiment and its grid, run nothing.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "experiment/results.hpp"
#include "output/compare.hpp"
#include "config/config.hpp"

namespace uampc::app {

namespace {
struct ValidateArgs {
  std::string config;
  std::vector<std::string> sets;
};
}  // namespace

Command add_validate(CLI::App& root) {
  auto args = std::make_shared<ValidateArgs>();
  auto* sub = root.add_subcommand(
      "validate", "Check an experiment file and print the resolved experiment and its grid");
  sub->add_option("config", args->config, "experiment file (YAML)")->required();
  sub->add_option("--set", args->sets, "override a key: key.path=value (value in YAML, repeatable)");
  return {sub, [args]() -> int {
            std::vector<Override> overrides;
            for (const auto& s : args->sets) overrides.push_back(parse_override(s));
            const Experiment e = load_experiment(args->config, overrides);
            // What `run` checks before computing, besides the output directory and the limits.
            if (e.output.reference) {
              check_comparable(make_table(e));
              read_reference_table(*e.output.reference);
            }
            const std::string text = describe_experiment(e);
            std::fwrite(text.data(), 1, text.size(), stdout);
            return 0;
          }};
}

}  // namespace uampc::app
