#pragma once
// Interval arithmetic with outward rounding for the Lyapunov certificate
// (docs/verification.md, "Soundness").
//
// Every operation computes its result in the default round-to-nearest mode and
// then moves the lower bound one floating-point number down and the upper one
// one up (nextDown/nextUp below, exact bit steps). IEEE 754 +, -, *, / and sqrt
// are correctly rounded, so the exact result lies within half an ulp of the
// computed one and hence inside the widened bounds. No rounding-mode switch is
// needed, so the compiler's assumption of round-to-nearest (GCC without
// -frounding-math) cannot break it; the sources are built with
// -ffp-contract=off so that no fused multiply-add changes what a line means.
// sin and cos come from glibc, whose documented error on x86_64 is at most
// 1 ulp; their results are widened by kTrigUlps = 2 ulps on each side.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace quadtrack::verify::iv {

// The primitives below are forced inline: called hundreds of times per box from
// large functions, GCC otherwise leaves them out of line, and an Interval
// returned by value then goes through memory (docs/benchmarks.md, BM_CertifyBoxes_2e4).
#define QT_IV_INLINE inline __attribute__((always_inline))

/// The next double above x (x itself for +inf and NaN).
QT_IV_INLINE double nextUp(double x) {
  if (!(x < std::numeric_limits<double>::infinity())) return x;  // +inf, NaN
  if (x == 0.0) return std::numeric_limits<double>::denorm_min();
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits = x > 0.0 ? bits + 1 : bits - 1;
  std::memcpy(&x, &bits, sizeof bits);
  return x;
}

/// The next double below x (x itself for -inf and NaN).
QT_IV_INLINE double nextDown(double x) { return -nextUp(-x); }

constexpr int kTrigUlps = 2;

struct Interval {
  double lo = 0.0, hi = 0.0;

  Interval() = default;
  // A point: exact, no widening (doubles are exact values).
  Interval(double x) : lo(x), hi(x) {}  // NOLINT(google-explicit-constructor)
  Interval(double l, double h) : lo(l), hi(h) {}

  double mid() const { return 0.5 * lo + 0.5 * hi; }
  double width() const { return hi - lo; }
  /// max |x| over the interval.
  double mag() const { return std::max(std::abs(lo), std::abs(hi)); }
  bool contains(double x) const { return lo <= x && x <= hi; }
  bool containsZero() const { return lo <= 0.0 && 0.0 <= hi; }
  bool isFinite() const { return std::isfinite(lo) && std::isfinite(hi); }
};

inline Interval entire() {
  return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
}

// The operations one end at a time: the definition of + - * below, and their
// path where a product is NaN (0 * inf) and where SSE2 is not available.
namespace scalar {
QT_IV_INLINE Interval add(Interval a, Interval b) { return {nextDown(a.lo + b.lo), nextUp(a.hi + b.hi)}; }
QT_IV_INLINE Interval sub(Interval a, Interval b) { return {nextDown(a.lo - b.hi), nextUp(a.hi - b.lo)}; }
QT_IV_INLINE Interval mul(Interval a, Interval b) {
  const double p1 = a.lo * b.lo, p2 = a.lo * b.hi, p3 = a.hi * b.lo, p4 = a.hi * b.hi;
  const double lo = std::min(std::min(p1, p2), std::min(p3, p4));
  const double hi = std::max(std::max(p1, p2), std::max(p3, p4));
  if (std::isnan(lo) || std::isnan(hi)) return entire();  // 0 * inf
  return {nextDown(lo), nextUp(hi)};
}
/// A by a point: the same bounds, bit for bit, as a * Interval(s) (whose four
/// products are two pairs of equal ones), in half the products.
QT_IV_INLINE Interval mulPoint(Interval a, double s) {
  const double p1 = a.lo * s, p3 = a.hi * s;
  const double lo = std::min(p1, p3), hi = std::max(p1, p3);
  if (std::isnan(lo) || std::isnan(hi)) return entire();  // 0 * inf
  return {nextDown(lo), nextUp(hi)};
}
}  // namespace scalar

