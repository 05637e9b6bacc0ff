// uampc: command-line experiment runner for human-uncertainty-aware MPC.
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.hpp"
#include "error.hpp"
#include "numbers.hpp"
#include "uampc/version.hpp"

namespace {

using uampc::usage_error;

// The value of an integer or real option, read with the config files' grammar
// (numbers.hpp) and handed on to CLI11 in a form its own conversion reads exactly. Alone,
// CLI11 reads "0x10" as 16 and "010" as 8, and "1e-400" as 0.
std::string number_value(const std::string& option, const std::string& type, const std::string& s) {
  if (type == "FLOAT") {
    const auto v = uampc::parse_real(s);
    if (!v) throw usage_error("{} must be a decimal number, got '{}'", option, s);
    if (!std::isfinite(*v)) throw usage_error("{} must be a finite number, got '{}'", option, s);
    if (uampc::underflows(s, *v))
      throw usage_error("{} must be a number, got '{}': {} (it would be read as {})", option, s,
                        uampc::kRealMagnitudes, *v);
    return fmt::format("{:a}", *v);  // exact through CLI11's strtold
  }
  if (type == "UINT") {
    const auto v = uampc::parse_integer<unsigned long long>(s);
    if (!v) throw usage_error("{} must be a decimal integer >= 0, got '{}'", option, s);
    return fmt::format("{}", *v);
  }
  const auto v = uampc::parse_integer<long long>(s);
  if (!v) throw usage_error("{} must be a decimal integer, got '{}'", option, s);
  return fmt::format("{}", *v);
}

// Every integer and real option of every subcommand, as declared, reads its value through
// number_value: one grammar for the command line and the files, and no option left out.
void use_number_grammar(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    std::string type = opt->get_type_name();
    type = type.substr(0, type.find(':'));  // after ':' a validator's description
    if (type != "INT" && type != "UINT" && type != "FLOAT") continue;
    const std::string name = opt->get_name();
    opt->transform(CLI::Validator(
        [name, type](std::string& s) {
          s = number_value(name, type, s);
          return std::string();
        },
        "", "uampc number grammar"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) use_number_grammar(*sub);
}

int report(const std::exception& e, int status) {
  std::fprintf(stderr, "uampc: error: %s\n", e.what());
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace uampc;
  CLI::App root{"uampc: human-uncertainty-aware MPC experiments (BHU vs N-BHU)"};
  root.set_version_flag("--version", fmt::format("uampc {} ({})", kVersion, kGitRevision));
  root.require_subcommand(1);

  std::vector<app::Command> commands = {
      app::add_run(root),     app::add_validate(root),     app::add_kinematics(root),
      app::add_estimate(root), app::add_trajectories(root), app::add_merge(root),
      app::add_verify(root),
  };
  use_number_grammar(root);

  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    return report(e, 2);  // in the shape of every other error, not CLI11's own
  } catch (const Error& e) {
    return report(e, e.exit_status());
  }

  try {
    for (const auto& c : commands) {
      if (c.app->parsed()) return c.run();
    }
    return 2;
  } catch (const Error& e) {
    return report(e, e.exit_status());
  } catch (const std::exception& e) {
    return report(e, 1);
  }
}
