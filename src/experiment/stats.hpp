// Streaming statistics of Monte Carlo trials: memory does not grow with the trial
// count, and a fixed merge order makes results bitwise independent of threads and
// shards.
#pragma once

#include <cstdint>

namespace uampc {

// Welford's running mean and sum of squared deviations; merge() is Chan et al.'s
// pairwise update.
struct RunningStats {
  std::int64_t n = 0;
  double mean = 0.0;
  double m2 = 0.0;

  void add(double x);
  void merge(const RunningStats& other);
  double variance() const;  // sample variance (n - 1), NaN when n < 2
  double stddev() const;
  double std_error() const;  // stddev / sqrt(n), NaN when n < 2
};

struct Interval {
  double lo, hi;
};
// Two-sided 95% confidence interval of the mean (Student t with n - 1 degrees of freedom),
// NaN bounds when n < 2.
Interval confidence95(const RunningStats& s);
// Quantile of Student's t distribution at probability p in (0.5, 1) for dof >= 1.
double student_t_quantile(double p, double dof);

}  // namespace uampc
