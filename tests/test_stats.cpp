// Streaming statistics against two-pass truths, the t quantiles against tables, and the
// quantile sketch against sort-based order statistics.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "error.hpp"
#include "world/random.hpp"
#include "experiment/quantiles.hpp"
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


namespace {

const std::vector<double> kProbes = {0.05, 0.25, 0.5, 0.75, 0.95};

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// Hyndman-Fan type 7 from a sorted copy, written independently of the sketch.
double type7(std::vector<double> x, double p) {
  std::sort(x.begin(), x.end());
  const double h = p * static_cast<double>(x.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const auto hi = static_cast<std::size_t>(std::ceil(h));
  return x[lo] + (h - std::floor(h)) * (x[hi] - x[lo]);
}

// The order statistic a binned quantile stands for: rank floor(p (n - 1) + 1/2).
double order_statistic(const std::vector<double>& sorted, double p) {
  const double h = p * static_cast<double>(sorted.size() - 1);
  return sorted[static_cast<std::size_t>(std::floor(h + 0.5))];
}

void shuffle(std::vector<double>& x, std::uint64_t seed) {
  Engine e(seed);
  for (std::size_t i = x.size(); i > 1; --i) std::swap(x[i - 1], x[e.next() % i]);
}

QuantileSketch sketch_of(const std::vector<double>& x) {
  QuantileSketch s;
  for (double v : x) s.add(v);
  return s;
}

// Consecutive blocks of the given sizes (the last one takes the rest), as the runner's jobs.
std::vector<QuantileSketch> blocks(const std::vector<double>& x,
                                   const std::vector<std::size_t>& sizes) {
  std::vector<QuantileSketch> out;
  std::size_t i = 0, b = 0;
  while (i < x.size()) {
    const std::size_t n = b < sizes.size() ? sizes[b++] : x.size() - i;
    QuantileSketch s;
    for (std::size_t k = i; k < std::min(i + n, x.size()); ++k) s.add(x[k]);
    out.push_back(s);
    i += n;
  }
  return out;
}

// Relative error of a binned estimate; values below the zero floor must be reported as 0.
double binned_error(double estimate, double truth) {
  if (std::abs(truth) < QuantileSketch::kZeroFloor) return estimate == 0.0 ? 0.0 : 1.0;
  return std::abs(estimate - truth) / std::abs(truth);
}

Error parse_error(const std::string& text) {
  try {
    QuantileSketch::parse(text);
  } catch (const Error& e) {
    return e;
  }
  return Error(Error::Kind::run, "parse accepted the text");
}

}  // namespace

TEST_CASE("exact quantiles equal hand-computed type 7 values", "[stats][quantiles]") {
  QuantileSketch a;
  for (double v : {4.0, 1.0, 3.0, 2.0}) a.add(v);
  CHECK(a.exact());
  CHECK(a.count() == 4);
  CHECK(a.quantile(0.0) == 1.0);
  CHECK(a.quantile(0.25) == 1.75);
  CHECK(a.quantile(0.5) == 2.5);
  CHECK(a.quantile(0.75) == 3.25);
  CHECK(a.quantile(1.0) == 4.0);
  CHECK(a.quantile(0.05) == Approx(1.15).epsilon(1e-15));
  CHECK(a.quantile(0.95) == Approx(3.85).epsilon(1e-15));

  QuantileSketch b;  // sorted: -1 0 2 3 10
  for (double v : {3.0, -1.0, 0.0, 10.0, 2.0}) b.add(v);
  CHECK(b.quantile(0.25) == 0.0);
  CHECK(b.quantile(0.5) == 2.0);
  CHECK(b.quantile(0.75) == 3.0);
  CHECK(b.quantile(0.1) == Approx(-0.6).epsilon(1e-15));
  CHECK(b.quantile(0.95) == Approx(8.6).epsilon(1e-15));

  QuantileSketch c;
  for (double v : {1.0, 2.0, 1.0}) c.add(v);
  CHECK(c.quantile(0.5) == 1.0);
  CHECK(c.quantile(0.75) == 1.5);

  QuantileSketch one;
  one.add(7.0);
  for (double p : {0.0, 0.05, 0.5, 1.0}) CHECK(one.quantile(p) == 7.0);
}

TEST_CASE("exact quantiles equal a sort-based reference on random sets", "[stats][quantiles]") {
  Engine e(11);
  NormalSampler z(12);
  for (int rep = 0; rep < 200; ++rep) {
    const auto n = static_cast<std::size_t>(1 + e.next() % 600);
    std::vector<double> x(n);
    for (double& v : x) v = rep % 2 ? 100.0 * z() : std::exp(10.0 + 3.0 * z());
    if (rep % 5 == 0)
      for (std::size_t i = 0; i < n; i += 3) x[i] = x[0];  // ties
    const QuantileSketch s = sketch_of(x);
    REQUIRE(s.exact());
    const double scale = std::abs(type7(x, 0.0)) + std::abs(type7(x, 1.0));
    for (double p : {0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0, e.uniform()}) {
      CAPTURE(rep, n, p);
      CHECK(s.quantile(p) == Approx(type7(x, p)).epsilon(1e-15).margin(1e-15 * scale));
    }
  }
}

TEST_CASE("every bin reports a value within the relative accuracy", "[stats][quantiles]") {
  // A log sweep over the whole binned range, with the extremes themselves.
  std::vector<double> m = {QuantileSketch::kZeroFloor, std::numeric_limits<double>::max()};
  for (double v = QuantileSketch::kZeroFloor; v < 1e308; v *= 1.000137) m.push_back(v);
  std::sort(m.begin(), m.end());
  double worst = 0.0;
  int previous = QuantileSketch::bin_index(m.front()), descents = 0;
  for (double v : m) {
    const int i = QuantileSketch::bin_index(v);
    descents += i < previous;  // must stay monotone, so the bins keep the order of the values
    previous = i;
    worst = std::max(worst, std::abs(QuantileSketch::bin_value(i) - v) / v);
  }
  CAPTURE(worst);
  CHECK(descents == 0);
  CHECK(worst <= QuantileSketch::kRelativeAccuracy);
  CHECK(worst > 0.99 * QuantileSketch::kRelativeAccuracy);  // the bins are as wide as allowed
}

TEST_CASE("binned quantiles of log-normal costs are within the relative accuracy",
          "[stats][quantiles]") {
  NormalSampler z(21);
  std::vector<double> x(100000);
  for (double& v : x) v = std::exp(std::log(1e5) + 2.0 * z());  // about 1e1 .. 1e9
  const QuantileSketch s = sketch_of(x);
  REQUIRE_FALSE(s.exact());
  std::sort(x.begin(), x.end());
  for (double p : kProbes) {
    CAPTURE(p, s.quantile(p), order_statistic(x, p));
    CHECK(binned_error(s.quantile(p), order_statistic(x, p)) <= QuantileSketch::kRelativeAccuracy);
  }
  double worst = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    const double p = k / 1000.0;
    worst = std::max(worst, binned_error(s.quantile(p), order_statistic(x, p)));
  }
  CAPTURE(worst);
  CHECK(worst <= QuantileSketch::kRelativeAccuracy);
  CHECK(worst > 0.5 * QuantileSketch::kRelativeAccuracy);  // binned, not exact
}

