// simulation: T and tau.
#include "config/sections/sections.hpp"

namespace uampc::config {

void read_simulation(const Reader& r, Caches&, RunSettings& s) {
  s.simulation.steps = static_cast<int>(
      r.integer_at("simulation.steps", s.simulation.steps, 1, 100'000'000, "an integer >= 1 (control steps T)"));
  s.simulation.tau = r.real_at("simulation.tau", s.simulation.tau, "a number > 0 (seconds per step)",
                               [](double v) { return v > 0; });
}

void dump_simulation(Dump& d, const Experiment& e) {
  const RunSettings& s = e.grid.front().settings;
  d.head(0, "simulation");
  d.line(2, "simulation.steps", std::to_string(s.simulation.steps));
  d.line(2, "simulation.tau", real_text(s.simulation.tau));
}

}  // namespace uampc::config
