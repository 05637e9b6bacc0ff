// controller: what every controller shares, H, Q and R.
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
  s.controller.horizon = static_cast<int>(r.integer_at(
      "controller.horizon", s.controller.horizon, 1, kMaxHorizon,
      fmt::format("an integer between 1 and {} (steps of the MPC horizon H)", kMaxHorizon)));
  s.controller.weights.Q = r.weight_at<kPose>("controller.Q", true);
  s.controller.weights.R = r.weight_at<kInput>("controller.R", true);
  check_weights(r, s.controller.weights);
}

void dump_controller(Dump& d, const Experiment& e) {
  const RunSettings& s = e.grid.front().settings;
  d.head(0, "controller");
  d.line(2, "controller.horizon", std::to_string(s.controller.horizon));
  d.line(2, "controller.Q", matrix_text(s.controller.weights.Q, true));
  d.line(2, "controller.R", matrix_text(s.controller.weights.R, true));
}

}  // namespace uampc::config
