#pragma once
// First-order affine forms over a box for the step enclosure
// (docs/verification.md, "The affine form"): a quantity is
//   x = x0 + sum_i x_i eps_i + [-err, err],   eps_i in [-1, 1],
// one noise symbol per box coordinate (coordinate i = mid_i + rad_i eps_i), the
// coefficients x0, x_i outward-rounded intervals (verify/interval.hpp) and err
// >= 0 rounded up. Linear operations are exact in the symbols; a product or a
// function adds only a second-order term to err. So the dependence of every RK4
// stage on the box's coordinates is kept, where plain intervals treat each
// stage's enclosure as a new, independent range (and the overestimation
// compounds over the stages).
//
// Soundness: for every point of the box there is one eps in [-1, 1]^N such that
// every quantity's exact value lies in x0 + sum_i x_i eps_i + [-err, err] (with
// the coefficients taken anywhere in their intervals); each operation below
// keeps that true.

#include <array>
#include <cmath>

#include "verify/interval.hpp"

namespace quadtrack::verify::iv {

/// Bounds up: a + b, a * b rounded towards +inf (a, b >= 0).
inline double addUp(double a, double b) { return nextUp(a + b); }
inline double mulUp(double a, double b) { return nextUp(a * b); }

template <int N>
struct Affine {
  Interval x0;
  std::array<Interval, N> x{};
  double err = 0.0;

