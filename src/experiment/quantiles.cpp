#include "experiment/quantiles.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "error.hpp"

namespace uampc {

namespace {

// The bins' own relative accuracy: a millionth below the promised one, which leaves room
// for the few-ulp rounding of log and exp (at most ~1e-13 relative over the double range).
constexpr double kBinAlpha = QuantileSketch::kRelativeAccuracy * (1.0 - 1e-6);
// log g = log((1 + a) / (1 - a)) = 2 atanh(a); the series is exact to double for a = 1e-3
// and, unlike std::log, usable in a constant expression.
constexpr double kLogGamma =
    2.0 * (kBinAlpha + kBinAlpha * kBinAlpha * kBinAlpha / 3.0 +
           kBinAlpha * kBinAlpha * kBinAlpha * kBinAlpha * kBinAlpha / 5.0);
// 2 g^i / (g + 1) = (1 - a) g^i.
constexpr double kBinFactor = 1.0 - kBinAlpha;

constexpr std::string_view kMagic = "qsketch1";

// numpy's _lerp: the form that is exact at t = 0 and t = 1 and monotone in t.
double lerp(double a, double b, double t) {
  const double diff = b - a;
  if (!std::isfinite(diff)) return a * (1.0 - t) + b * t;  // opposite signs near DBL_MAX
  return t >= 0.5 ? b - diff * (1.0 - t) : a + diff * t;
}

// Splits the serialized line into tokens and hands them out with the context for errors.
class Tokens {
 public:
  explicit Tokens(std::string_view text) {
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && is_space(text[i])) ++i;
      const std::size_t start = i;
      while (i < text.size() && !is_space(text[i])) ++i;
      if (i > start) tokens_.push_back(text.substr(start, i - start));
    }
  }
  std::string_view next(std::string_view what) {
    if (pos_ >= tokens_.size())
      throw usage_error("quantile sketch: the text ends early, expected {}", what);
    return tokens_[pos_++];
  }
  void expect(std::string_view word) {
    const std::string_view t = next(fmt::format("'{}'", word));
    if (t != word) throw usage_error("quantile sketch: expected '{}', got '{}'", word, shorten(t));
  }
  void expect_end() const {
    if (pos_ < tokens_.size())
      throw usage_error("quantile sketch: unexpected text after the end: '{}'",
                        shorten(tokens_[pos_]));
  }
  static std::string shorten(std::string_view t) {
    return t.size() <= 40 ? std::string(t) : std::string(t.substr(0, 40)) + "...";
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
  std::vector<std::string_view> tokens_;
  std::size_t pos_ = 0;
};

template <typename Int>
bool parse_int(std::string_view s, Int& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

std::int64_t parse_count(std::string_view s, std::string_view what) {
  std::int64_t n = 0;
  if (!parse_int(s, n) || n < 0)
    throw usage_error("quantile sketch: {} '{}' is not a non-negative integer", what,
                      Tokens::shorten(s));
  return n;
}

// The inverse of fmt's "{:a}": [-]0x<hex digits>[.<hex digits>]p<exponent>.
bool parse_hex_double(std::string_view s, double& out) {
  const bool negative = !s.empty() && s.front() == '-';
  if (negative) s.remove_prefix(1);
  if (s.size() < 3 || s.substr(0, 2) != "0x" || s[2] == '-' || s[2] == '+') return false;
  s.remove_prefix(2);
  const auto [end, ec] =
      std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::hex);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(out)) return false;
  if (negative) out = -out;
  return true;
}

}  // namespace

int QuantileSketch::bin_index(double magnitude) {
  return static_cast<int>(std::ceil(std::log(magnitude) / kLogGamma));
}

double QuantileSketch::bin_value(int index) {
  // Bins near DBL_MAX report DBL_MAX rather than overflowing: still within a of the values.
  return std::min(std::exp(index * kLogGamma) * kBinFactor, std::numeric_limits<double>::max());
}

void QuantileSketch::fold(double x) {
  if (std::abs(x) < kZeroFloor)
    ++zero_;
  else
    ++(x > 0 ? pos_ : neg_)[bin_index(std::abs(x))];
}

void QuantileSketch::to_bins() {
  for (double v : values_) fold(v);
  values_.clear();
  values_.shrink_to_fit();
}

void QuantileSketch::add(double x) {
  if (!std::isfinite(x))
    throw std::invalid_argument(fmt::format("QuantileSketch::add: non-finite value {}", x));
  x += 0.0;  // -0 -> +0: the two compare equal, so their order in the list would be arbitrary
  ++count_;
  if (count_ <= kExactLimit) {
    values_.insert(std::upper_bound(values_.begin(), values_.end(), x), x);
    return;
  }
  if (count_ == kExactLimit + 1) to_bins();
  fold(x);
}

