// How an MPC controller fills its horizon window from an observation, shared by the kinds
// built on the ua-DARE's problem (ua_dare, ua_mpc_box).
#pragma once

#include "controllers/controller.hpp"
#include "solvers/horizon.hpp"

namespace uampc {

enum class Preview {
  nominal,  // the window holds r(t+k) + D h(t): feed-forward of the nominal trajectory
  none,     // the window holds r(t) + D h(t) for every k: a regulator on the current error
};

// B = tau J(theta(t)), the window and e0 = e(t). The solver sees the window relative to
// the held reference: e0 already contains D h(t), and only the differences r(k) - r(k+1)
// of the window enter (model.md).
inline void fill_horizon(const Observation& o, Preview preview, Horizon& h) {
  h.B = o.tau * o.jacobian;
  if (preview == Preview::nominal) {
    for (int k = 0; k <= h.H; ++k) h.ref[static_cast<std::size_t>(k)] = o.nominal.at(o.t + k);
  } else {
    for (int k = 0; k <= h.H; ++k) h.ref[static_cast<std::size_t>(k)] = o.nominal.at(o.t);
  }
  h.e0 = o.error;
}

}  // namespace uampc