TEST_CASE("binned quantiles of mixed-sign differences with zeros are within the accuracy",
          "[stats][quantiles]") {
  NormalSampler z(31);
  Engine e(32);
  std::vector<double> x(30000);
  for (double& v : x) {
    const double u = e.uniform();
    v = u < 0.2    ? 0.0
        : u < 0.22 ? 1e-305 * z()
                   : 1e3 * z();  // exact ties at 0, some below the floor
  }
  const QuantileSketch s = sketch_of(x);
  REQUIRE_FALSE(s.exact());
  std::sort(x.begin(), x.end());
  double worst = 0.0;
  std::vector<double> probes = kProbes;
  for (int k = 0; k <= 1000; ++k) probes.push_back(k / 1000.0);
  for (double p : probes) {
    CAPTURE(p, s.quantile(p), order_statistic(x, p));
    const double err = binned_error(s.quantile(p), order_statistic(x, p));
    CHECK(err <= QuantileSketch::kRelativeAccuracy);
    worst = std::max(worst, err);
  }
  CHECK(s.quantile(0.0) < 0.0);
  CHECK(s.quantile(0.5) == 0.0);  // ~22% of the mass sits at (or reports as) 0 around the median
  CHECK(s.quantile(1.0) > 0.0);
  CAPTURE(worst);
  CHECK(worst > 0.5 * QuantileSketch::kRelativeAccuracy);
}

