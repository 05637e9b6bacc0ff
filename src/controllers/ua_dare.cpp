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
  UaDareController(std::string name, const HorizonSettings& s, const ControllerContext& c)
      : name_(std::move(name)), solver_(c.weights), parts_(s, c) {
    parts_.declare(diagnostics_);
  }
  const std::string& name() const override { return name_; }
  const DiagnosticList& diagnostics() const override { return diagnostics_; }
  void reset() override { parts_.reset(); }

  void plan(const Observation& o, Plan& out, std::span<double> diagnostics) override {
    solver_.solve(parts_.prepare(o), out);
    // The controller's own J* is the current configuration's score: no extra solve.
    parts_.finish(o, out.cost, out, diagnostics);
  }

 private:
  std::string name_;
  UaDareSolver solver_;
  HorizonParts parts_;
  DiagnosticList diagnostics_;
};

}  // namespace

ControllerKind ua_dare_kind() {
  ParamTable<HorizonSettings> t;
  horizon_head(t);
  horizon_tail(t);
  return define_kind("ua_dare", "the paper's uncertainty-aware MPC: the ua-DARE solved over the horizon every step",
                     std::move(t), [](const std::string& name, const HorizonSettings& s, const ControllerContext& c) {
                       return std::make_unique<UaDareController>(name, s, c);
                     });
}

}  // namespace uampc
