// Streaming statistics against two-pass truths, and the t quantiles against tables.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "world/random.hpp"
#include "experiment/stats.hpp"

using namespace uampc;

namespace {

struct TwoPass {
  double mean = 0, var = 0;
};
TwoPass two_pass(const std::vector<double>& x) {
  TwoPass t;
  for (double v : x) t.mean += v;
  t.mean /= static_cast<double>(x.size());
  for (double v : x) t.var += (v - t.mean) * (v - t.mean);
  t.var /= static_cast<double>(x.size() - 1);
  return t;
}

}  // namespace

TEST_CASE("Welford mean and variance equal the two-pass values", "[stats]") {
  const std::uint64_t seed = GENERATE(1u, 2u, 3u, 4u, 5u);
  CAPTURE(seed);
  NormalSampler z(seed);
  std::vector<double> x;
  RunningStats s;
  for (int i = 0; i < 5000; ++i) {
    const double v = 1e4 + 300.0 * z();  // large offset: the naive sum-of-squares would lose digits
    x.push_back(v);
    s.add(v);
  }
  const TwoPass t = two_pass(x);
  CHECK(s.n == 5000);
  CHECK(s.mean == Approx(t.mean).epsilon(1e-14));
  CHECK(s.variance() == Approx(t.var).epsilon(1e-11));
  CHECK(s.std_error() == Approx(std::sqrt(t.var / 5000)).epsilon(1e-11));
}

TEST_CASE("merging blocks equals adding one by one", "[stats]") {
  NormalSampler z(42);
  RunningStats all, merged, block;
  for (int i = 0; i < 1000; ++i) {
    const double v = 5.0 + z();
    all.add(v);
    block.add(v);
    if (i % 64 == 63 || i == 999) {
      merged.merge(block);
      block = RunningStats{};
    }
  }
  CHECK(merged.n == all.n);
  CHECK(merged.mean == Approx(all.mean).epsilon(1e-13));
  CHECK(merged.m2 == Approx(all.m2).epsilon(1e-11));
  RunningStats empty;
  empty.merge(all);
  CHECK(empty.mean == all.mean);
  CHECK(empty.m2 == all.m2);
}

TEST_CASE("undefined statistics are NaN below two samples", "[stats]") {
  RunningStats s;
  s.add(3.0);
  CHECK(s.mean == 3.0);
  CHECK(std::isnan(s.variance()));
  const Interval ci = confidence95(s);
  CHECK(std::isnan(ci.lo));
  CHECK(std::isnan(ci.hi));
}

TEST_CASE("Student t quantiles match published tables", "[stats]") {
  // t_{0.975, dof} from standard tables (4 significant decimals).
  const std::vector<std::pair<double, double>> table = {
      {1, 12.7062}, {2, 4.3027}, {3, 3.1824}, {5, 2.5706}, {10, 2.2281}, {30, 2.0423}, {120, 1.9799},
      {199, 1.9720}, {300, 1.9679}, {1000, 1.9623}};
  for (const auto& [dof, t] : table) {
    CAPTURE(dof);
    CHECK(student_t_quantile(0.975, dof) == Approx(t).margin(2e-4));
  }
  CHECK(student_t_quantile(0.975, 1e9) == Approx(1.959964).margin(1e-6));
  CHECK(student_t_quantile(0.95, 10) == Approx(1.8125).margin(2e-4));
}

TEST_CASE("the 95% interval covers the true mean about 95% of the time", "[stats]") {
  NormalSampler z(7);
  int covered = 0;
  const int reps = 4000;
  for (int r = 0; r < reps; ++r) {
    RunningStats s;
    for (int i = 0; i < 8; ++i) s.add(2.0 + z());
    const Interval ci = confidence95(s);
    covered += ci.lo < 2.0 && 2.0 < ci.hi;
  }
  // Binomial(4000, 0.95): sd = 13.8 trials; 5 sd either side.
  CHECK(covered > 0.95 * reps - 70);
  CHECK(covered < 0.95 * reps + 70);
}

TEST_CASE("paired statistics count wins and the difference", "[stats]") {
  PairedStats p;
  p.add(1.0, 2.0);
  p.add(3.0, 2.5);
  p.add(2.0, 4.0);
  CHECK(p.bhu_wins == 2);
  CHECK(p.win_fraction() == Approx(2.0 / 3.0));
  CHECK(p.diff.mean == Approx((1.0 - 0.5 + 2.0) / 3.0));
  CHECK(p.nbhu.mean - p.bhu.mean == Approx(p.diff.mean));
}
