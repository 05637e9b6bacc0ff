// Controllers: each takes one horizon problem and returns a plan. The closed loop only
// knows this interface, so a new criterion, an estimator of mu and Sigma, or input
// bounds arrive as another Controller, not as another copy of the loop.
#pragma once

#include <memory>
#include <string>

#include "solvers/ua_dare.hpp"

namespace uampc {

class Controller {
 public:
  virtual ~Controller() = default;
  virtual const std::string& name() const = 0;
  // Called once before a run starts (stateful variants reset here).
  virtual void reset() {}
  // The loop fills B, H, ref and e0; the controller adds its view of the human.
  virtual void plan(Horizon& horizon, Plan& out) = 0;
};

// The ua-DARE MPC of the paper. BHU carries the estimated belief (mu, Sigma); N-BHU is
// the same controller with a zero belief: one code path for both.
class UaMpcController final : public Controller {
 public:
  UaMpcController(std::string name, const Weights& weights, const HumanBelief& belief)
      : name_(std::move(name)), solver_(weights), belief_(belief) {}
  const std::string& name() const override { return name_; }
  void plan(Horizon& horizon, Plan& out) override {
    horizon.human = belief_;
    solver_.solve(horizon, out);
  }
  const HumanBelief& belief() const { return belief_; }

 private:
  std::string name_;
  UaDareSolver solver_;
  HumanBelief belief_;
};

}  // namespace uampc
