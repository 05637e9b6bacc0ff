// kind: ua_dare. The paper's uncertainty-aware MPC (Theorem 1, corrected in model.md):
// linearise at the observed pose (B = tau J(theta(t))), hand the horizon to the ua-DARE
// solver with the controller's belief about the human, apply u*(0). BHU is belief: model,
// N-BHU belief: none; one code path for both.
#include <memory>

#include "controllers/online_belief.hpp"
#include "controllers/pose.hpp"
#include "controllers/preview.hpp"
#include "controllers/registry.hpp"
#include "solvers/ua_dare.hpp"

namespace uampc {

namespace {

class UaDareController final : public Controller {
 public:
  UaDareController(std::string name, const ControllerContext& c, const BeliefSpec& belief, Preview preview,
                   const PoseSettings& pose)
      : name_(std::move(name)), solver_(c.weights), preview_(preview), belief_(belief, c),
        pose_(pose, c.weights, c.tau) {
    horizon_.H = c.horizon;
  }
  const std::string& name() const override { return name_; }
  void reset() override {
    belief_.reset();
    pose_.reset();
  }

  void plan(const Observation& o, Plan& out) override {
    fill_horizon(o, preview_, horizon_);
    horizon_.human = belief_.update(o);
    solver_.solve(horizon_, out);
    // The controller's own J* is the current configuration's score: no extra solve.
    if (pose_.active()) out.u[0] += pose_.step(o, horizon_, out.cost, out);
  }

 private:
  std::string name_;
  UaDareSolver solver_;
  Preview preview_;
  BeliefTracker belief_;
  Horizon horizon_;
  PoseSelector pose_;
};

std::unique_ptr<Controller> make(const ControllerSpec& spec, const ControllerContext& c) {
  const Preview preview = parse_preview(spec.get<std::string>("preview"));
  return std::make_unique<UaDareController>(spec.name, c, spec.get<BeliefSpec>("belief"), preview,
                                            read_pose_settings(spec));
}

}  // namespace

ControllerKind ua_dare_kind() {
  ControllerKind k;
  k.kind = "ua_dare";
  k.summary = "the paper's uncertainty-aware MPC: the ua-DARE solved over the horizon every step";
  k.params = {
      belief_param(),
      preview_param(),
  };
  for (auto& p : pose_params()) k.params.push_back(std::move(p));
  k.make = &make;
  return k;
}

}  // namespace uampc
