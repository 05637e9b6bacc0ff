// uampc estimate: mu and Sigma of the human model from a recorded run (paper eq. 3-4),
// written as a `human:` section that a config can take as it is (pasted or appended).
#include <memory>
#include <string>

#include <fmt/core.h>

#include "commands.hpp"
#include "error.hpp"
#include "output/output.hpp"
#include "world/human.hpp"
#include "world/trajectory.hpp"

namespace uampc::app {

namespace {

struct EstimateOptions {
  std::string nominal;
  std::string human;
  std::string process = "random_walk";
  std::string output;
};

std::string yaml_fragment(const Estimate& e, const EstimateOptions& o, HumanProcess process) {
  const char* samples_are = process == HumanProcess::random_walk
                                ? "increments of the human offset"
                                : "human offsets";
  std::string out = fmt::format(
      "# uampc estimate: {} samples ({}), nominal {}, human {}\n", e.samples, samples_are,
      o.nominal, o.human);
  out += "human:\n";
  fmt::format_to(std::back_inserter(out), "  process: {}\n", to_string(process));
  fmt::format_to(std::back_inserter(out), "  mu: [{}, {}, {}]\n", e.mu(0), e.mu(1), e.mu(2));
  out += "  covariance: [";
  for (int i = 0; i < 3; ++i) {
    fmt::format_to(std::back_inserter(out), "{}[{}, {}, {}]", i == 0 ? "" : ", ", e.sigma(i, 0),
                   e.sigma(i, 1), e.sigma(i, 2));
  }
  out += "]\n";
  return out;
}

int run_estimate(const EstimateOptions& o) {
  const HumanProcess process = parse_human_process(o.process);
  // Named by their files: the estimator's messages say which file and row overflows.
  const Trajectory nominal = read_trajectory(o.nominal, o.nominal);
  const Trajectory held = read_trajectory(o.human, o.human);
  if (nominal.poses.size() != held.poses.size()) {
    throw usage_error("{} has {} rows but {} has {}; the human and nominal must cover the same steps",
                      o.human, held.poses.size(), o.nominal, nominal.poses.size());
  }
  const Estimate e = estimate_human(nominal, held, process);
  const std::string text = yaml_fragment(e, o, process);
  if (o.output.empty()) {
    fmt::print("{}", text);
  } else {
    write_file_atomic(o.output, text);
  }
  return 0;
}

}  // namespace

Command add_estimate(CLI::App& root) {
  auto opts = std::make_shared<EstimateOptions>();
  auto* sub = root.add_subcommand(
      "estimate", "Estimate the human model mu, Sigma from a recorded run (paper eq. 3-4)");
  sub->add_option("--nominal", opts->nominal, "Nominal trajectory CSV (t,x,y,z,roll,pitch,yaw)")
      ->required();
  sub->add_option("--human", opts->human, "Human-held pose over time, same format and length")
      ->required();
  sub->add_option("--process", opts->process,
                  "random_walk: samples are the increments of the offset; offset: the offsets")
      ->check(CLI::IsMember({"random_walk", "offset"}))
      ->capture_default_str();
  sub->add_option("--output", opts->output,
                  "Write the YAML fragment to this file (atomically) instead of stdout");
  return {sub, [opts]() -> int { return run_estimate(*opts); }};
}

}  // namespace uampc::app
