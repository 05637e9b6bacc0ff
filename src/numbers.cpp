#include "numbers.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include <fmt/format.h>

namespace uampc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool is_digit(char c, bool hex) {
  return (c >= '0' && c <= '9') || (hex && ((c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F')));
}

// The unsigned body of a number (no sign left), all of it, or nothing.
std::optional<double> parse_body(std::string_view body, std::chars_format format) {
  const bool hex = format == std::chars_format::hex;
  // from_chars would take a sign of its own; the caller has consumed the only one allowed.
  if (body.empty() || body.front() == '-' || body.front() == '+') return std::nullopt;
  if (hex && !(is_digit(body.front(), true) || body.front() == '.')) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(body.data(), body.data() + body.size(), v, format);
  if (end != body.data() + body.size()) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports the range without a value; strtod rounds as we want it:
    // overflow to infinity, underflow to 0 or a subnormal.
    const std::string text = hex ? "0x" + std::string(body) : std::string(body);
    return std::strtod(text.c_str(), nullptr);
  }
  if (ec != std::errc()) return std::nullopt;
  return v;
}

}  // namespace

std::optional<double> parse_real(std::string_view s, RealSyntax syntax) {
  if (s.empty()) return std::nullopt;
  const bool neg = s.front() == '-';
  const std::string_view body = (neg || s.front() == '+') ? s.substr(1) : s;
  if (body == ".inf" || body == ".Inf" || body == ".INF") return neg ? -kInf : kInf;
  if (s == ".nan" || s == ".NaN" || s == ".NAN") return std::numeric_limits<double>::quiet_NaN();
  std::optional<double> v;
  if (syntax == RealSyntax::decimal_or_hex && body.size() > 2 && body[0] == '0' &&
      (body[1] == 'x' || body[1] == 'X')) {
    v = parse_body(body.substr(2), std::chars_format::hex);
  } else {
    v = parse_body(body, std::chars_format::general);
  }
  if (v && neg) *v = -*v;
  return v;
}

bool underflows(std::string_view s, double v) {
  if (v != 0.0 && std::fpclassify(v) != FP_SUBNORMAL) return false;
  // Written as zero: every digit of the significand (before any exponent) is 0.
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  const bool hex = s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
  if (hex) s.remove_prefix(2);
  for (const char c : s) {
    if (hex ? (c == 'p' || c == 'P') : (c == 'e' || c == 'E')) break;
    if (c != '0' && c != '.') return true;
  }
  return false;
}

std::string bound_text(double b) {
  std::string s = fmt::format("{:.6g}", b);
  if (!std::isfinite(b) || !(b > 0.0)) return s;
  double v = std::strtod(s.c_str(), nullptr);
  const double unit = std::pow(10.0, std::floor(std::log10(b)) - 5);  // one in the sixth digit
  while (v > b) {
    v -= unit;
    s = fmt::format("{:.6g}", v);
    v = std::strtod(s.c_str(), nullptr);
  }
  return s;
}

}  // namespace uampc
