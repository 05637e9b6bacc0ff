// controller: what every controller shares: H (a plain key), Q and R.
#include "config/sections/sections.hpp"

#include "solvers/ua_dare.hpp"

namespace uampc::config {

namespace {

void check_weights(const Reader& r, const Weights& w) {
  try {
    validate_weights(w);
  } catch (const InputError& ex) {
    const std::string key = "controller." + ex.subject();  // "Q" or "R"
    r.fail(key, r.get(key), "{} {}", key, ex.problem());
  }
}

}  // namespace

void read_controller(const Reader& r, Caches&, RunSettings& s) {
  s.controller.weights.Q = r.weight_at<kPose>("controller.Q", true);
  // R is m x m, m the robot's inputs (robot section, read before this one).
  const int m = base_inputs(s.robot.base_model) + static_cast<int>(s.initial.theta.size()) - 1;
  s.controller.weights.R = r.weight_at<MatU>("controller.R", true, m);
  check_weights(r, s.controller.weights);
}

void dump_controller(Dump& d, std::string_view key, const Experiment& e) {
  const Weights& w = e.grid.front().settings.controller.weights;
  if (key == "controller.Q") d.line("controller.Q", matrix_text(w.Q, true));
  if (key == "controller.R") d.line("controller.R", matrix_text(w.R, true));
}

void identify_controller(Identity& id, std::string_view key, const Experiment&, const RunSettings& s) {
  if (key == "controller.Q") id.matrix(s.controller.weights.Q);
  if (key == "controller.R") id.matrix(s.controller.weights.R);
}

}  // namespace uampc::config
