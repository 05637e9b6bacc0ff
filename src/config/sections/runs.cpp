// seed and trials: the Monte Carlo draws of the whole experiment.
#include "config/sections/sections.hpp"

#include <limits>

namespace uampc::config {

void read_runs(const Reader& r, Experiment& e) {
  const auto seed = r.get("seed");
  if (seed.IsDefined()) {
    std::optional<std::uint64_t> v;
    if (seed.IsScalar()) v = parse_integer<std::uint64_t>(seed.Scalar());
    if (!v) r.fail("seed", seed, "seed must be an unsigned 64-bit integer (0 to {}), got {}",
                   std::numeric_limits<std::uint64_t>::max(), value_text(seed));
    e.seed = *v;
  }
  e.trials = static_cast<int>(r.integer_at("trials", e.trials, 1, std::numeric_limits<int>::max(),
                                           "an integer >= 1 (Monte Carlo trials per grid point)"));
}

void dump_runs(Dump& d, const Experiment& e) {
  d.line(0, "seed", std::to_string(e.seed));
  d.line(0, "trials", std::to_string(e.trials));
}

}  // namespace uampc::config