TEST_CASE("binned quantiles take the order statistic at the nearest rank, halves up",
          "[stats][quantiles]") {
  // 8193 values: ranks 0 .. 4096 hold 1, ranks 4097 .. 8192 hold 2; p (n - 1) is exact here.
  QuantileSketch s;
  for (int i = 0; i < 8193; ++i) s.add(i <= 4096 ? 1.0 : 2.0);
  REQUIRE_FALSE(s.exact());
  const double one = QuantileSketch::bin_value(QuantileSketch::bin_index(1.0));
  const double two = QuantileSketch::bin_value(QuantileSketch::bin_index(2.0));
  CHECK(s.quantile(4096.0 / 8192) == one);
  CHECK(s.quantile(4096.4 / 8192) == one);  // rank 4096.4 -> 4096
  CHECK(s.quantile(4096.5 / 8192) == two);  // rank 4096.5 -> 4097: halves go up
  CHECK(s.quantile(4095.5 / 8192) == one);  // rank 4095.5 -> 4096
  CHECK(s.quantile(0.0) == one);
  CHECK(s.quantile(1.0) == two);
  CHECK(std::abs(one - 1.0) <= QuantileSketch::kRelativeAccuracy);
  CHECK(std::abs(two - 2.0) <= 2.0 * QuantileSketch::kRelativeAccuracy);
}

TEST_CASE("the sketch is the same for any order of adds and merges", "[stats][quantiles]") {
  const std::size_t n = GENERATE(std::size_t{1}, std::size_t{64}, std::size_t{1000},
                                 std::size_t{4096}, std::size_t{4097}, std::size_t{20000});
  CAPTURE(n);
  NormalSampler z(41);
  Engine e(42);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = e.uniform();
    x[i] = u < 0.1    ? 0.0
           : u < 0.15 ? -0.0
           : u < 0.2  ? 17.0
                      : 1e4 * z();  // zeros of both signs, ties
  }
  const QuantileSketch ref = sketch_of(x);
  CHECK(ref.count() == static_cast<std::int64_t>(n));
  CHECK(ref.exact() == (n <= 4096));

  std::vector<QuantileSketch> variants;
  {
    std::vector<double> r(x.rbegin(), x.rend());
    variants.push_back(sketch_of(r));
    std::vector<double> sh = x;
    shuffle(sh, 43);
    variants.push_back(sketch_of(sh));
  }
  // Blocks of 64 in job order, and in reverse order.
  const std::vector<QuantileSketch> b64 = blocks(x, std::vector<std::size_t>(n / 64 + 1, 64));
  {
    QuantileSketch fwd, rev;
    for (const auto& b : b64) fwd.merge(b);
    for (auto it = b64.rbegin(); it != b64.rend(); ++it) rev.merge(*it);
    variants.push_back(fwd);
    variants.push_back(rev);
  }
  // Pairwise tree of the blocks, as threads merging their partial results.
  {
    std::vector<QuantileSketch> level = b64;
    while (level.size() > 1) {
      std::vector<QuantileSketch> next;
      for (std::size_t i = 0; i + 1 < level.size(); i += 2) {
        next.push_back(level[i + 1]);
        next.back().merge(level[i]);
      }
      if (level.size() % 2) next.push_back(level.back());
      level = next;
    }
    variants.push_back(level.front());
  }
  // Random splits of a shuffled copy, merged in reverse, into a sketch that already holds a block.
  for (std::uint64_t seed : {44u, 45u, 46u}) {
    std::vector<double> sh = x;
    shuffle(sh, seed);
    Engine se(seed);
    std::vector<std::size_t> sizes;
    for (std::size_t total = 0; total < n;) total += sizes.emplace_back(1 + se.next() % 3000);
    std::vector<QuantileSketch> parts = blocks(sh, sizes);
    QuantileSketch m = parts.back();
    for (std::size_t i = parts.size() - 1; i-- > 0;) m.merge(parts[i]);
    variants.push_back(m);
  }
  // Into an empty sketch, and an empty sketch into a full one.
  {
    QuantileSketch m;
    m.merge(ref);
    m.merge(QuantileSketch{});
    variants.push_back(m);
  }

  for (std::size_t v = 0; v < variants.size(); ++v) {
    CAPTURE(v);
    CHECK(variants[v] == ref);
    CHECK(variants[v].serialize() == ref.serialize());
    for (int k = 0; k <= 100; ++k)
      CHECK(bits(variants[v].quantile(k / 100.0)) == bits(ref.quantile(k / 100.0)));
  }
}

