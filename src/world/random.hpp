// Reproducible randomness: a specified engine and the project's own normal sampler,
// so a seed gives the same numbers with every compiler and standard library.
#pragma once

#include <cstdint>

namespace uampc {

// SplitMix64 finaliser: mixes a 64-bit value into a well-spread one.
std::uint64_t mix64(std::uint64_t x);
// Seed of one stream from a base seed and a list of indices (order matters).
std::uint64_t derive_seed(std::uint64_t base, std::uint64_t a, std::uint64_t b = 0);

// xoshiro256** (Blackman and Vigna), seeded through SplitMix64.
class Engine {
 public:
  explicit Engine(std::uint64_t seed);
  std::uint64_t next();
  // Uniform on the open interval (0, 1), 53 random bits.
  double uniform();

 private:
  std::uint64_t s_[4];
};

// Standard normal by the Marsaglia polar method on an Engine; keeps the spare.
class NormalSampler {
 public:
  explicit NormalSampler(std::uint64_t seed) : engine_(seed) {}
  double operator()();

 private:
  Engine engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace uampc
