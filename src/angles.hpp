// Angles: the one wrap to (-pi, pi] used for orientation differences everywhere.
#pragma once

#include <cmath>
#include <numbers>

namespace uampc {

// The angle a + 2 pi k in (-pi, pi]. Most values passed here (differences of nearby
// angles) already lie there and are returned as they are; only the others pay for
// std::remainder, which is exact, so both paths give the same bits.
inline double wrap_angle(double a) {
  constexpr double pi = std::numbers::pi;
  if (a > -pi && a <= pi) return a;
  double w = std::remainder(a, 2.0 * pi);  // in [-pi, pi]
  if (w <= -pi) w += 2.0 * pi;
  return w;
}

}  // namespace uampc