TEST_CASE("the switch to bins depends on the merged count only", "[stats][quantiles]") {
  NormalSampler z(51);
  std::vector<double> x(4097);
  for (double& v : x) v = std::exp(5.0 + z());
  const std::vector<double> first(x.begin(), x.begin() + 4000);
  const std::vector<double> at_limit(x.begin(), x.begin() + 4096);

  QuantileSketch a = sketch_of(first), b = sketch_of({x.begin() + 4000, x.begin() + 4096});
  a.merge(b);
  CHECK(a.exact());  // 4096: still exact
  CHECK(a == sketch_of(at_limit));
  CHECK(a.quantile(0.5) == type7(at_limit, 0.5));

  QuantileSketch c = sketch_of(first), d = sketch_of({x.begin() + 4000, x.end()});
  REQUIRE(c.exact());
  REQUIRE(d.exact());
  c.merge(d);
  CHECK_FALSE(c.exact());  // 4097: both exact halves are binned together
  CHECK(c == sketch_of(x));
  QuantileSketch e = sketch_of(at_limit);
  e.add(x.back());
  CHECK(e == c);
  QuantileSketch self = sketch_of(first);
  self.merge(self);  // 8000 values, each twice
  std::vector<double> twice = first;
  twice.insert(twice.end(), first.begin(), first.end());
  CHECK(self == sketch_of(twice));
}

TEST_CASE("serialize and parse round-trip exactly", "[stats][quantiles]") {
  NormalSampler z(61);
  std::vector<QuantileSketch> cases(4);
  for (double v : {0.0, -1.5, 5e-324, std::numeric_limits<double>::max(),
                   -std::numeric_limits<double>::max(), 0.1, 0.1, 1e-310})
    cases[1].add(v);
  for (int i = 0; i < 4096; ++i) cases[2].add(1e3 * z());
  for (int i = 0; i < 9000; ++i) cases[3].add(i % 7 ? 1e3 * z() : 0.0);
  REQUIRE(cases[2].exact());
  REQUIRE_FALSE(cases[3].exact());
  for (std::size_t k = 0; k < cases.size(); ++k) {
    CAPTURE(k);
    const std::string text = cases[k].serialize();
    CHECK(text.find('\n') == std::string::npos);
    const QuantileSketch back = QuantileSketch::parse(text);
    CHECK(back == cases[k]);
    CHECK(back.serialize() == text);
    for (double p : {0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0}) {
      if (k == 0)
        CHECK(std::isnan(back.quantile(p)));
      else
        CHECK(bits(back.quantile(p)) == bits(cases[k].quantile(p)));
    }
  }
  CHECK(cases[1].serialize() ==
        "qsketch1 a=0x1.0624dd2f1a9fcp-10 limit=4096 exact 8 -0x1.fffffffffffffp+1023 -0x1.8p+0 "
        "0x0p+0 0x0.0000000000001p-1022 0x0.012688b70e62bp-1022 0x1.999999999999ap-4 "
        "0x1.999999999999ap-4 0x1.fffffffffffffp+1023");
  // Shards read back and merged give what merging in memory gives.
  QuantileSketch in_memory = cases[2], from_text = QuantileSketch::parse(cases[2].serialize());
  in_memory.merge(cases[3]);
  from_text.merge(QuantileSketch::parse(cases[3].serialize()));
  CHECK(from_text == in_memory);
}

