#include "experiment/stats.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace uampc {

void RunningStats::add(double x) {
  ++n;
  const double delta = x - mean;
  mean += delta / static_cast<double>(n);
  m2 += delta * (x - mean);
}

void RunningStats::merge(const RunningStats& o) {
  if (o.n == 0) return;
  if (n == 0) {
    *this = o;
    return;
  }
  const double na = static_cast<double>(n), nb = static_cast<double>(o.n);
  const double total = na + nb;
  const double delta = o.mean - mean;
  mean += delta * (nb / total);
  m2 += o.m2 + delta * delta * (na * nb / total);
  n += o.n;
}

double RunningStats::variance() const {
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  return m2 / static_cast<double>(n - 1);
}

double RunningStats::stddev() const { return std::sqrt(variance()); }

double RunningStats::std_error() const { return stddev() / std::sqrt(static_cast<double>(n)); }

namespace {

// P(|T| < t) for Student's t with an integer number of degrees of freedom, by the finite
// trigonometric series (Abramowitz and Stegun 26.7.3 and 26.7.4).
double t_central_probability(double t, int dof) {
  const double theta = std::atan(t / std::sqrt(static_cast<double>(dof)));
  const double c2 = std::cos(theta) * std::cos(theta), s = std::sin(theta);
  double sum = 0.0, term = 1.0;
  if (dof % 2 == 0) {
    for (int k = 2; k <= dof; k += 2) {  // 1 + c^2/2 + c^4 (1.3)/(2.4) + ...
      sum += term;
      term *= c2 * (k - 1) / k;
    }
    return s * sum;
  }
  if (dof == 1) return 2.0 * theta / std::numbers::pi;
  term = std::cos(theta);
  for (int k = 3; k <= dof; k += 2) {  // c + c^3 (2/3) + c^5 (2.4)/(3.5) + ...
    sum += term;
    term *= c2 * (k - 1) / k;
  }
  return 2.0 / std::numbers::pi * (theta + s * sum);
}

}  // namespace

double student_t_quantile(double p, double dof) {
  // Exact (series and bisection) up to 200 degrees of freedom; above, the Cornish-Fisher
  // expansion around the normal quantile, whose error there is below 1e-8.
  if (dof <= 200.0 && dof == std::floor(dof)) {
    const double target = 2.0 * p - 1.0;
    double lo = 0.0, hi = 1.0;
    while (t_central_probability(hi, static_cast<int>(dof)) < target) hi *= 2.0;
    for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
      const double mid = 0.5 * (lo + hi);
      (t_central_probability(mid, static_cast<int>(dof)) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  // Normal quantile by Acklam's rational approximation refined by one Halley step.
  const double q = p - 0.5;
  double z;
  {
    static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                               -2.759285104469687e+02, 1.383577518672690e+02,
                               -3.066479806614716e+01, 2.506628277459239e+00};
    static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                               -1.556989798598866e+02, 6.680131188771972e+01,
                               -1.328068155288572e+01};
    static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                               -2.400758277161838e+00, -2.549732539343734e+00,
                               4.374664141464968e+00,  2.938163982698783e+00};
    static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                               2.445134137142996e+00, 3.754408661907416e+00};
    if (std::abs(q) <= 0.5 - 0.02425) {
      const double r = q * q;
      z = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
          (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
    } else {
      // Upper tail (p > 0.5 here): the lower-tail formula at 1 - p, negated.
      const double r = std::sqrt(-2.0 * std::log(1.0 - p));
      z = -(((((c[0] * r + c[1]) * r + c[2]) * r + c[3]) * r + c[4]) * r + c[5]) /
          ((((d[0] * r + d[1]) * r + d[2]) * r + d[3]) * r + 1.0);
    }
    const double e = 0.5 * std::erfc(-z / std::numbers::sqrt2) - p;
    const double u = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(z * z / 2.0);
    z = z - u / (1.0 + z * u / 2.0);
  }
  const double z2 = z * z, v = dof;
  const double g1 = (z2 + 1.0) * z / 4.0;
  const double g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
  const double g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
  const double g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
  return z + g1 / v + g2 / (v * v) + g3 / (v * v * v) + g4 / (v * v * v * v);
}

Interval confidence95(const RunningStats& s) {
  if (s.n < 2) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  const double half = student_t_quantile(0.975, static_cast<double>(s.n - 1)) * s.std_error();
  return {s.mean - half, s.mean + half};
}

}  // namespace uampc
