// Test support: the seeded randomiser of the property tests (seed and instance count from
// UAMPC_TEST_SEED and UAMPC_TEST_INSTANCES), and an angle wrap by another route than the
// library's, for independent references.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/QR>

#include "world/random.hpp"

namespace uampc::testing {

inline std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v ? std::strtoull(v, nullptr, 0) : fallback;
}
inline int instance_count() { return static_cast<int>(env_or("UAMPC_TEST_INSTANCES", 1000)); }

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed), normal_(derive_seed(seed, 1)) {}
  double normal() { return normal_(); }
  double uniform() { return engine_.uniform(); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi) {
    return lo + static_cast<int>(engine_.next() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  double log_uniform(double lo_exp, double hi_exp) { return std::pow(10.0, uniform(lo_exp, hi_exp)); }
  template <int R, int C>
  Eigen::Matrix<double, R, C> gaussian() {
    Eigen::Matrix<double, R, C> m;
    for (int j = 0; j < C; ++j)
      for (int i = 0; i < R; ++i) m(i, j) = normal();
    return m;
  }
  Eigen::MatrixXd gaussian(int rows, int cols) {
    Eigen::MatrixXd m(rows, cols);
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < rows; ++i) m(i, j) = normal();
    return m;
  }
  template <int N>
  Eigen::Matrix<double, N, N> orthogonal() {
    const Eigen::HouseholderQR<Eigen::Matrix<double, N, N>> qr(gaussian<N, N>());
    return qr.householderQ();
  }

 private:
  Engine engine_;
  NormalSampler normal_;
};

// Wrap to (-pi, pi] through atan2, not the library's remainder.
inline double independent_wrap(double a) {
  const double w = std::atan2(std::sin(a), std::cos(a));
  return w == -std::numbers::pi ? std::numbers::pi : w;
}

}  // namespace uampc::testing