TEST_CASE("malformed sketch text is a usage error that says what is wrong", "[stats][quantiles]") {
  const std::string head = "qsketch1 a=0x1.0624dd2f1a9fcp-10 limit=4096 ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "the text ends early, expected 'qsketch1'"},
      {"qsketch2 a=0x1p+0", "expected text starting with 'qsketch1', got 'qsketch2'"},
      {"qsketch1 a=0x1.0624dd2f1a9fcp-9 limit=4096 exact 0", "this build reads only"},
      {"qsketch1 a=0x1.0624dd2f1a9fcp-10 limit=100 exact 0", "exact limit 4096"},
      {head + "fuzzy 3", "mode 'fuzzy' is neither 'exact' nor 'binned'"},
      {head + "exact -1", "count '-1' is not a non-negative integer"},
      {head + "exact 2 0x1p+0", "the text ends early, expected value 2 of 2"},
      {head + "exact 2 0x1p+0 1.5", "value 2 '1.5' is not a finite hexadecimal double"},
      {head + "exact 1 0x1p+0x", "value 1 '0x1p+0x' is not a finite hexadecimal double"},
      {head + "exact 1 0xinf", "is not a finite hexadecimal double"},
      {head + "exact 2 0x1p+1 0x1p+0", "value 2 '0x1p+0' is below the one before"},
      {head + "exact 1 0x1p+0 0x1p+0", "unexpected text after the end: '0x1p+0'"},
      {head + "exact 5000", "exact mode holds at most 4096 values, got a count of 5000"},
      {head + "binned 10 zero 10 neg 0 pos 0", "binned mode needs a count above 4096, got 10"},
      {head + "binned 5000 zer 0", "expected 'zero', got 'zer'"},
      {head + "binned 5000 zero 4000 neg 0 pos 1 5:999",
       "the bins hold 4999 values but the count says 5000"},
      {head + "binned 5000 zero 0 neg 0 pos 2 5:2500 5:2500",
       "pos bin '5:2500': the indexes must be strictly ascending"},
      {head + "binned 5000 zero 0 neg 1 5:-5000 pos 0", "neg bin '5:-5000' is not index:count"},
      {head + "binned 5000 zero 0 neg 0 pos 1 5x5000", "pos bin '5x5000' is not index:count"},
      {head + "binned 5000 zero 0 neg 0 pos 1 999999999:5000", "with an index in [-345"},
      {head + "binned 5000 zero 0 neg 0 pos 2 5:4999",
       "the text ends early, expected pos bin 2 of 2"},
  };
  for (const auto& [text, message] : cases) {
    CAPTURE(text);
    const Error e = parse_error(text);
    CHECK(e.kind() == Error::Kind::usage);
    CHECK_THAT(e.what(), Catch::Contains(message));
    CHECK_THAT(e.what(), Catch::StartsWith("quantile sketch: "));
  }
  CHECK_THROWS_AS(QuantileSketch::parse("nonsense"), Error);
}

