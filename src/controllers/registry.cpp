#include "controllers/registry.hpp"

#include <stdexcept>

#include "error.hpp"

namespace uampc {

// One line per kind: its file defines the function.
ControllerKind ua_dare_kind();     // controllers/ua_dare.cpp
ControllerKind ua_mpc_box_kind();  // controllers/ua_mpc_box.cpp
ControllerKind leqg_kind();        // controllers/leqg.cpp

const std::vector<ControllerKind>& controller_kinds() {
  static const std::vector<ControllerKind> kinds = {
      ua_dare_kind(),
      ua_mpc_box_kind(),
      leqg_kind(),
  };
  return kinds;
}

const ControllerKind* find_controller_kind(std::string_view kind) {
  for (const auto& k : controller_kinds())
    if (k.kind == kind) return &k;
  return nullptr;
}

HumanBelief resolve_belief(const BeliefSpec& spec, const HumanBelief& model) {
  switch (spec.source) {
    case BeliefSpec::Source::model: return model;
    case BeliefSpec::Source::none: return HumanBelief{};
    case BeliefSpec::Source::given: return spec.given;
    case BeliefSpec::Source::online:
      throw usage_error("belief: online is not supported by this controller kind (it plans with one fixed belief)");
  }
  return HumanBelief{};
}

ControllerSpec spec_with_defaults(const ControllerKind& kind, std::string name) {
  ControllerSpec s;
  s.name = std::move(name);
  s.kind = kind.kind;
  for (const auto& p : kind.params) s.params.emplace_back(p.name, p.fallback);
  return s;
}

std::vector<ControllerSpec> default_controllers() {
  const ControllerKind& ua = *find_controller_kind("ua_dare");
  ControllerSpec bhu = spec_with_defaults(ua, "bhu");
  ControllerSpec nbhu = spec_with_defaults(ua, "nbhu");
  for (auto& [key, value] : nbhu.params)
    if (key == "belief") value = BeliefSpec{BeliefSpec::Source::none, {}};
  return {bhu, nbhu};
}

std::unique_ptr<Controller> make_controller(const ControllerSpec& spec, const ControllerContext& context) {
  const ControllerKind* kind = find_controller_kind(spec.kind);
  if (!kind) throw std::invalid_argument("unknown controller kind " + spec.kind);
  return kind->make(spec, context);
}

}  // namespace uampc
