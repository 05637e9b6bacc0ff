// controllers and baseline in the experiment's identity: every controller's name and kind,
// and every parameter of its kind (ControllerSpec::params, in the kind's declaration
// order), each under its own key controllers.NAME.KEY, so a parameter a kind adds is in
// the identity without a line here.
#include "config/sections/sections.hpp"

namespace uampc::config {

void identify_controllers(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s) {
  if (key == "baseline") {
    id.text(e.controller_names.at(e.baseline));
    return;
  }
  id.integer(static_cast<long long>(s.controllers.size()));
  for (const auto& spec : s.controllers) id.text(spec.name);
  for (const auto& spec : s.controllers) {
    const std::string path = "controllers." + spec.name;
    id.at(path + ".kind").text(spec.kind);
    for (const auto& [name, value] : spec.params) id.at(path + "." + name).param(value);
  }
}

}  // namespace uampc::config
