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

/// Second-order forms for the damped law (docs/verification.md, "The
/// second-order form of the damped law"):
///   x = x0 + sum_i x_i eps_i + sum_{k <= i <= j < N} x_ij eps_i eps_j + [-err, err],
/// k = kQuadFirst. Where a product of two first-order forms (Affine above) puts
/// rad(a) rad(b) into err, this one keeps the products of the two linear parts
/// in x_ij: the bilinear dependence of the damped law on q and c (J^+(q) K c,
/// whose variation over the band is of the order of its value) survives, and
/// only third-order terms go to err. Symbol 0 (the first joint, a point under
/// the rotation symmetry) stays first order. The coefficients are doubles: each
/// operation computes them in floating point and adds a bound of its rounding
/// (kQuadRounding times the sum of the magnitudes of the terms, plus
/// kQuadUnderflow) to err, itself rounded up (quadUp).
constexpr int kQuadFirst = 1;
// At most 15 roundings in a chain to one coefficient (a sum of at most 8
// products): 16 u of the terms' magnitude; DBL_MIN for what underflow loses.
constexpr double kQuadRounding = 0x1p-49;
constexpr double kQuadUnderflow = 0x1p-1022;
// A sum or product of at most 40 nonnegative doubles computed in floating
// point, raised past its exact value.
inline double quadUp(double v) { return nextUp(v * (1.0 + 0x1p-45)); }

template <int N>
struct Quad {
  static constexpr int kPairs = (N - kQuadFirst) * (N - kQuadFirst + 1) / 2;
  double x0 = 0.0;
  std::array<double, N> x{};
  std::array<double, kPairs> q{};  // (i, j), kQuadFirst <= i <= j, row by row
  double err = 0.0;

  Quad() = default;
  Quad(double c) : x0(c) {}  // NOLINT(google-explicit-constructor): a constant
  Quad(Interval c) {         // NOLINT(google-explicit-constructor): a constant
    x0 = c.mid();
    err = c.lo == c.hi ? 0.0 : nextUp(std::max(c.hi - x0, x0 - c.lo));
  }
  static Quad variable(Interval range, int i) {
    Quad a(range.mid());
    a.x[static_cast<std::size_t>(i)] = nextUp(std::max(range.hi - a.x0, a.x0 - range.lo));
    return a;
  }
  double linear() const {
    double r = 0.0;
    for (const double c : x) r += std::abs(c);
    return r;
  }
  double quadratic() const {
    double r = 0.0;
    for (const double c : q) r += std::abs(c);
    return r;
  }
  /// Bounds |x - x0| over the box.
  double radius() const { return quadUp(err + linear() + quadratic()); }
  Interval range() const {
    const double r = radius();
    return {nextDown(x0 - r), nextUp(x0 + r)};
  }
};

