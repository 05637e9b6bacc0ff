// What every MPC kind built on the ua-DARE's horizon (ua_dare, ua_mpc_box, leqg) holds
// besides its solver: the window's preview, the belief about the human (fixed or learnt
// online), the horizon it fills at each step, and the pose selector. A kind's plan() is
//   Horizon& h = parts.prepare(o);  solve h into out;  parts.finish(o, J* or NaN, out, diagnostics);
// its reset() forwards to parts.reset(), and its diagnostics begin with parts.declare()'s.
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "controllers/controller.hpp"
#include "controllers/online_belief.hpp"
#include "controllers/params.hpp"
#include "controllers/pose.hpp"
#include "controllers/preview.hpp"
#include "controllers/registry.hpp"
#include "controllers/spec.hpp"
#include "diagnostics.hpp"
#include "solvers/horizon.hpp"

namespace uampc {

// The settings every such kind takes; a kind with parameters of its own derives from it.
struct HorizonSettings {
  BeliefSpec belief;                  // model: the paper's BHU
  Preview preview = Preview::nominal;
  PoseSettings pose;                  // score none: no pose choice
};

// The rows of a HorizonSettings kind's table: belief and preview first (horizon_head), then
// the kind's own rows, then the pose.* group (horizon_tail), the order of `validate`'s dump.
template <typename P>
void horizon_head(ParamTable<P>& t) {
  t.belief("belief", &P::belief,
           "the human as the controller sees it: model (the human section's mu and q Sigma), none "
           "(zero), {mu: [...], stddev: [...] | covariance: [[...]]}, or online (learnt from the "
           "observed offsets: online or {online: {prior, strength, forgetting}})");
  t.choice("preview", static_cast<Preview P::*>(&P::preview), {{"nominal", Preview::nominal}, {"none", Preview::none}},
           "nominal: the window holds r(t+k) + D h(t); none: r(t) + D h(t) for every k (no "
           "feed-forward of the nominal trajectory)");
}
template <typename P>
void horizon_tail(ParamTable<P>& t) {
  t.group("pose", static_cast<PoseSettings P::*>(&P::pose), pose_table());
}

class HorizonParts {
 public:
  HorizonParts(const HorizonSettings& s, const ControllerContext& c)
      : preview_(s.preview), belief_(s.belief, c), pose_(s.pose, c.weights, c.tau) {
    horizon_.H = c.horizon;
  }

  // Before each trial: an online belief forgets what it learnt, the pose target is dropped.
  void reset() {
    belief_.reset();
    pose_.reset();
  }

  // The diagnostics finish() fills, appended to `out`: the pose choice in force when a
  // pose is chosen, the belief planned with when it is learnt online.
  void declare(DiagnosticList& out) const {
    if (pose_.active()) {
      out.push_back({"pose_candidate", "1", "the chosen candidate in force (0: the configuration held at the decision)"});
      out.push_back({"pose_score", "cost", "its score (predicted cost plus transition, or manipulability)"});
    }
    if (belief_.online()) {
      for (const char* a : {"x", "y", "z"})
        out.push_back({std::string("belief_mu_") + a, "m", "mu of the online belief planned with"});
      for (const char* a : {"x", "y", "z"})
        out.push_back({std::string("belief_sd_") + a, "m", "sqrt(diag Sigma) of the online belief planned with"});
    }
  }
  std::size_t diagnostic_count() const { return (pose_.active() ? 2 : 0) + (belief_.online() ? 6 : 0); }

  // This step's horizon: B = tau J, the window, e0 and the belief after the new observation.
  Horizon& prepare(const Observation& o) {
    fill_horizon(o, preview_, horizon_);
    horizon_.human = belief_.update(o);
    return horizon_;
  }

  // After the kind's solve. With a pose score: decides on the decision steps and adds the
  // null-space drive to u*(0); `current_cost` is the ua-DARE's J* at the current
  // configuration when the kind's solve produced it (no extra solve), NaN otherwise. Fills
  // the first diagnostic_count() entries of `diagnostics`.
  void finish(const Observation& o, double current_cost, Plan& out, std::span<double> diagnostics) {
    std::size_t i = 0;
    if (pose_.active()) {
      out.u[0] += pose_.step(o, horizon_, current_cost);
      diagnostics[i++] = pose_.chosen();
      diagnostics[i++] = pose_.chosen_score();
    }
    if (belief_.online()) {
      const Vec3 sd = horizon_.human.sigma.diagonal().cwiseMax(0.0).cwiseSqrt();
      for (int a = 0; a < 3; ++a) diagnostics[i++] = horizon_.human.mu(a);
      for (int a = 0; a < 3; ++a) diagnostics[i++] = sd(a);
    }
  }

  static constexpr double kNoCost = std::numeric_limits<double>::quiet_NaN();

 private:
  // The horizon, read and written every step, sits before the pose selector's candidate
  // storage (tens of kilobytes), next to the kind's solver, as it did in each kind before.
  Preview preview_;
  BeliefTracker belief_;
  Horizon horizon_;
  PoseSelector pose_;
};

}  // namespace uampc
