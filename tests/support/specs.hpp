// Test support: a controller spec with some of its kind's parameters set.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "controllers/spec.hpp"

namespace uampc::testing {

// `spec` with each named parameter set; a name the kind does not declare fails the test.
inline ControllerSpec with_params(ControllerSpec spec, const std::vector<std::pair<std::string, ParamValue>>& values) {
  for (const auto& [key, value] : values) {
    bool found = false;
    for (auto& [k, v] : spec.params)
      if (k == key) v = value, found = true;
    INFO("parameter " << key << " of controller kind " << spec.kind);
    REQUIRE(found);
  }
  return spec;
}

}  // namespace uampc::testing
