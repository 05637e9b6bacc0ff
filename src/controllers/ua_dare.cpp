// kind: ua_dare. The paper's uncertainty-aware MPC (Theorem 1, corrected in model.md):
// linearise at the observed pose (B = tau J(theta(t))), hand the horizon to the ua-DARE
// solver with the controller's belief about the human, apply u*(0). BHU is belief: model,
// N-BHU belief: none; one code path for both.
#include <memory>

#include "controllers/horizon_parts.hpp"
#include "controllers/registry.hpp"
#include "solvers/ua_dare.hpp"

namespace uampc {

namespace {

class UaDareController final : public Controller {
 public:
  UaDareController(const ControllerSpec& spec, const ControllerContext& c)
      : name_(spec.name), solver_(c.weights), parts_(spec, c) {}
  const std::string& name() const override { return name_; }
  void reset() override { parts_.reset(); }

  void plan(const Observation& o, Plan& out) override {
    solver_.solve(parts_.prepare(o), out);
    // The controller's own J* is the current configuration's score: no extra solve.
    parts_.finish(o, out.cost, out);
  }

 private:
  std::string name_;
  UaDareSolver solver_;
  HorizonParts parts_;
};

std::unique_ptr<Controller> make(const ControllerSpec& spec, const ControllerContext& c) {
  return std::make_unique<UaDareController>(spec, c);
}

}  // namespace

ControllerKind ua_dare_kind() {
  ControllerKind k;
  k.kind = "ua_dare";
  k.summary = "the paper's uncertainty-aware MPC: the ua-DARE solved over the horizon every step";
  k.params = horizon_kind_params();
  k.make = &make;
  return k;
}

}  // namespace uampc
