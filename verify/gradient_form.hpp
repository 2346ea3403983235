#pragma once
// Interval gradients for the centred (mean-value) form of the whole step
// (docs/verification.md, "The centred form"): a quantity is carried as an
// enclosure of its value over the box and an enclosure of its gradient with
// respect to the box's coordinates over the box (forward-mode differentiation
// on outward-rounded intervals, verify/interval.hpp). For a function f that is
// one smooth formula on the box X, the mean-value theorem gives, for every x
// in X and the box's centre m,
//   f(x) = f(m) + grad f(xi) (x - m) for some xi on the segment [m, x] (in X),
// so f(x) lies in f(m) + sum_i G_i [-r_i, r_i], G_i the gradient's enclosure
// over X and r_i the half-widths: the centred form. Its width is the true
// variation (first order) plus the gradient's overestimation times the
// half-widths (second order), where the plain interval evaluation
// overestimates at first order.
//
// Soundness: every operation below maps enclosures of (value, gradient) over
// the box to enclosures of the result's (value, gradient) over the box, by the
// chain rule with the derivative enclosed over the operand's whole range.

#include <array>
#include <cmath>

#include "verify/interval.hpp"

namespace quadtrack::verify::iv {

/// sinc'(x) over an interval. sinc'(x) = -int_0^1 t sin(x t) dt, so
/// |sinc'(x)| <= min(1/2, |x|/3) everywhere; for |x| <= 1 its series
/// -x/3 + x^3/30 - x^5/840 + ... alternates with decreasing terms, so
/// sinc'(x) lies in -x/3 + x^3/30 + [-|x|^5/840, |x|^5/840]; beyond, away from
/// 0, it is (x cos x - sin x) / x^2.
inline Interval sincDerivative(Interval x) {
  if (!x.isFinite()) return {-0.5, 0.5};
  const double m = x.mag();
  const double cap = std::min(0.5, nextUp(nextUp(m / 3.0)));
  Interval r{-cap, cap};
  if (m <= 1.0) {
    const Interval series = x * (Interval(-1.0) / 3.0 + sqr(x) / 30.0);
    const double m2 = nextUp(m * m);
    const double tail = nextUp(nextUp(m2 * m2) * m / 840.0);
    const Interval with_tail{nextDown(series.lo - tail), nextUp(series.hi + tail)};
    r = intersect(r, with_tail);
  } else if (!x.containsZero()) {
    r = intersect(r, (x * cos(x) - sin(x)) / sqr(x));
  }
  return r;
}

template <int N>
struct Gradient {
  Interval v;                 // the value over the box
  std::array<Interval, N> d;  // the gradient over the box (exact zeros by default)