void QuantileSketch::merge(const QuantileSketch& other) {
  if (&other == this) {
    const QuantileSketch copy = other;
    merge(copy);
    return;
  }
  if (other.count_ == 0) return;
  const std::int64_t total = count_ + other.count_;
  if (total <= kExactLimit) {  // both exact
    std::vector<double> merged;
    merged.reserve(static_cast<std::size_t>(total));
    std::merge(values_.begin(), values_.end(), other.values_.begin(), other.values_.end(),
               std::back_inserter(merged));
    values_ = std::move(merged);
    count_ = total;
    return;
  }
  // Past the limit by the total alone, whatever the two counts were.
  if (exact()) to_bins();
  if (other.exact()) {
    for (double v : other.values_) fold(v);
  } else {
    for (const auto& [i, c] : other.pos_) pos_[i] += c;
    for (const auto& [i, c] : other.neg_) neg_[i] += c;
    zero_ += other.zero_;
  }
  count_ = total;
}

double QuantileSketch::quantile(double p) const {
  if (!(p >= 0.0 && p <= 1.0))
    throw std::invalid_argument(
        fmt::format("QuantileSketch::quantile: p = {} is not in [0, 1]", p));
  if (count_ == 0) return std::numeric_limits<double>::quiet_NaN();
  const double h = p * static_cast<double>(count_ - 1);
  if (exact()) {
    const double lo = std::floor(h);
    const auto k = static_cast<std::size_t>(lo);
    const std::size_t k1 = std::min(k + 1, values_.size() - 1);
    return lerp(values_[k], values_[k1], h - lo);
  }
  const auto rank = static_cast<std::int64_t>(std::floor(h + 0.5));
  return order_statistic(std::min(rank, count_ - 1));
}

double QuantileSketch::order_statistic(std::int64_t rank) const {
  if (rank < 0 || rank >= count_)
    throw std::invalid_argument(fmt::format(
        "QuantileSketch::order_statistic: rank {} is not in [0, {})", rank, count_));
  if (exact()) return values_[static_cast<std::size_t>(rank)];
  std::int64_t r = rank;
  // Ascending order: negative bins by decreasing |x|, the zeros, positive bins.
  for (auto it = neg_.rbegin(); it != neg_.rend(); ++it) {
    if (r < it->second) return -bin_value(it->first);
    r -= it->second;
  }
  if (r < zero_) return 0.0;
  r -= zero_;
  for (const auto& [i, c] : pos_) {
    if (r < c) return bin_value(i);
    r -= c;
  }
  return bin_value(pos_.rbegin()->first);  // unreachable while the counts add up
}

std::string QuantileSketch::serialize() const {
  // The accuracy and the limit travel with the data: shards of a build with other bins
  // must not be merged silently.
  std::string out = fmt::format("{} a={:a} limit={}", kMagic, kRelativeAccuracy, kExactLimit);
  if (exact()) {
    fmt::format_to(std::back_inserter(out), " exact {}", count_);
    for (double v : values_) fmt::format_to(std::back_inserter(out), " {:a}", v);
    return out;
  }
  fmt::format_to(std::back_inserter(out), " binned {} zero {}", count_, zero_);
  for (const auto* bins : {&neg_, &pos_}) {
    fmt::format_to(std::back_inserter(out), " {} {}", bins == &neg_ ? "neg" : "pos", bins->size());
    for (const auto& [i, c] : *bins) fmt::format_to(std::back_inserter(out), " {}:{}", i, c);
  }
  return out;
}

