// Per-step diagnostics: quantities a variant (a controller kind or a plant kind) declares
// once, by name and unit, and fills at every step. The closed loop and the per-step files
// copy what was declared without knowing what it means (docs/outputs.md, "Diagnostics").
// A plant kind also declares per-trial measures the same way (Plant::measures): one value
// per trial, which trials.csv and table.csv carry per controller, paired with the baseline.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace uampc {

struct DiagnosticSpec {
  std::string name;  // the per-step file's column, unique within the variant
  std::string unit;  // "m", "rad", "1", "cost", ...
  std::string doc;   // one line, for docs/outputs.md and `uampc validate`
};

// The most a variant may declare: the loop holds its values in a fixed array so that a
// step never allocates.
inline constexpr std::size_t kMaxDiagnostics = 16;
// The most per-trial measures a plant may declare (TrialOutcome holds them in a fixed array).
inline constexpr std::size_t kMaxMeasures = 8;

using DiagnosticList = std::vector<DiagnosticSpec>;

}  // namespace uampc
