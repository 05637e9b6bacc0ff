// The kinematics' own sin, cos and atan2 against long double libm, in ulps of the true
// value, over seeded random arguments of several magnitudes, plus the special values
// (signed zeros, the axes, non-finite arguments) where they must agree with libm.
//
// UAMPC_TEST_SEED overrides the seed; a failure prints it.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <numbers>

#include "world/random.hpp"
#include "robot/trig.hpp"

using namespace uampc;

namespace {

std::uint64_t base_seed() {
  const char* s = std::getenv("UAMPC_TEST_SEED");
  return s ? std::strtoull(s, nullptr, 10) : 20261213ULL;
}

// |approx - truth| in units in the last place of the truth rounded to double.
double ulps(double approx, long double truth) {
  const double t = std::abs(static_cast<double>(truth));
  const double ulp = std::nextafter(t, std::numeric_limits<double>::infinity()) - t;
  return static_cast<double>(std::abs(static_cast<long double>(approx) - truth) / ulp);
}

bool same_bits(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || (a == b && std::signbit(a) == std::signbit(b));
}

struct Worst {
  double ulps = 0.0;
  double at = 0.0, at2 = 0.0;
  void see(double u, double x, double x2 = 0.0) {
    if (u > ulps) ulps = u, at = x, at2 = x2;
  }
};

constexpr int kDraws = 200000;  // pairs per magnitude

}  // namespace

TEST_CASE("trig: sin and cos are within 2 ulp up to the fast limit") {
  const std::uint64_t seed = base_seed();
  INFO("seed " << seed << " (UAMPC_TEST_SEED)");
  Engine e(seed);
  struct Range {
    double half_width, bound;
  };
  for (const Range range : {Range{std::numbers::pi / 4, 2.0}, Range{4.0, 2.0}, Range{100.0, 2.0},
                            Range{kFastTrigLimit, 2.0}}) {
    Worst ws, wc;
    for (int n = 0; n < kDraws; ++n) {
      double x[2], s[2], c[2];
      for (double& v : x) v = range.half_width * (2.0 * e.uniform() - 1.0);
      sincos_batch<2>(x, s, c);
      for (int i = 0; i < 2; ++i) {
        const long double xl = x[i];
        ws.see(ulps(s[i], std::sin(xl)), x[i]);
        wc.see(ulps(c[i], std::cos(xl)), x[i]);
      }
    }
    INFO("|x| <= " << range.half_width << ": sin worst " << ws.ulps << " ulp at " << ws.at
                   << ", cos worst " << wc.ulps << " ulp at " << wc.at);
    CHECK(ws.ulps <= range.bound);
    CHECK(wc.ulps <= range.bound);
  }
}

TEST_CASE("trig: sin and cos at multiples of pi/2, and each lane independent of its neighbour") {
  // Near the quadrant boundaries the reduction picks the neighbouring multiple either
  // way; both must give the same value to rounding.
  for (int k = -8; k <= 8; ++k) {
    const double q = k * (std::numbers::pi / 2);
    double x[4] = {q, std::nextafter(q, 10.0), std::nextafter(q, -10.0), 0.0};
    double s[4], c[4];
    sincos_batch<4>(x, s, c);
    for (int i = 0; i < 3; ++i) {
      INFO("x = " << x[i]);
      CHECK(std::abs(s[i] - std::sin(x[i])) <= 2e-16);
      CHECK(std::abs(c[i] - std::cos(x[i])) <= 2e-16);
    }
    CHECK(s[3] == 0.0);
    CHECK(c[3] == 1.0);
    double one[2] = {x[1], x[1]}, s1[2], c1[2];
    sincos_batch<2>(one, s1, c1);
    CHECK(same_bits(s1[0], s[1]));
    CHECK(same_bits(c1[1], c[1]));
  }
}