#if defined(__SSE2__)
// Both ends in one SSE2 register [lo, hi], bit for bit the scalar operations:
// nextDown(x) = -nextUp(-x), so [nextDown(lo), nextUp(hi)] is nextUp on both
// lanes of [-lo, hi] with lo's sign flipped back, and nextUp's steps are
// branch-free: x + 0 makes -0 +0, the bit pattern moves by +1 (x >= +0) or -1
// (x < 0; -inf to -max), and +inf and NaN stay. The products' smallest and
// largest are order-free without a NaN (+0 and -0, which min and max may
// return either of, step to the same double), so a NaN product takes the
// scalar path, whose min and max decide it as before.
namespace sse {
QT_IV_INLINE __m128d load(Interval a) { return _mm_set_pd(a.hi, a.lo); }
QT_IV_INLINE Interval outward(__m128d v) {
  const __m128d flip_lo = _mm_set_pd(0.0, -0.0);
  const __m128d zero = _mm_setzero_pd();
  const __m128d x = _mm_xor_pd(v, flip_lo);
  const __m128d y = _mm_add_pd(x, zero);
  const __m128i step = _mm_or_si128(_mm_castpd_si128(_mm_cmplt_pd(y, zero)), _mm_set1_epi64x(1));
  const __m128d up = _mm_castsi128_pd(_mm_add_epi64(_mm_castpd_si128(y), step));
  const __m128d moves = _mm_cmplt_pd(x, _mm_set1_pd(std::numeric_limits<double>::infinity()));
  const __m128d r = _mm_xor_pd(_mm_or_pd(_mm_and_pd(moves, up), _mm_andnot_pd(moves, x)), flip_lo);
  return {_mm_cvtsd_f64(r), _mm_cvtsd_f64(_mm_unpackhi_pd(r, r))};
}
// [min of both lanes, max of both lanes] of two NaN-free registers' lanes.
QT_IV_INLINE __m128d range(__m128d p, __m128d q) {
  const __m128d mn = _mm_min_pd(p, q), mx = _mm_max_pd(p, q);
  return _mm_move_sd(_mm_max_pd(mx, _mm_shuffle_pd(mx, mx, 1)), _mm_min_pd(mn, _mm_shuffle_pd(mn, mn, 1)));
}
}  // namespace sse

QT_IV_INLINE Interval operator+(Interval a, Interval b) {
  return sse::outward(_mm_add_pd(sse::load(a), sse::load(b)));
}
QT_IV_INLINE Interval operator-(Interval a, Interval b) {
  return sse::outward(_mm_sub_pd(sse::load(a), _mm_set_pd(b.lo, b.hi)));
}
QT_IV_INLINE Interval operator*(Interval a, Interval b) {
  const __m128d B = sse::load(b);
  const __m128d p = _mm_mul_pd(_mm_set1_pd(a.lo), B), q = _mm_mul_pd(_mm_set1_pd(a.hi), B);
  if (__builtin_expect(_mm_movemask_pd(_mm_cmpunord_pd(p, q)) != 0, 0)) return scalar::mul(a, b);
  return sse::outward(sse::range(p, q));
}
QT_IV_INLINE Interval operator*(Interval a, double s) {
  const __m128d p = _mm_mul_pd(sse::load(a), _mm_set1_pd(s));
  if (__builtin_expect(_mm_movemask_pd(_mm_cmpunord_pd(p, p)) != 0, 0)) return scalar::mulPoint(a, s);
  return sse::outward(sse::range(p, p));
}
#else
QT_IV_INLINE Interval operator+(Interval a, Interval b) { return scalar::add(a, b); }
QT_IV_INLINE Interval operator-(Interval a, Interval b) { return scalar::sub(a, b); }
QT_IV_INLINE Interval operator*(Interval a, Interval b) { return scalar::mul(a, b); }
QT_IV_INLINE Interval operator*(Interval a, double s) { return scalar::mulPoint(a, s); }
#endif
QT_IV_INLINE Interval operator-(Interval a) { return {-a.hi, -a.lo}; }  // exact
QT_IV_INLINE Interval operator*(double s, Interval a) {
  // Interval(s) * a: products s * a.lo and s * a.hi, the same values as a.lo * s and a.hi * s.
  return a * s;
}

/// The whole line when b contains 0 (no proof goes through such a box).
QT_IV_INLINE Interval operator/(Interval a, Interval b) {
  if (b.containsZero()) return entire();
  const double p1 = a.lo / b.lo, p2 = a.lo / b.hi, p3 = a.hi / b.lo, p4 = a.hi / b.hi;
  const double lo = std::min(std::min(p1, p2), std::min(p3, p4));
  const double hi = std::max(std::max(p1, p2), std::max(p3, p4));
  if (std::isnan(lo) || std::isnan(hi)) return entire();
  return {nextDown(lo), nextUp(hi)};
}

QT_IV_INLINE Interval& operator+=(Interval& a, Interval b) { return a = a + b; }
QT_IV_INLINE Interval& operator-=(Interval& a, Interval b) { return a = a - b; }

/// x^2: tight (never negative), unlike x * x.
QT_IV_INLINE Interval sqr(Interval a) {
  const double l = std::abs(a.lo), h = std::abs(a.hi);
  const double big = std::max(l, h);
  const double small = a.containsZero() ? 0.0 : std::min(l, h);
  return {small == 0.0 ? 0.0 : nextDown(small * small), nextUp(big * big)};
}

/// sqrt of the non-negative part (callers pass intervals that are >= 0 in exact arithmetic).
inline Interval sqrt(Interval a) {
  const double lo = a.lo <= 0.0 ? 0.0 : std::max(0.0, nextDown(std::sqrt(a.lo)));
  return {lo, nextUp(std::sqrt(std::max(0.0, a.hi)))};
}

QT_IV_INLINE Interval abs(Interval a) {
  if (a.lo >= 0.0) return a;
  if (a.hi <= 0.0) return -a;
  return {0.0, a.mag()};
}

