// A belief learnt during the run (docs/online_belief.md): the Normal-inverse-Wishart
// posterior over the human's mu and Sigma, updated from each new sample of w the robot
// observes (an increment of h for the random walk, h itself for the offset process), with
// exponential forgetting of the data so that it can follow a human who changes.
//
// Data statistics with forgetting lambda, one sample x_t per step (Welford's form, so that
// no large sums cancel):
//   n_t    = lambda n_{t-1} + 1
//   xbar_t = xbar_{t-1} + (x_t - xbar_{t-1}) / n_t
//   M_t    = lambda M_{t-1} + lambda (n_{t-1} / n_t) (x_t - xbar_{t-1})(x_t - xbar_{t-1})'
// Posterior with prior mean mu0, covariance Sigma0 and strength k (kappa_0 = k, Psi_0 =
// k Sigma0, nu_0 = k + 3):
//   kappa = k + n,  mu_hat = xbar + (k / kappa)(mu0 - xbar)
//   Psi   = k Sigma0 + M + (k n / kappa)(xbar - mu0)(xbar - mu0)'
//   Sigma_hat = Psi / (kappa - 1)   (the posterior mean of Sigma, nu - 3 - 1 = kappa - 1)
// At k = 0, lambda = 1 these are eq. 3-4 with Bessel's correction. Fixed sizes: an update
// is O(1) and never allocates.
#pragma once

#include <cstddef>

#include "controllers/controller.hpp"
#include "controllers/registry.hpp"
#include "controllers/spec.hpp"
#include "solvers/horizon.hpp"
#include "world/human.hpp"

namespace uampc {

class OnlineHumanEstimate {
 public:
  // prior.sigma symmetric PSD; strength >= 0; forgetting in (0, 1] (checked by the config
  // layer; std::invalid_argument here).
  OnlineHumanEstimate(const HumanBelief& prior, double strength, double forgetting);

  void reset();
  void add(const Vec3& x);

  // mu_hat and Sigma_hat above. Before the first sample: the prior's mu0 and Sigma0. While
  // kappa <= 1 (a flat prior and one sample) Sigma_hat does not exist: Sigma0 is used.
  HumanBelief belief() const;

  double weight() const { return n_; }            // n: the forgotten count of the samples
  const Vec3& sample_mean() const { return mean_; }  // xbar
  const Mat3& scatter() const { return scatter_; }   // M
  int samples() const { return samples_; }          // samples added since the reset

 private:
  HumanBelief prior_;
  double strength_ = 0.0;
  double forgetting_ = 1.0;
  double n_ = 0.0;
  Vec3 mean_ = Vec3::Zero();
  Mat3 scatter_ = Mat3::Zero();
  int samples_ = 0;
};

// The prior an online belief starts from at a grid point whose human model is `model`.
HumanBelief online_prior(const OnlineBeliefSpec& spec, const HumanBelief& model);

// What a controller kind holds to know the human: a fixed belief (model, none, given) or
// an online one that takes in the samples of each new observation. Every kind built on a
// belief parameter plans with `update(obs)` and forwards reset().
class BeliefTracker {
 public:
  BeliefTracker(const BeliefSpec& spec, const ControllerContext& context);

  void reset();
  // The belief to plan step obs.t with: for an online belief, after the samples in
  // obs.history not yet seen (one per step in the closed loop).
  const HumanBelief& update(const Observation& obs);

  bool online() const { return online_; }
  const OnlineHumanEstimate& estimate() const { return estimate_; }  // meaningful when online()

 private:
  bool online_ = false;
  HumanProcess process_ = HumanProcess::random_walk;
  OnlineHumanEstimate estimate_;
  std::size_t seen_ = 0;  // entries of the history taken in
  HumanBelief current_;
};

}  // namespace uampc
