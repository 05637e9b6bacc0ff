// A fingerprint of what decides an experiment's numbers, computed from the typed
// experiment (not from the text of its dump): seed, trials, grid, every setting of every
// point, the controllers, and the contents of the files a run reads (robot description,
// trajectories, human replays). The output section is left out, so shards of one
// experiment agree even when they were started with different --out or output.* options.
#pragma once

#include <cstdint>
#include <string>

#include "experiment/experiment.hpp"

namespace uampc {

// The canonical text the fingerprint is taken of (exact: doubles in hexadecimal).
std::string canonical_experiment(const Experiment& e);
std::uint64_t experiment_fingerprint(const Experiment& e);
// FNV-1a, 64 bits.
std::uint64_t fingerprint(std::string_view text);

}  // namespace uampc
