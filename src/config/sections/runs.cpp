// seed and trials (a plain key): the Monte Carlo draws of the whole experiment.
#include "config/sections/sections.hpp"

#include <limits>

namespace uampc::config {

void read_runs(const Reader& r, Experiment& e) {
  const auto seed = r.get("seed");
  if (seed.IsDefined()) {
    std::optional<std::uint64_t> v;
    if (seed.IsScalar() && seed.Tag() != "!") v = parse_integer<std::uint64_t>(seed.Scalar());
    if (!v) r.fail("seed", seed, "seed must be an unsigned 64-bit integer (0 to {}), got {}{}",
                   std::numeric_limits<std::uint64_t>::max(), value_text(seed), quoted_note(seed, "the number"));
    e.seed = *v;
  }
}

void dump_runs(Dump& d, std::string_view key, const Experiment& e) {
  if (key == "seed") d.line("seed", std::to_string(e.seed));
}

void identify_runs(Identity& id, std::string_view key, const Experiment& e, const RunSettings&) {
  if (key == "seed") id.text(std::to_string(e.seed));
}

}  // namespace uampc::config
