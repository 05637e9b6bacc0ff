#include "controllers/online_belief.hpp"

#include <cmath>
#include <stdexcept>

namespace uampc {

OnlineHumanEstimate::OnlineHumanEstimate(const HumanBelief& prior, double strength, double forgetting)
    : prior_(prior), strength_(strength), forgetting_(forgetting) {
  if (!(strength >= 0.0) || !std::isfinite(strength))
    throw std::invalid_argument("online belief: strength must be a finite number >= 0");
  if (!(forgetting > 0.0 && forgetting <= 1.0))
    throw std::invalid_argument("online belief: forgetting must be in (0, 1]");
}

void OnlineHumanEstimate::reset() {
  n_ = 0.0;
  mean_.setZero();
  scatter_.setZero();
  samples_ = 0;
}

void OnlineHumanEstimate::add(const Vec3& x) {
  const double kept = forgetting_ * n_;  // the old samples' weight after forgetting
  const double n = kept + 1.0;
  const Vec3 delta = x - mean_;
  mean_ += delta / n;
  scatter_ = forgetting_ * scatter_ + (kept / n) * (delta * delta.transpose());
  n_ = n;
  ++samples_;
}

HumanBelief OnlineHumanEstimate::belief() const {
  if (samples_ == 0) return prior_;
  const double kappa = strength_ + n_;
  HumanBelief b;
  const double pull = strength_ / kappa;
  b.mu = mean_ + pull * (prior_.mu - mean_);
  if (kappa > 1.0) {
    const Vec3 d = mean_ - prior_.mu;
    const Mat3 psi = strength_ * prior_.sigma + scatter_ + (pull * n_) * (d * d.transpose());
    b.sigma = psi / (kappa - 1.0);
    b.sigma = 0.5 * (b.sigma + b.sigma.transpose());  // exactly symmetric for the solver's check
  } else {
    b.sigma = prior_.sigma;
  }
  return b;
}

HumanBelief online_prior(const OnlineBeliefSpec& spec, const HumanBelief& model) {
  switch (spec.prior) {
    case OnlineBeliefSpec::Prior::model: return model;
    case OnlineBeliefSpec::Prior::none: return HumanBelief{};
    case OnlineBeliefSpec::Prior::given: return spec.given;
  }
  return HumanBelief{};
}

BeliefTracker::BeliefTracker(const BeliefSpec& spec, const ControllerContext& context)
    : online_(spec.source == BeliefSpec::Source::online),
      process_(context.process),
      estimate_(online_ ? online_prior(spec.online, context.model) : HumanBelief{},
                online_ ? spec.online.strength : 0.0, online_ ? spec.online.forgetting : 1.0),
      current_(online_ ? online_prior(spec.online, context.model) : resolve_belief(spec, context.model)) {}

void BeliefTracker::reset() {
  if (!online_) return;
  estimate_.reset();
  seen_ = 0;
  current_ = estimate_.belief();
}

const HumanBelief& BeliefTracker::update(const Observation& obs) {
  if (!online_) return current_;
  const std::size_t len = obs.history.size();
  if (len < seen_) reset();  // a new run without reset(): start again
  if (len == seen_) return current_;
  for (; seen_ < len; ++seen_) {
    if (process_ == HumanProcess::offset) {
      estimate_.add(obs.history[seen_]);  // the offset itself is a sample of w
    } else if (seen_ > 0) {
      estimate_.add(obs.history[seen_] - obs.history[seen_ - 1]);  // h(t) - h(t-1) = w(t)
    }
  }
  current_ = estimate_.belief();
  return current_;
}

}  // namespace uampc