TEST_CASE("trig: sin and cos next to every multiple of pi/2 up to the fast limit") {
  // The reduction's hard cases: x within a few ulp of k pi/2, where r = x - k pi/2 is
  // tiny and any rounding in forming it is large relative to the result.
  Worst w;
  const int k_max = static_cast<int>(kFastTrigLimit / (std::numbers::pi / 2));
  for (int k = 1; k <= k_max; ++k) {
    const double q = static_cast<double>(k * (std::numbers::pi_v<long double> / 2));
    // The nearest double to k pi/2 and its neighbours up to 4 ulp above and 3 below,
    // with alternating signs of x.
    double x[8];
    double up = q, down = q;
    x[0] = q;
    for (int j = 1; j < 8; ++j) x[j] = j % 2 ? (up = std::nextafter(up, 1e9)) : (down = std::nextafter(down, 0.0));
    if (k % 2 == 0) {
      for (double& v : x) v = -v;
    }
    double s[8], c[8];
    sincos_batch<8>(x, s, c);
    for (int j = 0; j < 8; ++j) {
      const long double xl = x[j];
      w.see(std::max(ulps(s[j], std::sin(xl)), ulps(c[j], std::cos(xl))), x[j]);
    }
  }
  INFO("worst " << w.ulps << " ulp at x = " << w.at);
  CHECK(w.ulps <= 2.0);
}

TEST_CASE("trig: sin and cos of large and non-finite angles are libm's") {
  const double inf = std::numeric_limits<double>::infinity();
  double x[6] = {1e300, -3.5e7, inf, -inf, std::nan(""), 0.5};
  double s[6], c[6];
  sincos_batch<6>(x, s, c);
  for (int i = 0; i < 6; ++i) {
    INFO("x = " << x[i]);
    if (std::abs(x[i]) > kFastTrigLimit || !std::isfinite(x[i])) {
      CHECK(same_bits(s[i], std::sin(x[i])));
      CHECK(same_bits(c[i], std::cos(x[i])));
    }
  }
  // The fast lane next to the libm ones is untouched by them.
  CHECK(std::abs(s[5] - std::sin(0.5)) <= 1e-16);
}

TEST_CASE("trig: atan2 is within 2.5 ulp over all quadrants and magnitudes") {
  const std::uint64_t seed = base_seed();
  INFO("seed " << seed << " (UAMPC_TEST_SEED)");
  Engine e(derive_seed(seed, 1));
  Worst w;
  for (int n = 0; n < 4 * kDraws; ++n) {
    double y[2], x[2], a[2];
    for (int i = 0; i < 2; ++i) {
      // Ratios from 2^-40 to 2^40 either way, and rotation-matrix-like entries.
      const int spread = n % 2 ? 40 : 0;
      const int ex = static_cast<int>(e.uniform() * (2 * spread + 1)) - spread;
      y[i] = std::ldexp(2.0 * e.uniform() - 1.0, ex);
      x[i] = 2.0 * e.uniform() - 1.0;
    }
    atan2_batch<2>(y, x, a);
    for (int i = 0; i < 2; ++i) {
      w.see(ulps(a[i], std::atan2(static_cast<long double>(y[i]), static_cast<long double>(x[i]))),
            y[i], x[i]);
    }
  }
  INFO("worst " << w.ulps << " ulp at y = " << w.at << ", x = " << w.at2);
  CHECK(w.ulps <= 2.5);
}

TEST_CASE("trig: atan2 matches libm on signed zeros, the axes and non-finite arguments") {
  const double inf = std::numeric_limits<double>::infinity();
  const double values[] = {0.0, -0.0, 1.0, -1.0, 0.75, -2.0, inf, -inf, std::nan("")};
  for (double y : values) {
    for (double x : values) {
      double ys[2] = {y, 0.25}, xs[2] = {x, 0.5}, a[2];
      atan2_batch<2>(ys, xs, a);
      INFO("atan2(" << y << ", " << x << ") = " << a[0] << ", libm " << std::atan2(y, x));
      const bool exact_in_libm = y == 0.0 || x == 0.0 || !std::isfinite(y) || !std::isfinite(x);
      if (exact_in_libm) {
        CHECK(same_bits(a[0], std::atan2(y, x)));
      } else {
        CHECK(ulps(a[0], std::atan2(static_cast<long double>(y), static_cast<long double>(x))) <= 2.5);
      }
      CHECK(ulps(a[1], std::atan2(0.25L, 0.5L)) <= 2.5);
    }
  }
}
