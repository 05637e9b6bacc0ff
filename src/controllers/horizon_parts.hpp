// What every MPC kind built on the ua-DARE's horizon (ua_dare, ua_mpc_box, leqg) holds
// besides its solver: the window's preview, the belief about the human (fixed or learnt
// online), the horizon it fills at each step, and the pose selector. A kind's plan() is
//   Horizon& h = parts.prepare(o);  solve h into out;  parts.finish(o, J* or NaN, out);
// and its reset() forwards to parts.reset().
#pragma once

#include <limits>
#include <vector>

#include "controllers/controller.hpp"
#include "controllers/online_belief.hpp"
#include "controllers/pose.hpp"
#include "controllers/preview.hpp"
#include "controllers/registry.hpp"
#include "controllers/spec.hpp"
#include "solvers/horizon.hpp"

namespace uampc {

// The parameter table of such a kind: belief and preview, then the kind's own parameters,
// then the pose.* group that HorizonParts reads.
inline std::vector<ParamSpec> horizon_kind_params(std::vector<ParamSpec> own = {}) {
  std::vector<ParamSpec> params{belief_param(), preview_param()};
  for (auto& p : own) params.push_back(std::move(p));
  for (auto& p : pose_params()) params.push_back(std::move(p));
  return params;
}

class HorizonParts {
 public:
  // Reads the spec's belief, preview and pose.* parameters.
  HorizonParts(const ControllerSpec& spec, const ControllerContext& c)
      : preview_(parse_preview(spec.get<std::string>("preview"))),
        belief_(spec.get<BeliefSpec>("belief"), c),
        pose_(read_pose_settings(spec), c.weights, c.tau) {
    horizon_.H = c.horizon;
  }

  // Before each trial: an online belief forgets what it learnt, the pose target is dropped.
  void reset() {
    belief_.reset();
    pose_.reset();
  }

  // This step's horizon: B = tau J, the window, e0 and the belief after the new observation.
  Horizon& prepare(const Observation& o) {
    fill_horizon(o, preview_, horizon_);
    horizon_.human = belief_.update(o);
    return horizon_;
  }

  // After the kind's solve. With a pose score: decides on the decision steps, records the
  // choice in `out` and adds the null-space drive to u*(0); `current_cost` is the
  // ua-DARE's J* at the current configuration when the kind's solve produced it (no extra
  // solve), NaN otherwise. With an online belief: records the belief planned with.
  void finish(const Observation& o, double current_cost, Plan& out) {
    if (pose_.active()) out.u[0] += pose_.step(o, horizon_, current_cost, out);
    if (belief_.online()) {
      out.online_belief = true;
      out.belief_mu = horizon_.human.mu;
      out.belief_stddev = horizon_.human.sigma.diagonal().cwiseMax(0.0).cwiseSqrt();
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