QuantileSketch QuantileSketch::parse(std::string_view text) {
  Tokens t(text);
  const std::string_view magic = t.next(fmt::format("'{}'", kMagic));
  if (magic != kMagic)
    throw usage_error("quantile sketch: expected text starting with '{}', got '{}'", kMagic,
                      Tokens::shorten(magic));
  const std::string expected_a = fmt::format("a={:a}", kRelativeAccuracy);
  const std::string expected_limit = fmt::format("limit={}", kExactLimit);
  const std::string_view a = t.next(fmt::format("'{}'", expected_a));
  const std::string_view limit = t.next(fmt::format("'{}'", expected_limit));
  if (a != expected_a || limit != expected_limit)
    throw usage_error(
        "quantile sketch: written with '{} {}', this build reads only '{} {}' (relative "
        "accuracy {}, exact limit {})",
        Tokens::shorten(a), Tokens::shorten(limit), expected_a, expected_limit, kRelativeAccuracy,
        kExactLimit);

  QuantileSketch s;
  const std::string_view mode = t.next("'exact' or 'binned'");
  if (mode == "exact") {
    s.count_ = parse_count(t.next("the count"), "count");
    if (s.count_ > kExactLimit)
      throw usage_error("quantile sketch: exact mode holds at most {} values, got a count of {}",
                        kExactLimit, s.count_);
    s.values_.reserve(static_cast<std::size_t>(s.count_));
    for (std::int64_t k = 0; k < s.count_; ++k) {
      const std::string_view tok = t.next(fmt::format("value {} of {}", k + 1, s.count_));
      double v = 0.0;
      if (!parse_hex_double(tok, v))
        throw usage_error(
            "quantile sketch: value {} '{}' is not a finite hexadecimal double such as 0x1.8p+3",
            k + 1, Tokens::shorten(tok));
      v += 0.0;
      if (!s.values_.empty() && v < s.values_.back())
        throw usage_error(
            "quantile sketch: value {} '{}' is below the one before: the values "
            "must be in ascending order",
            k + 1, Tokens::shorten(tok));
      s.values_.push_back(v);
    }
  } else if (mode == "binned") {
    s.count_ = parse_count(t.next("the count"), "count");
    if (s.count_ <= kExactLimit)
      throw usage_error("quantile sketch: binned mode needs a count above {}, got {}", kExactLimit,
                        s.count_);
    t.expect("zero");
    s.zero_ = parse_count(t.next("the zero count"), "zero count");
    std::int64_t sum = s.zero_;
    const int lowest = bin_index(kZeroFloor),
              highest = bin_index(std::numeric_limits<double>::max());
    for (const auto& [name, bins] : {std::pair{"neg", &s.neg_}, std::pair{"pos", &s.pos_}}) {
      t.expect(name);
      const std::int64_t nbins = parse_count(t.next(fmt::format("the number of {} bins", name)),
                                             fmt::format("number of {} bins", name));
      for (std::int64_t k = 0; k < nbins; ++k) {
        const std::string_view tok = t.next(fmt::format("{} bin {} of {}", name, k + 1, nbins));
        const std::size_t colon = tok.find(':');
        int index = 0;
        std::int64_t c = 0;
        if (colon == std::string_view::npos || !parse_int(tok.substr(0, colon), index) ||
            !parse_int(tok.substr(colon + 1), c) || index < lowest || index > highest || c <= 0)
          throw usage_error(
              "quantile sketch: {} bin '{}' is not index:count with an index in [{}, {}] and a "
              "positive count",
              name, Tokens::shorten(tok), lowest, highest);
        if (!bins->empty() && index <= bins->rbegin()->first)
          throw usage_error("quantile sketch: {} bin '{}': the indexes must be strictly ascending",
                            name, Tokens::shorten(tok));
        if (c > std::numeric_limits<std::int64_t>::max() - sum)
          throw usage_error("quantile sketch: the bin counts overflow at {} bin '{}'", name,
                            Tokens::shorten(tok));
        sum += c;
        bins->emplace_hint(bins->end(), index, c);
      }
    }
    if (sum != s.count_)
      throw usage_error("quantile sketch: the bins hold {} values but the count says {}", sum,
                        s.count_);
  } else {
    throw usage_error("quantile sketch: mode '{}' is neither 'exact' nor 'binned'",
                      Tokens::shorten(mode));
  }
  t.expect_end();
  return s;
}

double binomial_half_cdf(std::int64_t n, std::int64_t k) {
  if (k < 0) return 0.0;
  if (k >= n) return 1.0;
  const double nd = static_cast<double>(n), kd = static_cast<double>(k);
  // pmf(k) = C(n, k) / 2^n, then pmf(i - 1) = pmf(i) i / (n - i + 1) down to i = 0. Past
  // the mode the terms shrink at least geometrically, so the sum stops once they no longer
  // change it.
  double term = std::exp(std::lgamma(nd + 1.0) - std::lgamma(kd + 1.0) - std::lgamma(nd - kd + 1.0) -
                         nd * std::numbers::ln2);
  double sum = 0.0;
  for (std::int64_t i = k; i >= 0; --i) {
    sum += term;
    if (term < 1e-18 * sum && 2 * i < n) break;
    term *= static_cast<double>(i) / static_cast<double>(n - i + 1);
  }
  return std::min(sum, 1.0);
}

std::int64_t median_interval_rank(std::int64_t n) {
  if (n < 6) return 0;
  auto covers = [n](std::int64_t l) { return 2.0 * binomial_half_cdf(n, l - 1) <= 0.05; };
  // Start at the normal approximation n/2 - 1.96 sqrt(n)/2 and walk to the exact rank.
  const double nd = static_cast<double>(n);
  std::int64_t l = std::max<std::int64_t>(1, static_cast<std::int64_t>(0.5 * nd - 0.98 * std::sqrt(nd)));
  while (l > 1 && !covers(l)) --l;
  while (covers(l + 1)) ++l;
  return l;
}

Interval median_confidence95(const QuantileSketch& s) {
  const std::int64_t n = s.count(), l = median_interval_rank(n);
  if (l == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  return {s.order_statistic(l - 1), s.order_statistic(n - l)};
}

}  // namespace uampc
