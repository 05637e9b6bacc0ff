// Strict whole-string number parsing, shared by every reader of numbers (config files,
// CSV files, shard results, command-line values). A string is a number only if all of
// it is: no surrounding spaces, no trailing characters, at most one sign.
#pragma once

#include <charconv>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace uampc {

enum class RealSyntax {
  decimal,         // 1, -2.5, +1e-3, and the infinities and NaN
  decimal_or_hex,  // also C99 hexadecimal floats "-0x1.8p+1", as fmt's {:a} writes them
};

// A real number: an optional sign ('+' or '-'), then decimal or scientific notation.
// Also accepted: inf, infinity, nan (any case, as from_chars does) and YAML's spellings
// .inf, .Inf, .INF (signed or not) and .nan, .NaN, .NAN. Out of range is not an error:
// overflow gives +-infinity (so a caller that wants finite values rejects it as such)
// and underflow gives 0 or a subnormal.
std::optional<double> parse_real(std::string_view s, RealSyntax syntax = RealSyntax::decimal);

// Whether a finite value parsed from `s` lost its magnitude: it is 0 or subnormal while
// `s` writes a nonzero number (1e-400 gives 0, 4.9e-324 a subnormal). The config files and
// the command line refuse such literals rather than run with a value nobody wrote.
bool underflows(std::string_view s, double v);

// A positive bound b written with 6 significant digits, rounded toward zero: the value a
// message names as the largest admissible one must itself be admissible (b itself when b
// is not finite or not positive, as fmt writes it).
std::string bound_text(double b);
// The magnitudes a nonzero real may have there, for the messages that refuse one.
inline constexpr std::string_view kRealMagnitudes =
    "a nonzero number must have a magnitude between 2.2250738585072014e-308 and "
    "1.7976931348623157e308";

// A decimal integer with an optional sign ('-' only for a signed type), within the range
// of Int; nothing else (no spaces, no "0x", no exponent).
template <class Int>
std::optional<Int> parse_integer(std::string_view s) {
  static_assert(std::is_integral_v<Int> && !std::is_same_v<Int, bool>);
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s.front() == '-') return std::nullopt;  // "+-1"
  }
  if (s.empty()) return std::nullopt;
  Int v{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

}  // namespace uampc