QT_IV_INLINE Interval hull(Interval a, Interval b) {
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}

/// [min(a), min(b)] bounds: the range of min(x, y) over x in a, y in b.
QT_IV_INLINE Interval min(Interval a, Interval b) {
  return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)};
}

/// The common part of two enclosures of the same quantity (lo > hi: they do
/// not meet, which two sound enclosures of one value cannot do).
QT_IV_INLINE Interval intersect(Interval a, Interval b) {
  return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)};
}

namespace detail {

inline double widenDown(double x) {
  for (int k = 0; k < kTrigUlps; ++k) x = nextDown(x);
  return std::max(-1.0, x);
}
inline double widenUp(double x) {
  for (int k = 0; k < kTrigUlps; ++k) x = nextUp(x);
  return std::min(1.0, x);
}

// Whether phase + 2 pi k lies in [lo, hi] for some integer k, decided with a
// slack of 1e-9 rad: answering yes when the point lies just outside only
// loosens the enclosure.
inline bool hitsPhase(double lo, double hi, double phase) {
  constexpr double kSlack = 1e-9;
  const double k = std::ceil((lo - kSlack - phase) / (2.0 * M_PI));
  return phase + 2.0 * M_PI * k <= hi + kSlack;
}

// The ranges of sin and cos over [a.lo, a.hi] from their values at the ends.
inline Interval sinRange(Interval a, double s1, double s2) {
  Interval r{widenDown(std::min(s1, s2)), widenUp(std::max(s1, s2))};
  if (hitsPhase(a.lo, a.hi, 0.5 * M_PI)) r.hi = 1.0;
  if (hitsPhase(a.lo, a.hi, -0.5 * M_PI)) r.lo = -1.0;
  return r;
}
inline Interval cosRange(Interval a, double c1, double c2) {
  Interval r{widenDown(std::min(c1, c2)), widenUp(std::max(c1, c2))};
  if (hitsPhase(a.lo, a.hi, 0.0)) r.hi = 1.0;
  if (hitsPhase(a.lo, a.hi, M_PI)) r.lo = -1.0;
  return r;
}

}  // namespace detail

// A point interval's two ends are one argument: glibc is called once.
inline Interval sin(Interval a) {
  if (!a.isFinite() || a.width() >= 2.0 * M_PI) return {-1.0, 1.0};
  const double s1 = std::sin(a.lo), s2 = a.hi == a.lo ? s1 : std::sin(a.hi);
  return detail::sinRange(a, s1, s2);
}

inline Interval cos(Interval a) {
  if (!a.isFinite() || a.width() >= 2.0 * M_PI) return {-1.0, 1.0};
  const double c1 = std::cos(a.lo), c2 = a.hi == a.lo ? c1 : std::cos(a.hi);
  return detail::cosRange(a, c1, c2);
}

struct SinCos {
  Interval s, c;
};

/// sin(a) and cos(a), the same bounds bit for bit, with glibc's sincos at each
/// end: it returns glibc's sin and cos values (the same code and the same
/// documented error, at most 1 ulp on x86_64; tests/verify/interval_test.cpp
/// compares them), at half the calls.
inline SinCos sinCos(Interval a) {
  if (!a.isFinite() || a.width() >= 2.0 * M_PI) return {{-1.0, 1.0}, {-1.0, 1.0}};
  double s1, c1, s2, c2;
  ::sincos(a.lo, &s1, &c1);
  if (a.hi == a.lo) {
    s2 = s1;
    c2 = c1;
  } else {
    ::sincos(a.hi, &s2, &c2);
  }
  return {detail::sinRange(a, s1, s2), detail::cosRange(a, c1, c2)};
}

/// sin(x) / x (1 at x = 0). Everywhere sinc(x) >= 1 - x^2 / 6 and sinc(x) >=
/// -0.2173 (its minimum is -0.217234 at x = 4.4934); it is even and decreases on
/// [0, pi], so over an interval within |x| <= 3 its range is [sinc(mag), sinc(mig)].
inline Interval sinc(Interval a) {
  if (!a.isFinite()) return {-0.2173, 1.0};
  const double m = a.mag();
  const double mig = a.containsZero() ? 0.0 : std::min(std::abs(a.lo), std::abs(a.hi));
  if (m > 3.0) return {-0.2173, 1.0};
  double lo = (Interval(1.0) - sqr(Interval(m)) * Interval(nextDown(1.0 / 6.0), nextUp(1.0 / 6.0))).lo;
  // Over a point m > 0 the quotient's ends are sin's ends over m: one division
  // for each bound used gives the interval quotient's bounds (four divisions).
  if (m > 0.0) lo = std::max(lo, nextDown(sin(Interval(m)).lo / m));
  const double hi = mig > 0.0 ? std::min(1.0, nextUp(sin(Interval(mig)).hi / mig)) : 1.0;
  return {lo, hi};
}

#undef QT_IV_INLINE

}  // namespace quadtrack::verify::iv
