// Sine, cosine and atan2 of small batches, for the kinematics hot path.
//
// libm's functions are one call per value, cannot be inlined or vectorised, and
// dominated an FK + Jacobian call. These work on two lanes at a time (GCC vector
// extensions: SSE2 on x86-64, NEON on arm64) without branches, using IEEE double
// operations only, so they give the same bits on every machine of an architecture
// (libm picks an FMA or an SSE2 variant by CPU). The build must not contract a * b + c
// into an FMA here; it does not unless -march enables FMA.
//
// Accuracy, checked against long double in tests/test_trig.cpp:
//   sin, cos: within 2 ulp for |x| <= kFastTrigLimit, also next to multiples of pi/2;
//             larger and non-finite angles go to libm.
//   atan2:    within 2.5 ulp for finite arguments; non-finite ones go to libm.
// The constants are printed by scripts/trig_coefficients.py.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace uampc {

inline constexpr double kFastTrigLimit = 1.0e5;

namespace trig_detail {

using V2 = double __attribute__((vector_size(16)));
using M2 = std::int64_t __attribute__((vector_size(16)));  // lane masks: 0 or -1

inline V2 splat(double v) { return V2{v, v}; }
// Built from two scalars, not loaded as one packet: the values were often just
// written one by one, and a packet load of them would stall on store forwarding.
inline V2 load2(const double* p) { return V2{p[0], p[1]}; }
inline void store2(double* p, V2 v) { std::memcpy(p, &v, sizeof v); }
inline M2 bits(V2 v) { return (M2)v; }  // vector casts reinterpret the bits
inline V2 from_bits(M2 m) { return (V2)m; }
// mask ? a : b, lane by lane, on the bits.
inline V2 select(M2 mask, V2 a, V2 b) { return from_bits((bits(a) & mask) | (bits(b) & ~mask)); }

inline constexpr std::int64_t kSignBit = INT64_MIN;

// pi/2 = kPio2Hi + kPio2Mid + kPio2Lo; the first two have 33 significant bits, so
// k * kPio2Hi and k * kPio2Mid are exact for |k| < 2^20.
inline constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
inline constexpr double kPio2Hi = 0x1.921fb544p+0;
inline constexpr double kPio2Mid = 0x1.0b4611a6p-34;
inline constexpr double kPio2Lo = 0x1.3198a2e037073p-69;
// pi/2 and 3 pi/4 rounded to double, and the rests.
inline constexpr double kPio2 = 0x1.921fb54442d18p+0;
inline constexpr double kPio2Rest = 0x1.1a62633145c07p-54;
inline constexpr double k3Pio4 = 0x1.2d97c7f3321d2p+1;
inline constexpr double k3Pio4Rest = 0x1.a79394c9e8a0ap-54;
// Adding and subtracting 1.5 * 2^52 rounds a double of magnitude < 2^51 to an integer
// (round to nearest, as the FPU is set), without a libm call.
inline constexpr double kRoundShift = 0x1.8p52;

// Taylor coefficients (-1)^n / (2n+1)! and (-1)^n / (2n)!, n = 1..8, rounded to double.
// On |r| <= pi/4 the first omitted terms are below 1e-19 and 3e-18.
inline constexpr double kSin[8] = {
    -0x1.5555555555555p-3, 0x1.1111111111111p-7, -0x1.a01a01a01a01ap-13, 0x1.71de3a556c734p-19,
    -0x1.ae64567f544e4p-26, 0x1.6124613a86d09p-33, -0x1.ae7f3e733b81fp-41, 0x1.952c77030ad4ap-49};
inline constexpr double kCos[8] = {
    -0x1.0p-1, 0x1.5555555555555p-5, -0x1.6c16c16c16c17p-10, 0x1.a01a01a01a01ap-16,
    -0x1.27e4fb7789f5cp-22, 0x1.1eed8eff8d898p-29, -0x1.93974a8c07c9dp-37, 0x1.ae7f3e733b81fp-45};

// atan(u) = u + u w p(w), w = u^2, for |u| <= tan(pi/8): p is the degree-10 Chebyshev
// fit of (atan(sqrt w) - sqrt w) / w^1.5 on [0, tan(pi/8)^2], lowest degree first;
// relative error 7e-18 with the coefficients rounded.
inline constexpr double kTanPi8 = 0x1.a827999fcef32p-2;
inline constexpr double kAtan[11] = {
    -0x1.5555555555555p-2, 0x1.999999999934cp-3, -0x1.2492492436201p-3, 0x1.c71c71853d7fap-4,
    -0x1.745d0b28a7e37p-4, 0x1.3b1263064f6b9p-4, -0x1.10fa77b1a6d57p-4, 0x1.dfe6497e96323p-5,
    -0x1.a0999c632b6edp-5, 0x1.4162c02b1dda3p-5, -0x1.3a31b1c0fd3b7p-6};

// p(w) = c[0] + c[1] w + ... by Estrin's scheme: halves evaluated side by side and
// joined by w^(2^k), so the dependent chain is log2(N) steps instead of Horner's N.
// Unrolled at compile time. On these arguments the terms fall off quickly and the
// rounding is within a few tenths of an ulp of Horner's.
template <int Lo, int Len, int N>
[[gnu::always_inline]] inline V2 estrin_part(const double (&c)[N], const V2* w_pow) {
  if constexpr (Len == 1) {
    return splat(c[Lo]);
  } else {
    constexpr int half = std::bit_floor(static_cast<unsigned>(Len - 1));  // largest 2^k < Len
    constexpr int level = std::countr_zero(static_cast<unsigned>(half));
    return estrin_part<Lo, half>(c, w_pow) + w_pow[level] * estrin_part<Lo + half, Len - half>(c, w_pow);
  }
}
template <int N>
[[gnu::always_inline]] inline V2 estrin(const double (&c)[N], V2 w) {
  V2 w_pow[4] = {w, w * w, {}, {}};  // w, w^2, w^4, w^8
  w_pow[2] = w_pow[1] * w_pow[1];
  w_pow[3] = w_pow[2] * w_pow[2];
  static_assert(N <= 16, "w_pow covers up to w^8");
  return estrin_part<0, N>(c, w_pow);
}

// sin and cos of two angles with |x| <= kFastTrigLimit.
[[gnu::always_inline]] inline void sincos2(V2 x, V2& s, V2& c) {
  const V2 k = (x * kTwoOverPi + kRoundShift) - kRoundShift;  // nearest multiple of pi/2
  // r = x - k pi/2 to half an ulp: a = x - k kPio2Hi and b = k kPio2Mid are exact, the
  // rounding error of a - b is recovered exactly (Knuth's two-sum), and the last part
  // joins it before the one rounding that is left. Rounding a - b and then subtracting
  // k kPio2Lo would cost up to 1 ulp of r once k kPio2Lo is near ulp(r) (|x| > 1e3);
  // summing the two small parts first would cost up to 40 ulp next to multiples of pi/2.
  const V2 a = x - k * kPio2Hi, b = -(k * kPio2Mid);
  const V2 ab = a + b;
  const V2 a_part = ab - b, b_part = ab - a_part;
  const V2 ab_error = (a - a_part) + (b - b_part);
  const V2 r = ab + (ab_error - k * kPio2Lo);  // |r| <= pi/4
  const V2 r2 = r * r;
  const V2 sr = r + (r * r2) * estrin(kSin, r2);
  const V2 cr = 1.0 + r2 * estrin(kCos, r2);
  // x = r + m pi/2 with m = k mod 4 in {-2, ..., 2}; (cos, sin)(m pi/2) in {0, +-1} are
  // polynomials in m, exact at these integers. Then the angle-sum formulas are exact
  // too: each product is by 0 or +-1, each sum adds a zero.
  const V2 m = k - 4.0 * ((0.25 * k + kRoundShift) - kRoundShift);
  const V2 t = m * m;
  const V2 cm = (1.0 - t) + t * (t - 1.0) / 6.0;
  const V2 sm = m * (4.0 - t) / 3.0;
  s = sr * cm + cr * sm;
  c = cr * cm - sr * sm;
}

// atan2 of two finite (y, x) pairs.
[[gnu::always_inline]] inline V2 atan2_2(V2 y, V2 x) {
  const M2 sign = M2{kSignBit, kSignBit};
  const V2 ax = from_bits(bits(x) & ~sign), ay = from_bits(bits(y) & ~sign);
  const M2 swap = ay > ax;  // reduce to t = min / max in [0, 1]
  const V2 lo = select(swap, ax, ay), hi = select(swap, ay, ax);
  // Above tan(pi/8), atan t = pi/4 + atan((t - 1) / (t + 1)), the quotient formed from lo
  // and hi: lo - hi is exact there (lo >= hi / 2), so only the sum and the quotient round.
  const M2 big = lo > kTanPi8 * hi;
  const V2 u = select(big, (lo - hi) / (lo + hi), lo / select(hi == 0.0, splat(1.0), hi));
  const V2 w = u * u;
  const V2 au = u + u * (w * estrin(kAtan, w));  // atan u
  // x < 0, or x = -0 with y = +-0 (atan2(+-0, -0) = +-pi): the angle from the -x axis.
  const M2 flip = (x < 0.0) | ((bits(x) < 0) & ~swap);
  // The three reflections (big: pi/4 + .; swap: pi/2 - .; flip: pi - .) fold into
  // n pi/4 +- atan u, n in 0..4, with n and the sign found beside the polynomial and
  // n pi/4 held as two doubles: one rounding at the end instead of three.
  const V2 n0 = select(big, splat(1.0), splat(0.0));
  const V2 n1 = select(swap, 2.0 - n0, n0);
  const V2 n = select(flip, 4.0 - n1, n1);
  const M2 three = n == 3.0;  // 3 pi/4 is the one multiple not exact from pi/4
  const V2 base_hi = select(three, splat(k3Pio4), n * (0.5 * kPio2));
  const V2 base_lo = select(three, splat(k3Pio4Rest), n * (0.5 * kPio2Rest));
  const V2 signed_au = from_bits(bits(au) ^ ((swap ^ flip) & sign));
  const V2 a = (base_lo + signed_au) + base_hi;  // in [0, pi]
  return from_bits(bits(a) | (bits(y) & sign));  // the sign of y
}

}  // namespace trig_detail

