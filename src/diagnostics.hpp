// Per-step diagnostics: quantities a variant (a controller kind or a plant kind) declares
// once, by name and unit, and fills at every step. The closed loop and the per-step files
// copy what was declared without knowing what it means (docs/outputs.md, "Diagnostics").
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

using DiagnosticList = std::vector<DiagnosticSpec>;

}  // namespace uampc
