// What the experiment file says about one controller, typed: its name, its kind and the
// values of the kind's own parameters. Produced by the config layer from the kind's
// parameter table (controllers/registry.hpp); read by the kind's factory. Knows nothing
// about YAML.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "solvers/horizon.hpp"

namespace uampc {

// A belief learnt while the run goes on (controllers/online_belief.hpp,
// docs/online_belief.md): a Normal-inverse-Wishart posterior over mu and Sigma, updated
// from the offsets observed so far, with exponential forgetting of the data.
struct OnlineBeliefSpec {
  enum class Prior {
    model,  // the human section's mu and q Sigma at step 0
    none,   // zero mean, zero covariance
    given,  // the explicit mu and Sigma below
  };
  Prior prior = Prior::none;
  HumanBelief given;        // only for Prior::given
  double strength = 1.0;    // kappa_0: the prior counts as this many observations, >= 0
  double forgetting = 1.0;  // lambda in (0, 1]: each step's data weigh lambda times the next's
  bool is_default() const { return prior == Prior::none && strength == 1.0 && forgetting == 1.0; }
  bool operator==(const OnlineBeliefSpec&) const = default;
};

// Where a controller's view of the human comes from.
struct BeliefSpec {
  enum class Source {
    model,   // the human section's mu and q Sigma (the paper's BHU)
    none,    // zero mean, zero covariance (the paper's N-BHU)
    given,   // the explicit mu and Sigma below, used as written (not scaled by q)
    online,  // learnt from the observed offsets, starting from `online`'s prior
  };
  Source source = Source::model;
  HumanBelief given;        // only for Source::given
  OnlineBeliefSpec online{};  // only for Source::online
  bool operator==(const BeliefSpec&) const = default;
};

// One parameter value. Integers are kept apart from reals so that the dump shows what was
// meant; choices are strings from the parameter's list.
using ParamValue = std::variant<double, long long, bool, std::string, BeliefSpec>;

struct ControllerSpec {
  std::string name;  // the key under controllers:, unique in an experiment
  std::string kind;  // a kind of the registry
  // Every parameter of the kind, in the order of its parameter table, defaults filled in.
  std::vector<std::pair<std::string, ParamValue>> params;

  const ParamValue* find(std::string_view key) const {
    for (const auto& [k, v] : params)
      if (k == key) return &v;
    return nullptr;
  }
  // The value of a parameter the kind declares; the config layer guarantees its presence
  // and type, so a miss is a programming error (std::bad_variant_access / out_of_range).
  template <typename T>
  const T& get(std::string_view key) const {
    const ParamValue* v = find(key);
    if (!v) throw std::out_of_range("controller parameter not declared: " + std::string(key));
    return std::get<T>(*v);
  }
};

}  // namespace uampc