// s[i] = sin(x[i]), c[i] = cos(x[i]) for i < N, N even.
template <int N>
[[gnu::always_inline]] inline void sincos_batch(const double* x, double* s, double* c) {
  static_assert(N % 2 == 0, "sincos_batch works on pairs");
  using namespace trig_detail;
  const M2 sign = M2{kSignBit, kSignBit};
  M2 all_near = M2{-1, -1};
  for (int i = 0; i < N; i += 2) {
    const V2 xi = load2(x + i);
    const M2 near = from_bits(bits(xi) & ~sign) <= kFastTrigLimit;  // false for NaN too
    all_near &= near;
    V2 sv, cv;
    sincos2(from_bits(bits(xi) & near), sv, cv);  // far lanes: sin, cos of 0, replaced below
    store2(s + i, sv);
    store2(c + i, cv);
  }
  const bool far = (all_near[0] & all_near[1]) == 0;
  if (far) [[unlikely]] {
    for (int i = 0; i < N; ++i) {
      if (!(std::abs(x[i]) <= kFastTrigLimit)) {
        s[i] = std::sin(x[i]);
        c[i] = std::cos(x[i]);
      }
    }
  }
}

// a[i] = atan2(y[i], x[i]) for i < N, N even.
template <int N>
[[gnu::always_inline]] inline void atan2_batch(const double* y, const double* x, double* a) {
  static_assert(N % 2 == 0, "atan2_batch works on pairs");
  using namespace trig_detail;
  for (int i = 0; i < N; i += 2) store2(a + i, atan2_2(load2(y + i), load2(x + i)));
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(y[i]) || !std::isfinite(x[i])) [[unlikely]] a[i] = std::atan2(y[i], x[i]);
  }
}

}  // namespace uampc