  Affine() = default;
  Affine(double c) : x0(c) {}    // NOLINT(google-explicit-constructor): a constant
  Affine(Interval c) : x0(c) {}  // NOLINT(google-explicit-constructor): a constant
  /// Coordinate i of the box ranging over [lo, hi]: mid + rad eps_i.
  static Affine variable(Interval range, int i) {
    const double mid = range.mid();
    Affine a(mid);
    a.x[static_cast<std::size_t>(i)] = Interval(nextUp(std::max(range.hi - mid, mid - range.lo)));
    return a;
  }
  /// sum_i |x_i| + err, rounded up (the reach of the non-constant part).
  double radius() const {
    double r = err;
    for (const Interval& c : x) r = addUp(r, c.mag());
    return r;
  }
  /// The range over the box.
  Interval range() const {
    const double r = radius();
    return {nextDown(x0.lo - r), nextUp(x0.hi + r)};
  }
};

template <int N>
Affine<N> operator+(const Affine<N>& a, const Affine<N>& b) {
  Affine<N> r(a.x0 + b.x0);
  for (int i = 0; i < N; ++i) r.x[i] = a.x[i] + b.x[i];
  r.err = addUp(a.err, b.err);
  return r;
}
template <int N>
Affine<N> operator-(const Affine<N>& a) {
  Affine<N> r(-a.x0);
  for (int i = 0; i < N; ++i) r.x[i] = -a.x[i];
  r.err = a.err;
  return r;
}
template <int N>
Affine<N> operator-(const Affine<N>& a, const Affine<N>& b) { return a + (-b); }
template <int N>
Affine<N> operator*(Interval s, const Affine<N>& a) {
  Affine<N> r(s * a.x0);
  for (int i = 0; i < N; ++i) r.x[i] = s * a.x[i];
  r.err = mulUp(s.mag(), a.err);
  return r;
}
template <int N>
Affine<N> operator*(const Affine<N>& a, Interval s) { return s * a; }
template <int N>
Affine<N> operator*(double s, const Affine<N>& a) { return Interval(s) * a; }
template <int N>
Affine<N> operator*(const Affine<N>& a, double s) { return Interval(s) * a; }
template <int N>
Affine<N> operator+(const Affine<N>& a, Interval s) {
  Affine<N> r = a;
  r.x0 = a.x0 + s;
  return r;
}
template <int N>
Affine<N> operator+(Interval s, const Affine<N>& a) { return a + s; }
template <int N>
Affine<N> operator+(const Affine<N>& a, double s) { return a + Interval(s); }
template <int N>
Affine<N> operator+(double s, const Affine<N>& a) { return a + Interval(s); }
template <int N>
Affine<N> operator-(const Affine<N>& a, Interval s) { return a + (-s); }
template <int N>
Affine<N> operator-(Interval s, const Affine<N>& a) { return (-a) + s; }
template <int N>
Affine<N> operator-(const Affine<N>& a, double s) { return a + Interval(-s); }
template <int N>
Affine<N> operator-(double s, const Affine<N>& a) { return (-a) + Interval(s); }
template <int N>
Affine<N>& operator+=(Affine<N>& a, const Affine<N>& b) { return a = a + b; }

/// (a0 + La + ea)(b0 + Lb + eb) = a0 b0 + a0 Lb + b0 La + [a0 eb + b0 ea + (La + ea)(Lb + eb)].
template <int N>
Affine<N> operator*(const Affine<N>& a, const Affine<N>& b) {
  Affine<N> r(a.x0 * b.x0);
  for (int i = 0; i < N; ++i) r.x[i] = a.x0 * b.x[i] + b.x0 * a.x[i];
  r.err = addUp(addUp(mulUp(a.x0.mag(), b.err), mulUp(b.x0.mag(), a.err)),
                mulUp(a.radius(), b.radius()));
  return r;
}

/// f(x) for x = a over the box, by f's first-order Taylor expansion at the
/// point m (a double within a.x0): f(m) + f'(m) (x - m) + R, |R| <= f2 (x - m)^2 / 2,
/// f2 >= max |f''| over the range of a. fm, dfm: enclosures of f(m), f'(m).
template <int N>
Affine<N> applyUnary(const Affine<N>& a, double m, Interval fm, Interval dfm, double f2) {
  Affine<N> r(fm + dfm * (a.x0 - Interval(m)));
  for (int i = 0; i < N; ++i) r.x[i] = dfm * a.x[i];
  double dist = (a.x0 - Interval(m)).mag();
  for (const Interval& c : a.x) dist = addUp(dist, c.mag());
  dist = addUp(dist, a.err);
  r.err = addUp(mulUp(dfm.mag(), a.err), mulUp(mulUp(0.5, f2), mulUp(dist, dist)));
  return r;
}

template <int N>
Affine<N> sin(const Affine<N>& a) {
  const double m = a.x0.mid();
  return applyUnary(a, m, sin(Interval(m)), cos(Interval(m)), sin(a.range()).mag());
}
template <int N>
Affine<N> cos(const Affine<N>& a) {
  const double m = a.x0.mid();
  return applyUnary(a, m, cos(Interval(m)), -sin(Interval(m)), cos(a.range()).mag());
}
template <int N>
Affine<N> sqr(const Affine<N>& a) { return a * a; }

/// 1 / b: f'' = 2 / b^3; the whole line where the range of b holds 0.
template <int N>
Affine<N> reciprocal(const Affine<N>& b) {
  const Interval range = b.range();
  if (range.containsZero() || !range.isFinite()) {
    Affine<N> r(entire());
    return r;
  }
  const double m = b.x0.mid();
  const Interval inv = Interval(1.0) / Interval(m);
  const Interval low = Interval(std::min(std::abs(range.lo), std::abs(range.hi)));
  const double f2 = (Interval(2.0) / (low * low * low)).hi;
  return applyUnary(b, m, inv, -(inv * inv), f2);
}
template <int N>
Affine<N> operator/(const Affine<N>& a, const Affine<N>& b) { return a * reciprocal(b); }
template <int N>
Affine<N> operator/(const Affine<N>& a, Interval s) { return a * (Interval(1.0) / s); }
template <int N>
Affine<N> operator/(const Affine<N>& a, double s) { return a / Interval(s); }

/// sqrt(b) for b > 0 over the box: f'' = -1/(4 b^(3/2)), largest in magnitude at
/// the range's lower end; the whole line where that end is not > 0.
template <int N>
Affine<N> sqrt(const Affine<N>& b) {
  const Interval range = b.range();
  if (!(range.lo > 0.0) || !range.isFinite()) {
    Affine<N> r(entire());
    return r;
  }
  const double m = b.x0.mid();
  const Interval root = sqrt(Interval(m));
  const Interval low = Interval(range.lo);
  const double f2 = (Interval(0.25) / (low * sqrt(low))).hi;
  return applyUnary(b, m, root, Interval(0.5) / root, f2);
}

/// max(0, x) over the box: for x's range [l, u] with l < 0 < u, the chord
/// slope s = u / (u - l) (any s in [0, 1] would do) gives s x <= max(0, x) <=
/// s x + max(-s l, (1 - s) u) on [l, u], so max(0, x) = s x + b / 2 + [-b/2, b/2].
template <int N>
Affine<N> positivePart(const Affine<N>& x) {
  const Interval range = x.range();
  if (range.lo >= 0.0) return x;
  if (range.hi <= 0.0) return Affine<N>(0.0);
  const double s = std::min(1.0, std::max(0.0, range.hi / (range.hi - range.lo)));
  const double b = std::max((Interval(-s) * range.lo).hi, ((Interval(1.0) - Interval(s)) * range.hi).hi);
  const double half = nextUp(0.5 * b);
  Affine<N> r = Interval(s) * x + Interval(half);
  r.err = addUp(r.err, half);
  return r;
}

/// sinc'(m) at a point: (m cos m - sin m) / m^2 for |m| >= 0.5; below, the
/// alternating series -m/3 + m^3/30 - m^5/840 with the next term m^7/45360 as
/// its error bound (the terms decrease for |m| < 1).
inline Interval sincDerivativeAt(double m) {
  const Interval x(m);
  if (std::abs(m) >= 0.5) return (x * cos(x) - sin(x)) / sqr(x);
  const Interval x2 = sqr(x);
  const Interval series =
      x * (Interval(-1.0) / 3.0 + x2 * (Interval(1.0) / 30.0 - x2 * (Interval(1.0) / 840.0)));
  const double tail = (sqr(x2) * x2 * x / 45360.0).mag();
  return {nextDown(series.lo - tail), nextUp(series.hi + tail)};
}

/// sinc = sin(x) / x = int_0^1 cos(x t) dt, so |sinc''| <= int_0^1 t^2 dt = 1/3.
template <int N>
Affine<N> sinc(const Affine<N>& a) {
  const double m = a.x0.mid();
  return applyUnary(a, m, sinc(Interval(m)), sincDerivativeAt(m), nextUp(1.0 / 3.0));
}

template <int N>
Interval valueOf(const Affine<N>& a) { return a.range(); }
template <int N>
bool isFinite(const Affine<N>& a) {
  if (!a.x0.isFinite() || !std::isfinite(a.err)) return false;
  for (const Interval& c : a.x)
    if (!c.isFinite()) return false;
  return true;
}

}  // namespace quadtrack::verify::iv