template <int N>
Quad<N> operator+(const Quad<N>& a, const Quad<N>& b) {
  Quad<N> r;
  r.x0 = a.x0 + b.x0;
  double sizes = std::abs(a.x0) + std::abs(b.x0);
  for (int i = 0; i < N; ++i) r.x[i] = a.x[i] + b.x[i];
  for (int i = 0; i < Quad<N>::kPairs; ++i) r.q[i] = a.q[i] + b.q[i];
  sizes += a.linear() + b.linear() + a.quadratic() + b.quadratic();
  r.err = quadUp(a.err + b.err + kQuadRounding * sizes);
  return r;
}
template <int N>
Quad<N> operator-(const Quad<N>& a) {
  Quad<N> r = a;
  r.x0 = -a.x0;
  for (double& c : r.x) c = -c;
  for (double& c : r.q) c = -c;
  return r;
}
template <int N>
Quad<N> operator-(const Quad<N>& a, const Quad<N>& b) { return a + (-b); }
/// s a for a double s: one rounding per coefficient.
template <int N>
Quad<N> scaled(double s, const Quad<N>& a) {
  Quad<N> r;
  r.x0 = s * a.x0;
  for (int i = 0; i < N; ++i) r.x[i] = s * a.x[i];
  for (int i = 0; i < Quad<N>::kPairs; ++i) r.q[i] = s * a.q[i];
  const double size = std::abs(s) * (std::abs(a.x0) + a.linear() + a.quadratic());
  r.err = quadUp(std::abs(s) * a.err + kQuadRounding * size + kQuadUnderflow);
  return r;
}
/// s a for s in an interval: its midpoint times a, its radius times |a| in err.
template <int N>
Quad<N> operator*(Interval s, const Quad<N>& a) {
  if (s.lo == s.hi) return scaled(s.lo, a);
  const double m = s.mid();
  Quad<N> r = scaled(m, a);
  const double s_radius = nextUp(std::max(s.hi - m, m - s.lo));
  r.err = quadUp(r.err + s_radius * (std::abs(a.x0) + a.linear() + a.quadratic() + a.err));
  return r;
}
template <int N>
Quad<N> operator*(const Quad<N>& a, Interval s) { return s * a; }
template <int N>
Quad<N> operator*(double s, const Quad<N>& a) { return scaled(s, a); }
template <int N>
Quad<N> operator*(const Quad<N>& a, double s) { return scaled(s, a); }
template <int N>
Quad<N> operator+(const Quad<N>& a, Interval s) { return a + Quad<N>(s); }
template <int N>
Quad<N> operator+(Interval s, const Quad<N>& a) { return a + Quad<N>(s); }
template <int N>
Quad<N> operator+(const Quad<N>& a, double s) { return a + Quad<N>(s); }
template <int N>
Quad<N> operator+(double s, const Quad<N>& a) { return a + Quad<N>(s); }
template <int N>
Quad<N> operator-(const Quad<N>& a, Interval s) { return a + Quad<N>(-s); }
template <int N>
Quad<N> operator-(Interval s, const Quad<N>& a) { return (-a) + Quad<N>(s); }
template <int N>
Quad<N> operator-(const Quad<N>& a, double s) { return a + Quad<N>(-s); }
template <int N>
Quad<N> operator-(double s, const Quad<N>& a) { return (-a) + Quad<N>(s); }

/// a = a0 + La + Qa + Ea (La = La' + La'', La' on the kept symbols), likewise b:
/// a b = a0 b0 + a0 (Lb + Qb) + b0 (La + Qa) + La' Lb' (kept, in the x_ij)
///   + [a0 Eb + b0 Ea + (La Lb - La' Lb') + La (Qb + Eb) + (Qa + Ea)(Lb + Qb + Eb)].
template <int N>
Quad<N> operator*(const Quad<N>& a, const Quad<N>& b) {
  constexpr int F = kQuadFirst;
  Quad<N> r;
  r.x0 = a.x0 * b.x0;
  for (int i = 0; i < N; ++i) r.x[i] = a.x0 * b.x[i] + b.x0 * a.x[i];
  for (int i = F, p = 0; i < N; ++i)
    for (int j = i; j < N; ++j, ++p) {
      const double cross = i == j ? a.x[i] * b.x[i] : a.x[i] * b.x[j] + a.x[j] * b.x[i];
      r.q[p] = a.x0 * b.q[p] + b.x0 * a.q[p] + cross;
    }
  double oa = 0.0, ob = 0.0;  // the linear parts outside the kept symbols
  for (int i = 0; i < F; ++i) oa += std::abs(a.x[i]), ob += std::abs(b.x[i]);
  const double la = a.linear(), lb = b.linear(), xa = a.quadratic(), xb = b.quadratic();
  const double ma = std::abs(a.x0), mb = std::abs(b.x0);
  const double lost = oa * lb + (la - oa) * ob;  // La Lb - La' Lb', bounded (la - oa >= the kept part)
  const double sizes = ma * (mb + lb + xb) + mb * (la + xa) + la * lb;
  r.err = quadUp(ma * b.err + mb * a.err + lost + la * (xb + b.err) + (xa + a.err) * (lb + xb + b.err) +
                 kQuadRounding * sizes + kQuadUnderflow);
  return r;
}

