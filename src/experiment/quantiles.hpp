// Streaming quantiles whose state depends only on the multiset of values added, so results
// are bitwise the same for any thread count, sharding or merge order.
//
// Up to kExactLimit values are kept exactly, sorted, and quantiles interpolate between
// order statistics (Hyndman-Fan type 7). Past the limit every value is folded into a
// logarithmic bin as in DDSketch (Masson et al. 2019): |x| in (g^(i-1), g^i] goes to bin
// i with g = (1 + a) / (1 - a), positive and negative values in separate maps, |x| below
// kZeroFloor into a zero count. Bin i reports 2 g^i / (g + 1), within a relative a of every
// value of the bin; a is a hair below kRelativeAccuracy to absorb rounding in log and exp.
// So a binned quantile is within kRelativeAccuracy of its order statistic (or 0 for it
// when that statistic is below kZeroFloor). Order independence: the bin of a value is a
// fixed function of the value and counts are integers, so binning commutes; the sorted
// list is canonical (-0 is stored as +0); and the switch to bins is decided by the total
// count alone, so merging two exact sketches past the limit bins everything, exactly as
// adding the values one by one would.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "experiment/stats.hpp"

namespace uampc {

class QuantileSketch {
 public:
  // Values are kept exactly up to this count; past it they are folded into the bins.
  static constexpr std::int64_t kExactLimit = 4096;
  // Relative accuracy of a binned quantile: |estimate - true order statistic| <= alpha |true|.
  static constexpr double kRelativeAccuracy = 1e-3;
  // Binned values with a smaller magnitude count as zero.
  static constexpr double kZeroFloor = 1e-300;

  void add(double x);                       // non-finite x: throw std::invalid_argument
  void merge(const QuantileSketch& other);  // any order of adds/merges gives the same state
  std::int64_t count() const { return count_; }
  bool exact() const { return count_ <= kExactLimit; }  // true while count() <= kExactLimit
  // p in [0, 1] (else std::invalid_argument); NaN when empty.
  // Exact mode: linear interpolation between the order statistics x_(k) (0-based, sorted
  // ascending) at rank h = p (n - 1): x_(floor h) + (h - floor h) (x_(floor h + 1) -
  // x_(floor h)), evaluated as numpy's linear method does (Hyndman-Fan type 7).
  // Binned mode: the representative of the bin holding x_(r) with r = floor(p (n - 1) + 1/2),
  // the nearest rank with halves rounded up; 0 when x_(r) is in the zero count.
  double quantile(double p) const;
  // The order statistic x_(rank), rank 0-based in [0, count()) (else std::invalid_argument):
  // exact in exact mode; in binned mode the representative of its bin (within
  // kRelativeAccuracy of it, or 0 when it is in the zero count).
  double order_statistic(std::int64_t rank) const;
  // One line of text (no newline), exact (hexadecimal doubles via fmt "{:a}" for values),
  // that parse() reads back to an equal sketch; for shard files.
  std::string serialize() const;
  static QuantileSketch parse(std::string_view text);  // usage_error on anything malformed
  bool operator==(const QuantileSketch&) const = default;

  // The bin of a magnitude m >= kZeroFloor, and the value a bin reports (positive).
  static int bin_index(double magnitude);
  static double bin_value(int index);

 private:
  void fold(double x);  // one value into its bin or the zero count
  void to_bins();       // exact -> binned, at the moment the count passes the limit

  std::int64_t count_ = 0;
  std::vector<double> values_;  // exact mode: all values, ascending
  // Binned mode: counts per bin index of |x|; zero_ counts |x| < kZeroFloor.
  std::map<int, std::int64_t> pos_, neg_;
  std::int64_t zero_ = 0;
};

// The distribution-free confidence interval of the median from order statistics. With n
// values sorted ascending, x_(1) <= ... <= x_(n), and B ~ Binomial(n, 1/2) the number of
// values below the population median m, P(x_(l) <= m <= x_(n+1-l)) >= P(l <= B <= n - l)
// = 1 - 2 P(B <= l - 1) for any distribution (equality for a continuous one). The rank is
// the largest l with 2 P(B <= l - 1) <= 0.05, so the interval is the narrowest symmetric
// one of at least 95% coverage; no l >= 1 qualifies below n = 6 (2 / 2^5 > 0.05).
// Returns that l (1-based), or 0 when n < 6. P(B <= k) is summed from its largest term
// (from lgamma) down; lgamma's rounding makes it about n log(n) 1e-16 relative (1e-11 at
// n = 1e4, 1e-5 at n = 1e9), which moves the rank only when a rank's coverage lies that
// close to 0.95.
std::int64_t median_interval_rank(std::int64_t n);
// P(B <= k) for B ~ Binomial(n, 1/2), as median_interval_rank evaluates it.
double binomial_half_cdf(std::int64_t n, std::int64_t k);
// [x_(l), x_(n+1-l)] with l = median_interval_rank(n): exact order statistics while the
// sketch is exact, bin representatives once binned (each bound within kRelativeAccuracy of
// its order statistic, so the coverage holds up to that relative widening or narrowing).
// NaN bounds when n < 6.
Interval median_confidence95(const QuantileSketch& s);

}  // namespace uampc