  Gradient() = default;
  Gradient(double c) : v(c) {}    // NOLINT(google-explicit-constructor): a constant
  Gradient(Interval c) : v(c) {}  // NOLINT(google-explicit-constructor): a constant
  /// Coordinate i of the box, ranging over `range`.
  static Gradient variable(Interval range, int i) {
    Gradient g(range);
    g.d[static_cast<std::size_t>(i)] = Interval(1.0);
    return g;
  }
};

// A gradient entry that is exactly 0 stays exactly 0 (no rounding of 0 * x):
// most entries of the step's early stages are.
inline bool isZero(const Interval& x) { return x.lo == 0.0 && x.hi == 0.0; }
inline Interval scaled(Interval s, const Interval& x) { return isZero(x) ? x : s * x; }
inline Interval summed(const Interval& a, const Interval& b) {
  return isZero(a) ? b : isZero(b) ? a : a + b;
}

template <int N>
Gradient<N> operator+(const Gradient<N>& a, const Gradient<N>& b) {
  Gradient<N> r(a.v + b.v);
  for (int i = 0; i < N; ++i) r.d[i] = summed(a.d[i], b.d[i]);
  return r;
}
template <int N>
Gradient<N> operator-(const Gradient<N>& a) {
  Gradient<N> r(-a.v);
  for (int i = 0; i < N; ++i) r.d[i] = -a.d[i];
  return r;
}
template <int N>
Gradient<N> operator-(const Gradient<N>& a, const Gradient<N>& b) { return a + (-b); }
template <int N>
Gradient<N> operator*(Interval s, const Gradient<N>& a) {
  Gradient<N> r(s * a.v);
  for (int i = 0; i < N; ++i) r.d[i] = scaled(s, a.d[i]);
  return r;
}
template <int N>
Gradient<N> operator*(const Gradient<N>& a, Interval s) { return s * a; }
template <int N>
Gradient<N> operator*(double s, const Gradient<N>& a) { return Interval(s) * a; }
template <int N>
Gradient<N> operator*(const Gradient<N>& a, double s) { return Interval(s) * a; }
template <int N>
Gradient<N> operator+(const Gradient<N>& a, Interval s) {
  Gradient<N> r = a;
  r.v = a.v + s;
  return r;
}
template <int N>
Gradient<N> operator+(Interval s, const Gradient<N>& a) { return a + s; }
template <int N>
Gradient<N> operator+(const Gradient<N>& a, double s) { return a + Interval(s); }
template <int N>
Gradient<N> operator+(double s, const Gradient<N>& a) { return a + Interval(s); }
template <int N>
Gradient<N> operator-(const Gradient<N>& a, Interval s) { return a + (-s); }
template <int N>
Gradient<N> operator-(Interval s, const Gradient<N>& a) { return (-a) + s; }
template <int N>
Gradient<N> operator-(const Gradient<N>& a, double s) { return a + Interval(-s); }
template <int N>
Gradient<N> operator-(double s, const Gradient<N>& a) { return (-a) + Interval(s); }

/// (a b)' = a' b + a b', both factors over the box.
template <int N>
Gradient<N> operator*(const Gradient<N>& a, const Gradient<N>& b) {
  Gradient<N> r(a.v * b.v);
  for (int i = 0; i < N; ++i) r.d[i] = summed(scaled(b.v, a.d[i]), scaled(a.v, b.d[i]));
  return r;
}

/// f(a) with f' enclosed over a's range: (f(a))' = f'(a) a'.
template <int N>
Gradient<N> chain(const Gradient<N>& a, Interval value, Interval derivative) {
  Gradient<N> r(value);
  for (int i = 0; i < N; ++i) r.d[i] = scaled(derivative, a.d[i]);
  return r;
}
template <int N>
Gradient<N> sin(const Gradient<N>& a) { return chain(a, sin(a.v), cos(a.v)); }
template <int N>
Gradient<N> cos(const Gradient<N>& a) { return chain(a, cos(a.v), -sin(a.v)); }
template <int N>
Gradient<N> sinc(const Gradient<N>& a) { return chain(a, sinc(a.v), sincDerivative(a.v)); }
template <int N>
Gradient<N> sqr(const Gradient<N>& a) { return a * a; }
/// 1 / b, (1/b)' = -b' / b^2; the whole line where b's range holds 0.
template <int N>
Gradient<N> reciprocal(const Gradient<N>& b) {
  if (b.v.containsZero() || !b.v.isFinite()) {
    Gradient<N> r(entire());
    for (int i = 0; i < N; ++i) r.d[i] = entire();
    return r;
  }
  const Interval inv = Interval(1.0) / b.v;
  return chain(b, inv, -sqr(inv));
}
template <int N>
Gradient<N> operator/(const Gradient<N>& a, const Gradient<N>& b) { return a * reciprocal(b); }
template <int N>
Gradient<N> operator/(const Gradient<N>& a, Interval s) { return a * (Interval(1.0) / s); }
template <int N>
Gradient<N> operator/(const Gradient<N>& a, double s) { return a / Interval(s); }

template <int N>
Interval valueOf(const Gradient<N>& a) { return a.v; }
template <int N>
bool isFinite(const Gradient<N>& a) {
  if (!a.v.isFinite()) return false;
  for (const Interval& c : a.d)
    if (!c.isFinite()) return false;
  return true;
}

}  // namespace quadtrack::verify::iv