/// f(a) by f's first-order expansion at m = a.x0: f(m) + f'(m) (a - m) + R,
/// |R| <= f2 (a - m)^2 / 2, f2 >= max |f''| over a's range; fm, dfm: enclosures
/// of f(m), f'(m) (their midpoints the coefficients, their radii in err).
template <int N>
Quad<N> applyUnary(const Quad<N>& a, Interval fm, Interval dfm, double f2) {
  const double d = dfm.mid();
  const double d_radius = nextUp(std::max(dfm.hi - d, d - dfm.lo));
  Quad<N> r(fm);
  for (int i = 0; i < N; ++i) r.x[i] = d * a.x[i];
  for (int i = 0; i < Quad<N>::kPairs; ++i) r.q[i] = d * a.q[i];
  const double spread = a.linear() + a.quadratic();
  const double dist = spread + a.err;
  r.err = quadUp(r.err + dfm.mag() * a.err + d_radius * spread + 0.5 * f2 * (dist * dist) +
                 kQuadRounding * (std::abs(d) * spread) + kQuadUnderflow);
  return r;
}
template <int N>
Quad<N> sin(const Quad<N>& a) {
  const Interval m(a.x0);
  return applyUnary(a, sin(m), cos(m), sin(a.range()).mag());
}
template <int N>
Quad<N> cos(const Quad<N>& a) {
  const Interval m(a.x0);
  return applyUnary(a, cos(m), -sin(m), cos(a.range()).mag());
}
template <int N>
Quad<N> sqr(const Quad<N>& a) { return a * a; }
/// 1 / b: f'' = 2 / b^3; the whole line where the range of b holds 0.
template <int N>
Quad<N> reciprocal(const Quad<N>& b) {
  const Interval range = b.range();
  if (range.containsZero() || !range.isFinite()) return Quad<N>(entire());
  const Interval inv = Interval(1.0) / Interval(b.x0);
  const Interval low = Interval(std::min(std::abs(range.lo), std::abs(range.hi)));
  return applyUnary(b, inv, -(inv * inv), (Interval(2.0) / (low * low * low)).hi);
}
template <int N>
Quad<N> operator/(const Quad<N>& a, const Quad<N>& b) { return a * reciprocal(b); }
template <int N>
Quad<N> operator/(const Quad<N>& a, Interval s) { return (Interval(1.0) / s) * a; }
template <int N>
Quad<N> operator/(const Quad<N>& a, double s) { return a / Interval(s); }
/// sqrt(b), b > 0: |f''| = 1 / (4 b^(3/2)), largest at the range's lower end.
template <int N>
Quad<N> sqrt(const Quad<N>& b) {
  const Interval range = b.range();
  if (!(range.lo > 0.0) || !range.isFinite()) return Quad<N>(entire());
  const Interval root = sqrt(Interval(b.x0));
  const Interval low = Interval(range.lo);
  return applyUnary(b, root, Interval(0.5) / root, (Interval(0.25) / (low * sqrt(low))).hi);
}
/// max(0, x) = s x + b / 2 + [-b/2, b/2] on x's range [l, u] (positivePart above).
template <int N>
Quad<N> positivePart(const Quad<N>& x) {
  const Interval range = x.range();
  if (range.lo >= 0.0) return x;
  if (range.hi <= 0.0) return Quad<N>(0.0);
  const double s = std::min(1.0, std::max(0.0, range.hi / (range.hi - range.lo)));
  const double b = std::max((Interval(-s) * range.lo).hi, ((Interval(1.0) - Interval(s)) * range.hi).hi);
  const double half = nextUp(0.5 * b);
  Quad<N> r = scaled(s, x) + Interval(half);
  r.err = nextUp(r.err + half);
  return r;
}
template <int N>
Quad<N> sinc(const Quad<N>& a) {
  return applyUnary(a, sinc(Interval(a.x0)), sincDerivativeAt(a.x0), nextUp(1.0 / 3.0));
}
template <int N>
Interval valueOf(const Quad<N>& a) { return a.range(); }
template <int N>
bool isFinite(const Quad<N>& a) {
  if (!std::isfinite(a.x0) || !std::isfinite(a.err)) return false;
  for (const double c : a.x)
    if (!std::isfinite(c)) return false;
  for (const double c : a.q)
    if (!std::isfinite(c)) return false;
  return true;
}

}  // namespace quadtrack::verify::iv
