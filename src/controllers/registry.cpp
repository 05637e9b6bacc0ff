#include "controllers/registry.hpp"

#include <deque>
#include <mutex>
#include <stdexcept>

#include "error.hpp"

namespace uampc {

// One line per kind: its file defines the function.
ControllerKind ua_dare_kind();     // controllers/ua_dare.cpp
ControllerKind ua_mpc_box_kind();  // controllers/ua_mpc_box.cpp
ControllerKind leqg_kind();        // controllers/leqg.cpp

namespace {

// The built-in kinds, then those registered at run time. A deque, so that a kind keeps its
// address when another is added; the mutex orders additions against look-ups from the
// runner's threads (make_controllers, once per job: never per step).
struct Registry {
  std::mutex mutex;
  std::deque<ControllerKind> kinds{ua_dare_kind(), ua_mpc_box_kind(), leqg_kind()};
  std::size_t built_in = kinds.size();
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

const std::deque<ControllerKind>& controller_kinds() { return registry().kinds; }

const ControllerKind* find_controller_kind(std::string_view kind) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& k : r.kinds)
    if (k.kind == kind) return &k;
  return nullptr;
}

const ControllerKind& register_controller_kind(ControllerKind kind) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const auto& k : r.kinds)
    if (k.kind == kind.kind) throw usage_error("controller kind '{}' exists already; choose another name", kind.kind);
  if (!kind.make) throw std::invalid_argument("controller kind " + kind.kind + " has no factory");
  return r.kinds.emplace_back(std::move(kind));
}

void redeclare_controller_kind(const std::string& kind, std::string summary, std::vector<ParamSpec> params) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (std::size_t i = r.built_in; i < r.kinds.size(); ++i)
    if (r.kinds[i].kind == kind) {
      r.kinds[i].summary = std::move(summary);
      r.kinds[i].params = std::move(params);
      return;
    }
  throw usage_error("controller kind '{}' was not added by register_controller_kind: it cannot be declared again", kind);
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