TEST_CASE("an empty sketch is NaN and non-finite values are refused", "[stats][quantiles]") {
  QuantileSketch s;
  CHECK(s.count() == 0);
  CHECK(s.exact());
  for (double p : {0.0, 0.5, 1.0}) CHECK(std::isnan(s.quantile(p)));
  CHECK_THROWS_AS(s.add(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  CHECK_THROWS_AS(s.add(std::numeric_limits<double>::infinity()), std::invalid_argument);
  CHECK_THROWS_AS(s.add(-std::numeric_limits<double>::infinity()), std::invalid_argument);
  CHECK(s.count() == 0);  // a refused value leaves the sketch as it was
  CHECK(s == QuantileSketch{});
  s.add(1.0);
  CHECK_THROWS_AS(s.quantile(-0.1), std::invalid_argument);
  CHECK_THROWS_AS(s.quantile(1.5), std::invalid_argument);
  CHECK_THROWS_AS(s.quantile(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

// Student t quantiles against references computed independently with mpmath (40 digits:
// t solving (2 - I_{v/(v+t^2)}(v/2, 1/2)) / 2 = p by mpmath.findroot on the regularised
// incomplete beta function mpmath.betainc), printed to 20 digits. Both sides of the
// branch at 200 degrees of freedom.
TEST_CASE("the Student t quantile is within 1e-10 relative of 20-digit references", "[stats][t]") {
  struct Ref {
    double dof, p, t;
  };
  const Ref refs[] = {
      {1, 0.9, 3.0776835371752534026},
      {1, 0.975, 12.706204736174704646},
      {1, 0.995, 63.656741162871580995},
      {2, 0.9, 1.8856180831641267317},
      {2, 0.975, 4.3026527297494638523},
      {2, 0.995, 9.9248432009182931147},
      {3, 0.9, 1.6377443536962101055},
      {3, 0.975, 3.1824463052837095927},
      {3, 0.995, 5.8409093097333572607},
      {4, 0.9, 1.5332062740589439108},
      {4, 0.975, 2.7764451051977943578},
      {4, 0.995, 4.6040948713499932254},
      {5, 0.9, 1.4758840488244810785},
      {5, 0.975, 2.5705818356363155147},
      {5, 0.995, 4.0321429835552280784},
      {6, 0.9, 1.4397557472651484118},
      {6, 0.975, 2.4469118511449699711},
      {6, 0.995, 3.7074280213247798242},
      {7, 0.9, 1.4149239276505084776},
      {7, 0.975, 2.3646242515927853417},
      {7, 0.995, 3.4994832973504939201},
      {8, 0.9, 1.3968153097438647169},
      {8, 0.975, 2.3060041352041666833},
      {8, 0.995, 3.3553873313333955052},
      {9, 0.9, 1.3830287383966323087},
      {9, 0.975, 2.2621571627982055426},
      {9, 0.995, 3.2498355415921262756},
      {10, 0.9, 1.3721836411103356272},
      {10, 0.975, 2.2281388519862747484},
      {10, 0.995, 3.1692726726169512346},
      {150, 0.9, 1.2872209136149460829},
      {150, 0.975, 1.9759053308966205192},
      {150, 0.995, 2.6090025658655382212},
      {160, 0.9, 1.2868650839525039556},
      {160, 0.975, 1.9749015600007991321},
      {160, 0.995, 2.6069058173248827395},
      {170, 0.9, 1.2865512826250566696},
      {170, 0.975, 1.9740167076309705149},
      {170, 0.995, 2.6050583592486162563},
      {180, 0.9, 1.2862724787115216995},
      {180, 0.975, 1.9732308230715458052},
      {180, 0.995, 2.6034182285998787133},
      {190, 0.9, 1.286023126722326354},
      {190, 0.975, 1.9725281820013183143},
      {190, 0.995, 2.6019523799567164837},
      {199, 0.9, 1.2858202092594090125},
      {199, 0.975, 1.9719565442517538344},
      {199, 0.995, 2.6007602160585161949},
      {200, 0.9, 1.2857987939948010746},
      {200, 0.975, 1.9718962236339093822},
      {200, 0.995, 2.6006344361915579582},
      {201, 0.9, 1.2857775925323174236},
      {201, 0.975, 1.9718365067798592651},
      {201, 0.995, 2.6005099190831937567},
      {202, 0.9, 1.2857566016860903856},
      {202, 0.975, 1.9717773846699895115},
      {202, 0.995, 2.6003866458126822264},
      {210, 0.9, 1.2855958948870041688},
      {210, 0.975, 1.9713247932433312085},
      {210, 0.995, 2.5994430872684088087},
      {220, 0.9, 1.2854114976851920299},
      {220, 0.975, 1.9708055923849029353},
      {220, 0.995, 2.5983609292715489439},
      {230, 0.9, 1.2852431820302175149},
      {230, 0.975, 1.9703317732750766106},
      {230, 0.995, 2.59737360864563422},
      {240, 0.9, 1.285088932087013726},
      {240, 0.975, 1.9698976350766921219},
      {240, 0.995, 2.5964691819668144937},
      {250, 0.9, 1.2849470554222557651},
      {250, 0.975, 1.9694983934211535865},
      {250, 0.995, 2.5956376304661805781},
      {1000, 0.9, 1.2823987214609244373},
      {1000, 0.975, 1.962339080826408485},
      {1000, 0.995, 2.5807546980659510793},
      {100000, 0.9, 1.2815600314493610141},
      {100000, 0.975, 1.9599877075346096386},
      {100000, 0.995, 2.5758784699083753035},
  };
  for (const Ref& r : refs) {
    CAPTURE(r.dof, r.p);
    CHECK(std::abs(student_t_quantile(r.p, r.dof) - r.t) <= 1e-10 * r.t);
  }
}

TEST_CASE("the exact and the expansion branches of the t quantile agree around 200 dof", "[stats][t]") {
  // A dof that is not a whole number takes the expansion; 1e-9 off moves t by far less than 1e-12.
  for (double dof : {190.0, 199.0, 200.0}) {
    for (double p : {0.9, 0.975, 0.995}) {
      CAPTURE(dof, p);
      CHECK(std::abs(student_t_quantile(p, dof) - student_t_quantile(p, dof + 1e-9)) < 1e-8);
    }
  }
}

// ---------------------------------------------------------------------------------------
// The confidence interval of the median

namespace {

// Row n of Pascal's triangle halved at every step, from row n - 1: P(B = k) for
// B ~ Binomial(n, 1/2), an independent computation of what median_interval_rank relies on.
std::vector<double> next_binomial_half_row(const std::vector<double>& row) {
  std::vector<double> next(row.size() + 1, 0.0);
  for (std::size_t k = 0; k < next.size(); ++k)
    next[k] = 0.5 * ((k > 0 ? row[k - 1] : 0.0) + (k < row.size() ? row[k] : 0.0));
  return next;
}

// The coverage of [x_(l), x_(n+1-l)]: P(l <= B <= n - l).
double coverage(const std::vector<double>& pmf, std::int64_t l) {
  double c = 0.0;
  for (std::int64_t k = l; k <= static_cast<std::int64_t>(pmf.size()) - 1 - l; ++k) c += pmf[static_cast<std::size_t>(k)];
  return c;
}

}  // namespace

TEST_CASE("the median interval's ranks cover the median with at least 95% and are the narrowest", "[stats][median]") {
  for (int n = 1; n < 6; ++n) {
    CAPTURE(n);
    CHECK(median_interval_rank(n) == 0);
    QuantileSketch s;
    for (int i = 0; i < n; ++i) s.add(i);
    const Interval ci = median_confidence95(s);
    CHECK(std::isnan(ci.lo));
    CHECK(std::isnan(ci.hi));
  }
  std::vector<double> pmf{1.0};  // n = 0
  for (int n = 1; n <= 600; ++n) {
    pmf = next_binomial_half_row(pmf);
    if (n < 6) continue;
    CAPTURE(n);
    const std::int64_t l = median_interval_rank(n);
    REQUIRE(l >= 1);
    CHECK(coverage(pmf, l) >= 0.95);
    CHECK(coverage(pmf, l + 1) < 0.95);  // one rank further in would miss
    double cdf = 0.0;
    for (std::int64_t k = 0; k < l; ++k) cdf += pmf[static_cast<std::size_t>(k)];
    CHECK(binomial_half_cdf(n, l - 1) == Approx(cdf).epsilon(1e-10));
  }
  // Large n: the rank follows the normal approximation n/2 - 1.96 sqrt(n)/2 within a rank or
  // two, and its coverage (by the function itself) brackets 0.95.
  for (std::int64_t n : {10000LL, 123457LL, 10000000LL}) {
    CAPTURE(n);
    const std::int64_t l = median_interval_rank(n);
    const double normal = 0.5 * static_cast<double>(n) - 0.5 * 1.959963984540054 * std::sqrt(static_cast<double>(n));
    CHECK(std::abs(static_cast<double>(l) - normal) < 2.0);
    CHECK(2.0 * binomial_half_cdf(n, l - 1) <= 0.05);
    CHECK(2.0 * binomial_half_cdf(n, l) > 0.05);
  }
}

TEST_CASE("the median interval of ten values by hand", "[stats][median]") {
  // n = 10: P(B <= 1) = 11/1024, P(B <= 2) = 56/1024, so l = 2 (2 * 11/1024 = 0.0215 <= 0.05,
  // 2 * 56/1024 = 0.109 > 0.05): [x_(2), x_(9)], coverage 1 - 22/1024 = 0.9785.
  CHECK(binomial_half_cdf(10, 1) == Approx(11.0 / 1024.0).epsilon(1e-14));
  CHECK(binomial_half_cdf(10, 2) == Approx(56.0 / 1024.0).epsilon(1e-14));
  CHECK(median_interval_rank(10) == 2);
  QuantileSketch s;
  for (double v : {7.5, -1.0, 3.0, 9.0, 2.0, 4.0, 8.0, 5.0, 0.5, 6.0}) s.add(v);
  const Interval ci = median_confidence95(s);
  CHECK(ci.lo == 0.5);  // sorted: -1, 0.5, 2, 3, 4, 5, 6, 7.5, 8, 9
  CHECK(ci.hi == 8.0);
  // n = 6 is the smallest with an interval: [min, max], coverage 1 - 2/64.
  QuantileSketch six;
  for (double v : {3.0, 1.0, 2.0, 6.0, 5.0, 4.0}) six.add(v);
  CHECK(median_confidence95(six).lo == 1.0);
  CHECK(median_confidence95(six).hi == 6.0);
  CHECK(six.order_statistic(2) == 3.0);
  CHECK_THROWS_AS(six.order_statistic(6), std::invalid_argument);
  CHECK_THROWS_AS(six.order_statistic(-1), std::invalid_argument);
}

TEST_CASE("the binned median interval is within the relative accuracy of the exact one", "[stats][median]") {
  NormalSampler z(17);
  std::vector<double> x;
  QuantileSketch s;
  for (int i = 0; i < 20000; ++i) {
    x.push_back(std::exp(7.0 + 0.5 * z()));
    s.add(x.back());
  }
  REQUIRE_FALSE(s.exact());
  std::sort(x.begin(), x.end());
  const std::int64_t l = median_interval_rank(20000);
  const Interval ci = median_confidence95(s);
  CHECK(std::abs(ci.lo - x[static_cast<std::size_t>(l - 1)]) <= QuantileSketch::kRelativeAccuracy * x[static_cast<std::size_t>(l - 1)]);
  CHECK(std::abs(ci.hi - x[static_cast<std::size_t>(20000 - l)]) <=
        QuantileSketch::kRelativeAccuracy * x[static_cast<std::size_t>(20000 - l)]);
  CHECK(ci.lo < s.quantile(0.5));
  CHECK(s.quantile(0.5) < ci.hi);
}
