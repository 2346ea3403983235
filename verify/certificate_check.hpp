#pragma once
// The certificate checker's enclosure (docs/verification.md, "Certificate"),
// written on an interval type I so that the same mathematics can be run on two
// interval libraries: verify/certificate_check.cpp instantiates it with
// Boost.Interval (the checker of `verify check-certificate`), the tests with
// MPFI as a second opinion on the arithmetic. Not the search's
// step_enclosure.cpp: the same mathematics written once more, as plainly as
// possible.
//
// I needs: I(double), I(lo, hi), lower(), upper() (doubles rounded outward),
// + - * / (also with a double), unary -, +=, and found by argument-dependent
// lookup square, sqrt, abs, sin, cos, hull, subset, width, zero_in, each an
// enclosure of the exact real operation.

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "quadtrack/common/parallel.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/stop.hpp"
#include "quadtrack/verify/certify.hpp"
#include "verify/certificate_format.hpp"

namespace quadtrack::verify::checker {

using nlohmann::json;

// The checker's own sin and cos over [lo, hi] (certificate_check.cpp, on its
// Boost.Interval type), as {lower, upper}: exposed for their tests.
std::array<double, 2> checkerSin(double lo, double hi);
std::array<double, 2> checkerCos(double lo, double hi);

template <class I>
using V = std::array<I, 3>;
template <class I>
using M = std::array<V<I>, 3>;

template <class I>
V<I> operator+(const V<I>& a, const V<I>& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
template <class I>
V<I> operator-(const V<I>& a, const V<I>& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
template <class I>
V<I> operator*(const I& s, const V<I>& a) { return {s * a[0], s * a[1], s * a[2]}; }
// A matrix entry that is exactly 0 (K's off-diagonal ones, and those of the
// claim's matrices made from a diagonal K) contributes exactly 0 to a product,
// whatever the other factor's value: the sums below leave it out rather than
// add the rounding of 0 times it.
template <class I>
bool exactZero(const I& x) { return x.lower() == 0.0 && x.upper() == 0.0; }
// sum_k a_k b_k over the k with a_k not exactly 0 (0 when there is none).
template <class I, class A, class B>
I sparseSum(const A& a, const B& b) {
  I r(0.0);
  bool any = false;
  for (int k = 0; k < 3; ++k) {
    if (exactZero(a(k))) continue;
    r = any ? r + a(k) * b(k) : a(k) * b(k);
    any = true;
  }
  return r;
}
template <class I>
V<I> operator*(const M<I>& m, const V<I>& v) {
  V<I> r;
  for (int i = 0; i < 3; ++i)
    r[i] = sparseSum<I>([&](int k) -> const I& { return m[i][k]; }, [&](int k) -> const I& { return v[k]; });
  return r;
}
template <class I>
M<I> operator*(const M<I>& a, const M<I>& b) {
  M<I> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r[i][j] = sparseSum<I>([&](int k) -> I { return exactZero(b[k][j]) ? I(0.0) : a[i][k]; },
                             [&](int k) -> const I& { return b[k][j]; });
  return r;
}
template <class I>
M<I> lin(const M<I>& a, const I& s, const M<I>& b) {  // a + s b
  M<I> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r[i][j] = exactZero(b[i][j]) ? a[i][j] : exactZero(a[i][j]) ? s * b[i][j] : a[i][j] + s * b[i][j];
  return r;
}
template <class I>
I dot(const V<I>& a, const V<I>& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
template <class I>
I form(const M<I>& A, const V<I>& c) {  // c^T A c, squares tight
  I r = A[0][0] * square(c[0]) + A[1][1] * square(c[1]) + A[2][2] * square(c[2]);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (!exactZero(A[i][j]) || !exactZero(A[j][i])) r += (A[i][j] + A[j][i]) * (c[i] * c[j]);
  return r;
}
template <class I>
double mag(const V<I>& v) {
  double m = 0.0;
  for (const I& x : v) m = std::max({m, std::abs(x.lower()), std::abs(x.upper())});
  return m;
}

// A box's coordinates: q[0..2], the face's two free coordinates, rho = |e|_inf,
// u[0..2] = v / target_speed (the target's velocity; [0, 0] for a fixed target).
using Coords = std::array<double, 9>;

template <class I>
struct Claim {
  LegParams leg;
  ControllerParams controller;
  CertifyRegion region;
  M<I> K, A2, A3, A4, Mw, T, Z;
  // RK4's cancelling form (cancellingR): R's part at q is sum_{x <= y}
  // Cq[x][y] H(q)[rho b_x] b_y, b = (k1, k2 - k1, k3 - k1, k4 - k1); Gm[i]
  // takes the stage curvature Gamma_{i+2} into R; Em[i] = A_{i+2} - I.
  std::array<std::array<M<I>, 4>, 4> Cq{};
  std::array<M<I>, 3> Gm{}, Em{};
  // The first joint held at one reading (rotation symmetry): its limits bound no step.
  bool symmetric = false;
};

// The leg's trigonometry and planar Jacobian P = [[du2, du3], [dw2, dw3]] over a box.
template <class I>
struct Trig {
  I s1, c1, s2, c2, s23, c23, c3, reach, du2, du3, dw2, dw3, det;
};
// The link lengths are doubles, so that a product with one is an interval
// times a point (two products, not four; the same bounds).
template <class I>
Trig<I> trig(const LegParams& leg, const V<I>& q) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const I t2 = q[1] + leg.theta_offset_rad(1), t3 = q[2] + leg.theta_offset_rad(2);
  const I t1 = q[0] + leg.theta_offset_rad(0);
  Trig<I> t;
  t.s1 = sin(t1), t.c1 = cos(t1), t.s2 = sin(t2), t.c2 = cos(t2);
  t.s23 = sin(t2 + t3), t.c23 = cos(t2 + t3), t.c3 = cos(t3);
  const I u = L2 * t.c2 + L3 * t.c23;
  t.reach = I(leg.a_m(0)) + u;
  t.du2 = -(L2 * t.s2 + L3 * t.s23);
  t.du3 = -(L3 * t.s23);
  t.dw2 = -u;
  t.dw3 = -(L3 * t.c23);
  t.det = -((I(L2) * L3) * sin(t3));
  return t;
}
// P's smaller singular value, from cos(theta3) and det P (theta3 alone).
template <class I>
I planarSigma(const LegParams& leg, const I& c3, const I& det) {
  const I L2(leg.a_m(1)), L3(leg.a_m(2));
  const I F = L2 * L2 + I(2.0) * L3 * L3 + I(2.0) * L2 * L3 * c3;
  const I d2 = I(2.0) * abs(det);
  const I rest = F - d2;
  const I root_rest = rest.upper() <= 0.0 ? I(0.0) : sqrt(I(std::max(0.0, rest.lower()), rest.upper()));
  return d2 / (sqrt(F + d2) + root_rest);
}
template <class I>
I sigmaMin(const LegParams& leg, const Trig<I>& t) {
  const I p = planarSigma(leg, t.c3, t.det);
  const I r = abs(t.reach);
  return I(std::min(r.lower(), std::max(0.0, p.lower())), std::min(r.upper(), p.upper()));
}
template <class I>
V<I> J(const Trig<I>& t, const V<I>& x) {
  const I m = t.reach * x[0], n = t.du2 * x[1] + t.du3 * x[2];
  return {t.c1 * n - t.s1 * m, t.c1 * m + t.s1 * n, t.dw2 * x[1] + t.dw3 * x[2]};
}
template <class I>
V<I> Jinv(const Trig<I>& t, const V<I>& v) {
  const I a = t.c1 * v[1] - t.s1 * v[0], b = t.c1 * v[0] + t.s1 * v[1];
  return {a / t.reach, (t.dw3 * b - t.du3 * v[2]) / t.det, (t.du2 * v[2] - t.dw2 * b) / t.det};
}
// d/dt [J(q + t d) b]: the second derivatives of FK contracted with d and b.
template <class I>
V<I> dJ(const LegParams& leg, const Trig<I>& t, const V<I>& d, const V<I>& b) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const I m = t.reach * b[0], n = t.du2 * b[1] + t.du3 * b[2];
  const I dm = (t.du2 * d[1] + t.du3 * d[2]) * b[0];
  const I dn = (t.dw2 * d[1] - L3 * t.c23 * d[2]) * b[1] - L3 * t.c23 * (d[1] + d[2]) * b[2];
  const I dw = ((L2 * t.s2 + L3 * t.s23) * d[1] + L3 * t.s23 * d[2]) * b[1] +
               L3 * t.s23 * (d[1] + d[2]) * b[2];
  return {t.c1 * dn - t.s1 * dm - d[0] * (t.c1 * m + t.s1 * n),
          t.c1 * dm + t.s1 * dn + d[0] * (t.c1 * n - t.s1 * m), dw};
}
// d/ds [dJ at q + s g](d, b): the third derivatives of FK contracted with g, d
// and b, by the product rule on dJ's factors (each one's value and its
// derivative along g; grouped as the search groups them, so that the two
// enclosures agree to rounding).
template <class I>
V<I> d2J(const LegParams& leg, const Trig<I>& t, const V<I>& g, const V<I>& d, const V<I>& b) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const I g23 = g[1] + g[2], d23 = d[1] + d[2];
  // Values.
  const I u = L2 * t.c2 + L3 * t.c23, reach = I(leg.a_m(0)) + u;
  const I du2 = -(L2 * t.s2 + L3 * t.s23), du3 = -(L3 * t.s23), lc = L3 * t.c23;
  const I m = reach * b[0], n = du2 * b[1] + du3 * b[2];
  const I dm = (du2 * d[1] + du3 * d[2]) * b[0];
  const I dn = (-(u * d[1]) - lc * d[2]) * b[1] - lc * (d23 * b[2]);
  // Derivatives along g.
  const I c1p = -(t.s1 * g[0]), s1p = t.c1 * g[0];
  const I s2p = t.c2 * g[1], c2p = -(t.s2 * g[1]), s23p = t.c23 * g23, c23p = -(t.s23 * g23);
  const I up = L2 * c2p + L3 * c23p;  // reach' = u'
  const I du2p = -(L2 * s2p + L3 * s23p), du3p = -(L3 * s23p), lcp = L3 * c23p;
  const I mp = up * b[0], np = du2p * b[1] + du3p * b[2];
  const I dmp = (du2p * d[1] + du3p * d[2]) * b[0];
  const I dnp = (-(up * d[1]) - lcp * d[2]) * b[1] - lcp * (d23 * b[2]);
  const I dwp = ((L2 * s2p + L3 * s23p) * d[1] + (L3 * s23p) * d[2]) * b[1] + (L3 * s23p) * (d23 * b[2]);
  const I xp = (c1p * dn + t.c1 * dnp) - (s1p * dm + t.s1 * dmp) -
               ((c1p * m + t.c1 * mp) + (s1p * n + t.s1 * np)) * d[0];
  const I yp = (c1p * dm + t.c1 * dmp) + (s1p * dn + t.s1 * dnp) +
               ((c1p * n + t.c1 * np) - (s1p * m + t.s1 * mp)) * d[0];
  return {xp, yp, dwp};
}
template <class I>
bool undecided(const I& x) { return !(std::isfinite(x.lower()) && std::isfinite(x.upper())); }

// Two enclosures of one value: their common part (empty, hence not finite, never for sound ones).
template <class I>
I meet(const I& a, const I& b) {
  const double lo = std::max(a.lower(), b.lower()), hi = std::min(a.upper(), b.upper());
  if (!(lo <= hi)) return I(std::numeric_limits<double>::quiet_NaN());
  return I(lo, hi);
}
// sin(x) / x: >= 1 - x^2/6 and >= -0.2173 everywhere, decreasing in |x| on [0, 3].
template <class I>
I sinc(const I& x) {
  const double m = std::max(std::abs(x.lower()), std::abs(x.upper()));
  if (!(m <= 3.0)) return I(-0.2173, 1.0);
  const double mig = zero_in(x) ? 0.0 : std::min(std::abs(x.lower()), std::abs(x.upper()));
  double lo = (I(1.0) - square(I(m)) / I(6.0)).lower();
  if (m > 0.0) lo = std::max(lo, (sin(I(m)) / I(m)).lower());
  const double hi = mig > 0.0 ? std::min(1.0, (sin(I(mig)) / I(mig)).upper()) : 1.0;
  return I(lo, hi);
}
// (FK(q + rho s) - FK(q)) / rho, with cos(x + d) - cos x = -2 sin(x + d/2) sin(d/2),
// sin(x + d) - sin x = 2 cos(x + d/2) sin(d/2), sin(rho s/2) / rho = (s/2) sinc(rho s/2).
template <class I>
V<I> chord(const LegParams& leg, const Trig<I>& t, const V<I>& q, const I& rho, const V<I>& s) {
  const I L2(leg.a_m(1)), L3(leg.a_m(2));
  const I s23 = s[1] + s[2];
  const I t1 = q[0] + leg.theta_offset_rad(0), t2 = q[1] + leg.theta_offset_rad(1);
  const I t23 = t2 + q[2] + leg.theta_offset_rad(2);
  const I half(0.5);
  const I S1 = half * s[0] * sinc(half * rho * s[0]), S2 = half * s[1] * sinc(half * rho * s[1]);
  const I S23 = half * s23 * sinc(half * rho * s23);
  const I m1 = t1 + half * rho * s[0], m2 = t2 + half * rho * s[1], m23 = t23 + half * rho * s23;
  const I dr = I(-2.0) * (L2 * sin(m2) * S2 + L3 * sin(m23) * S23);
  const I t1n = t1 + rho * s[0];
  return {cos(t1n) * dr - t.reach * (I(2.0) * sin(m1) * S1),
          sin(t1n) * dr + t.reach * (I(2.0) * cos(m1) * S1),
          I(-2.0) * (L3 * cos(m23) * S23 + L2 * cos(m2) * S2)};
}
// The control law's J^+ v: the plain inverse above the damping threshold,
// J^T (J J^T + l2 I)^-1 v with l2 = (1 - (sigma/threshold)^2) lambda_max^2
// below it (block-wise: J = [b1 b2 b3] diag(reach, P)), both across it;
// sigma = sigmaMin over the same box.
template <class I>
V<I> lawRates(const DampingParams& d, const Trig<I>& t, const I& sigma, const V<I>& v) {
  const double lo = sigma.lower() * (1.0 - 1e-9), hi = sigma.upper() * (1.0 + 1e-9);
  if (lo >= d.sigma_threshold_m) return Jinv(t, v);
  const I open = I(1.0) - square(I(std::max(0.0, lo), hi) / I(d.sigma_threshold_m));
  const I l2 = I(std::max(0.0, open.lower()), std::max(0.0, open.upper())) * square(I(d.lambda_max_m));
  const I a = t.c1 * v[1] - t.s1 * v[0], b = t.c1 * v[0] + t.s1 * v[1];
  const I den = square(t.det) + l2 * (square(t.du2) + square(t.du3) + square(t.dw2) + square(t.dw3)) +
                square(l2);
  const V<I> damped = {t.reach * a / (square(t.reach) + l2),
                    (t.det * (t.dw3 * b - t.du3 * v[2]) + l2 * (t.du2 * b + t.dw2 * v[2])) / den,
                    (t.det * (t.du2 * v[2] - t.dw2 * b) + l2 * (t.du3 * b + t.dw3 * v[2])) / den};
  if (hi < d.sigma_threshold_m) return damped;
  const V<I> p = Jinv(t, v);
  return {hull(p[0], damped[0]), hull(p[1], damped[1]), hull(p[2], damped[2])};
}

// --- the affine form (docs/verification.md, "The affine form") ------------
// x = x0 + sum_i x_i eps_i + [-err, err], eps_i in [-1, 1] one symbol per box
// coordinate (q, the face's two free coordinates, rho): for every state of the
// box there is one eps with every quantity's exact value in its form.
// The centre and the coefficients are doubles (the search's are intervals):
// every operation computes them in round-to-nearest and adds a bound of its
// rounding errors to err, which is rounded up (docs/verification.md,
// "Checking time"). The values of sin, cos, 1/x, sqrt and sinc and their
// derivatives at the centre come from I, so a second interval library still
// gives its own enclosures of them.
// The next double above x (std::nextafter towards +inf), by one step of its
// bit pattern instead of the library call.
inline double stepUp(double x) {
  if (!(x < std::numeric_limits<double>::infinity())) return x;
  if (x == 0.0) return std::numeric_limits<double>::denorm_min();
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits = x > 0.0 ? bits + 1 : bits - 1;
  std::memcpy(&x, &bits, sizeof bits);
  return x;
}
inline double stepDown(double x) { return -stepUp(-x); }
inline double upSum(double a, double b) { return stepUp(a + b); }
inline double upProduct(double a, double b) { return stepUp(a * b); }
template <class I>
double magnitude(const I& x) { return std::max(std::abs(x.lower()), std::abs(x.upper())); }
template <class I>
double middle(const I& x) { return 0.5 * x.lower() + 0.5 * x.upper(); }

// Rounding bounds (u = 2^-53, round to nearest): a result computed with at most
// a few roundings from terms of magnitudes summing to S (a sum of at most 13
// terms, itself computed in floating point) is within kRoundingRel S of the
// exact one, plus kUnderflow for the absolute error an underflow may add
// (below DBL_MIN a product is off by at most 2^-1075 each).
constexpr double kRoundingRel = 0x1p-49;
constexpr double kUnderflow = std::numeric_limits<double>::min();
// An upper bound of an exact sum of at most 13 nonnegative terms from their
// floating-point sum s (relative error at most 12 u).
inline double sumBound(double s) { return stepUp(s * (1.0 + 0x1p-49)); }
// An upper bound of the exact value of an expression of sums and products of
// nonnegative doubles from its floating-point value v, when no chain of its
// operations rounds more than 40 times: the computed value is at least the
// exact one times (1 - u)^40, and DBL_MIN (kUnderflow, which the caller adds)
// covers what underflow loses.
inline double errorBound(double v) { return stepUp(v * (1.0 + 0x1p-46)); }

template <class I>
struct Aff {
  double x0 = 0.0;
  std::array<double, 6> x{};
  double err = 0.0;
  Aff() = default;
  Aff(double c) : x0(c) {}  // NOLINT(google-explicit-constructor): a constant
  explicit Aff(const I& c) {
    if (c.lower() == c.upper()) {
      x0 = c.lower();
    } else {
      x0 = middle(c);
      err = stepUp(std::max(c.upper() - x0, x0 - c.lower()));
    }
  }
  // sum_i |x_i| as a double (not rounded up: see sumBound).
  double linear() const {
    double s = 0.0;
    for (const double c : x) s += std::abs(c);
    return s;
  }
  double radius() const { return upSum(err, sumBound(linear())); }
  I range() const {
    const double r = radius();
    return I(stepDown(x0 - r), stepUp(x0 + r));
  }
};
// alpha a + beta b + c0 (alpha, beta, c0 doubles), its rounding in err.
template <class I>
Aff<I> combine(double alpha, const Aff<I>& a, double beta, const Aff<I>& b, double c0 = 0.0) {
  Aff<I> r;
  r.x0 = alpha * a.x0 + beta * b.x0 + c0;
  for (int i = 0; i < 6; ++i) r.x[i] = alpha * a.x[i] + beta * b.x[i];
  const double sizes = std::abs(alpha) * (std::abs(a.x0) + a.linear()) +
                       std::abs(beta) * (std::abs(b.x0) + b.linear()) + std::abs(c0);
  r.err = errorBound(std::abs(alpha) * a.err + std::abs(beta) * b.err + kRoundingRel * sizes + kUnderflow);
  return r;
}
template <class I>
Aff<I> operator+(const Aff<I>& a, const Aff<I>& b) { return combine(1.0, a, 1.0, b); }
template <class I>
Aff<I> operator-(const Aff<I>& a) {
  Aff<I> r = a;
  r.x0 = -a.x0;
  for (double& c : r.x) c = -c;
  return r;
}
template <class I>
Aff<I> operator-(const Aff<I>& a, const Aff<I>& b) { return combine(1.0, a, -1.0, b); }
template <class I>
bool exactZero(const Aff<I>& a) {
  if (a.err != 0.0 || a.x0 != 0.0) return false;
  for (const double c : a.x)
    if (c != 0.0) return false;
  return true;
}
// (a0 + La + ea)(b0 + Lb + eb) = a0 b0 + a0 Lb + b0 La + [a0 eb + b0 ea + (La + ea)(Lb + eb)].
template <class I>
Aff<I> operator*(const Aff<I>& a, const Aff<I>& b) {
  Aff<I> r;
  r.x0 = a.x0 * b.x0;
  for (int i = 0; i < 6; ++i) r.x[i] = a.x0 * b.x[i] + b.x0 * a.x[i];
  const double la = a.linear(), lb = b.linear();
  const double ma = std::abs(a.x0), mb = std::abs(b.x0);
  const double sizes = ma * (mb + lb) + mb * la;
  r.err = errorBound(ma * b.err + mb * a.err + (a.err + la) * (b.err + lb) + kRoundingRel * sizes + kUnderflow);
  return r;
}
template <class I>
Aff<I> operator+(const Aff<I>& a, double b) { return combine(1.0, a, 0.0, a, b); }
template <class I>
Aff<I> operator-(const Aff<I>& a, double b) { return combine(1.0, a, 0.0, a, -b); }
template <class I>
Aff<I> operator*(const Aff<I>& a, double b) { return combine(b, a, 0.0, a); }
template <class I>
Aff<I> operator*(double a, const Aff<I>& b) { return combine(a, b, 0.0, b); }
template <class I>
Aff<I>& operator+=(Aff<I>& a, const Aff<I>& b) { return a = a + b; }
// f(a) at the centre m = a.x0: f(m) + f'(m) (a - m) + R, |R| <= f2 (a - m)^2 / 2
// with f2 >= |f''| over a's range and |a - m| <= radius(a); fm, dfm: enclosures
// of f(m), f'(m), used as their midpoints plus their radii.
template <class I>
Aff<I> unary(const Aff<I>& a, const I& fm, const I& dfm, double f2) {
  const Aff<I> value(fm);
  const double d = middle(dfm);
  const double d_radius = stepUp(std::max(dfm.upper() - d, d - dfm.lower()));
  Aff<I> r;
  r.x0 = value.x0;
  for (int i = 0; i < 6; ++i) r.x[i] = d * a.x[i];
  const double la = a.linear();
  const double dist = a.err + la;
  r.err = errorBound(value.err + magnitude(dfm) * a.err + d_radius * la + 0.5 * f2 * (dist * dist) +
                     kRoundingRel * (std::abs(d) * la) + kUnderflow);
  return r;
}
template <class I>
Aff<I> sin(const Aff<I>& a) {
  const I m(a.x0);
  return unary(a, sin(m), cos(m), magnitude(sin(a.range())));
}
template <class I>
Aff<I> cos(const Aff<I>& a) {
  const I m(a.x0);
  return unary(a, cos(m), -sin(m), magnitude(cos(a.range())));
}
template <class I>
Aff<I> square(const Aff<I>& a) { return a * a; }
// 1 / b (f'' = 2 / b^3); not finite where b's range holds 0.
template <class I>
Aff<I> operator/(const Aff<I>& a, const Aff<I>& b) {
  const I range = b.range();
  if (!(range.lower() > 0.0 || range.upper() < 0.0)) return Aff<I>(std::numeric_limits<double>::quiet_NaN());
  const I inv = I(1.0) / I(b.x0);
  const I low(std::min(std::abs(range.lower()), std::abs(range.upper())));
  return a * unary(b, inv, -(inv * inv), (I(2.0) / (low * low * low)).upper());
}
// sqrt(b), b > 0: f'' = -1 / (4 b^(3/2)), largest in magnitude at the range's
// lower end; not finite where that end is not > 0.
template <class I>
Aff<I> sqrt(const Aff<I>& b) {
  const I range = b.range();
  if (!(range.lower() > 0.0)) return Aff<I>(std::numeric_limits<double>::quiet_NaN());
  const I root = sqrt(I(b.x0)), low(range.lower());
  return unary(b, root, I(0.5) / root, (I(0.25) / (low * sqrt(low))).upper());
}
// max(0, x) for x's range [l, u], l < 0 < u: with s = u / (u - l) (any s in
// [0, 1] is sound), s x <= max(0, x) <= s x + max(-s l, (1 - s) u) on [l, u].
template <class I>
Aff<I> positivePart(const Aff<I>& x) {
  const I range = x.range();
  if (range.lower() >= 0.0) return x;
  if (range.upper() <= 0.0) return Aff<I>(0.0);
  const double s = std::min(1.0, std::max(0.0, range.upper() / (range.upper() - range.lower())));
  const double band = std::max((I(-s) * I(range.lower())).upper(), ((I(1.0) - I(s)) * I(range.upper())).upper());
  const double half = upProduct(0.5, band);
  Aff<I> r = combine(s, x, 0.0, x, half);
  r.err = upSum(r.err, half);
  return r;
}
// sinc = int_0^1 cos(x t) dt: |sinc''| <= 1/3; sinc'(m) = (m cos m - sin m) / m^2,
// below |m| = 0.5 by its alternating series -m/3 + m^3/30 - m^5/840 (+- m^7/45360).
template <class I>
I sincSlope(double m) {
  const I x(m);
  if (std::abs(m) >= 0.5) return (x * cos(x) - sin(x)) / square(x);
  const I x2 = square(x);
  const I series = x * (I(-1.0) / I(3.0) + x2 * (I(1.0) / I(30.0) - x2 / I(840.0)));
  const double tail = magnitude(square(x2) * x2 * x / I(45360.0));
  return I(std::nextafter(series.lower() - tail, -1.0), std::nextafter(series.upper() + tail, 1.0));
}
template <class I>
Aff<I> sinc(const Aff<I>& a) {
  return unary(a, sinc(I(a.x0)), sincSlope<I>(a.x0), std::nextafter(1.0 / 3.0, 1.0));
}
template <class I>
bool finiteAll(const I& x) { return !undecided(x); }
template <class I>
bool finiteAll(const Aff<I>& a) {
  if (!std::isfinite(a.x0) || !std::isfinite(a.err)) return false;
  for (const double c : a.x)
    if (!std::isfinite(c)) return false;
  return true;
}
template <class I>
I rangeOf(const Aff<I>& a) { return a.range(); }

// --- the second-order form of the damped law (docs/verification.md) -------
// x = x0 + sum_i x_i eps_i + sum_{1 <= i <= j < 6} x_ij eps_i eps_j + [-err, err]:
// Aff's form plus the products of two symbols other than the first joint's.
// A product of two forms keeps the products of their linear parts there, so
// J^+(q) K c keeps its dependence on q and c together; what Aff puts into err
// for it, |La| |Lb|, is here only the part with the first joint's symbol and
// the third-order terms. The coefficients are doubles, rounding in err as in
// Aff (combine's bounds).
template <class I>
struct SecondAff {
  static constexpr int kPairs = 15;  // (i, j), 1 <= i <= j <= 5, row by row
  double x0 = 0.0;
  std::array<double, 6> x{};
  std::array<double, kPairs> xx{};
  double err = 0.0;
  SecondAff() = default;
  SecondAff(double c) : x0(c) {}  // NOLINT(google-explicit-constructor): a constant
  explicit SecondAff(const I& c) {
    const Aff<I> a(c);
    x0 = a.x0;
    err = a.err;
  }
  double linear() const {
    double s = 0.0;
    for (const double c : x) s += std::abs(c);
    return s;
  }
  double second() const {
    double s = 0.0;
    for (const double c : xx) s += std::abs(c);
    return s;
  }
  // The sums of 21 nonnegative terms: sumBound's 13 terms do not cover them, errorBound's 40 do.
  double radius() const { return upSum(err, errorBound(linear() + second())); }
  I range() const {
    const double r = radius();
    return I(stepDown(x0 - r), stepUp(x0 + r));
  }
};
template <class I>
SecondAff<I> combine(double alpha, const SecondAff<I>& a, double beta, const SecondAff<I>& b, double c0 = 0.0) {
  SecondAff<I> r;
  r.x0 = alpha * a.x0 + beta * b.x0 + c0;
  for (int i = 0; i < 6; ++i) r.x[i] = alpha * a.x[i] + beta * b.x[i];
  for (int i = 0; i < SecondAff<I>::kPairs; ++i) r.xx[i] = alpha * a.xx[i] + beta * b.xx[i];
  const double sizes = std::abs(alpha) * (std::abs(a.x0) + a.linear() + a.second()) +
                       std::abs(beta) * (std::abs(b.x0) + b.linear() + b.second()) + std::abs(c0);
  r.err = errorBound(std::abs(alpha) * a.err + std::abs(beta) * b.err + kRoundingRel * sizes + kUnderflow);
  return r;
}
template <class I>
SecondAff<I> operator+(const SecondAff<I>& a, const SecondAff<I>& b) { return combine(1.0, a, 1.0, b); }
template <class I>
SecondAff<I> operator-(const SecondAff<I>& a) {
  SecondAff<I> r = a;
  r.x0 = -a.x0;
  for (double& c : r.x) c = -c;
  for (double& c : r.xx) c = -c;
  return r;
}
template <class I>
SecondAff<I> operator-(const SecondAff<I>& a, const SecondAff<I>& b) { return combine(1.0, a, -1.0, b); }
template <class I>
bool exactZero(const SecondAff<I>& a) {
  if (a.err != 0.0 || a.x0 != 0.0) return false;
  for (const double c : a.x)
    if (c != 0.0) return false;
  for (const double c : a.xx)
    if (c != 0.0) return false;
  return true;
}
// (a0 + La + Qa + ea)(b0 + Lb + Qb + eb) = a0 b0 + a0 (Lb + Qb) + b0 (La + Qa) + La Lb
// + [a0 eb + b0 ea + La (Qb + eb) + (Qa + ea)(Lb + Qb + eb)]; of La Lb the products
// of symbols 1..5 go to the xx, those with symbol 0, |a_0| lb + |b_0| (la - |a_0|), to err.
template <class I>
SecondAff<I> operator*(const SecondAff<I>& a, const SecondAff<I>& b) {
  SecondAff<I> r;
  r.x0 = a.x0 * b.x0;
  for (int i = 0; i < 6; ++i) r.x[i] = a.x0 * b.x[i] + b.x0 * a.x[i];
  int p = 0;
  for (int i = 1; i < 6; ++i) {
    r.xx[p] = a.x0 * b.xx[p] + b.x0 * a.xx[p] + a.x[i] * b.x[i];
    ++p;
    for (int j = i + 1; j < 6; ++j, ++p) r.xx[p] = a.x0 * b.xx[p] + b.x0 * a.xx[p] + (a.x[i] * b.x[j] + a.x[j] * b.x[i]);
  }
  const double la = a.linear(), lb = b.linear(), qa = a.second(), qb = b.second();
  const double ma = std::abs(a.x0), mb = std::abs(b.x0);
  const double first = std::abs(a.x[0]) * lb + std::abs(b.x[0]) * (la - std::abs(a.x[0]));
  const double sizes = ma * (mb + lb + qb) + mb * (la + qa) + la * lb;
  r.err = errorBound(ma * b.err + mb * a.err + first + la * (qb + b.err) + (qa + a.err) * (lb + qb + b.err) +
                     kRoundingRel * sizes + kUnderflow);
  return r;
}
template <class I>
SecondAff<I> operator+(const SecondAff<I>& a, double b) { return combine(1.0, a, 0.0, a, b); }
template <class I>
SecondAff<I> operator-(const SecondAff<I>& a, double b) { return combine(1.0, a, 0.0, a, -b); }
template <class I>
SecondAff<I> operator*(const SecondAff<I>& a, double b) { return combine(b, a, 0.0, a); }
template <class I>
SecondAff<I> operator*(double a, const SecondAff<I>& b) { return combine(a, b, 0.0, b); }
template <class I>
SecondAff<I>& operator+=(SecondAff<I>& a, const SecondAff<I>& b) { return a = a + b; }
// f(a) by the first-order expansion at m = a.x0, as unary for Aff; the second-order
// part of a - m is carried through f'(m) like the linear one.
template <class I>
SecondAff<I> unary(const SecondAff<I>& a, const I& fm, const I& dfm, double f2) {
  const Aff<I> value(fm);
  const double d = middle(dfm);
  const double d_radius = stepUp(std::max(dfm.upper() - d, d - dfm.lower()));
  SecondAff<I> r;
  r.x0 = value.x0;
  for (int i = 0; i < 6; ++i) r.x[i] = d * a.x[i];
  for (int i = 0; i < SecondAff<I>::kPairs; ++i) r.xx[i] = d * a.xx[i];
  const double spread = a.linear() + a.second();
  const double dist = a.err + spread;
  r.err = errorBound(value.err + magnitude(dfm) * a.err + d_radius * spread + 0.5 * f2 * (dist * dist) +
                     kRoundingRel * (std::abs(d) * spread) + kUnderflow);
  return r;
}
template <class I>
SecondAff<I> sin(const SecondAff<I>& a) {
  const I m(a.x0);
  return unary(a, sin(m), cos(m), magnitude(sin(a.range())));
}
template <class I>
SecondAff<I> cos(const SecondAff<I>& a) {
  const I m(a.x0);
  return unary(a, cos(m), -sin(m), magnitude(cos(a.range())));
}
template <class I>
SecondAff<I> square(const SecondAff<I>& a) { return a * a; }
template <class I>
SecondAff<I> operator/(const SecondAff<I>& a, const SecondAff<I>& b) {
  const I range = b.range();
  if (!(range.lower() > 0.0 || range.upper() < 0.0))
    return SecondAff<I>(std::numeric_limits<double>::quiet_NaN());
  const I inv = I(1.0) / I(b.x0);
  const I low(std::min(std::abs(range.lower()), std::abs(range.upper())));
  return a * unary(b, inv, -(inv * inv), (I(2.0) / (low * low * low)).upper());
}
template <class I>
SecondAff<I> sqrt(const SecondAff<I>& b) {
  const I range = b.range();
  if (!(range.lower() > 0.0)) return SecondAff<I>(std::numeric_limits<double>::quiet_NaN());
  const I root = sqrt(I(b.x0)), low(range.lower());
  return unary(b, root, I(0.5) / root, (I(0.25) / (low * sqrt(low))).upper());
}
template <class I>
SecondAff<I> positivePart(const SecondAff<I>& x) {
  const I range = x.range();
  if (range.lower() >= 0.0) return x;
  if (range.upper() <= 0.0) return SecondAff<I>(0.0);
  const double s = std::min(1.0, std::max(0.0, range.upper() / (range.upper() - range.lower())));
  const double band = std::max((I(-s) * I(range.lower())).upper(), ((I(1.0) - I(s)) * I(range.upper())).upper());
  const double half = upProduct(0.5, band);
  SecondAff<I> r = combine(s, x, 0.0, x, half);
  r.err = upSum(r.err, half);
  return r;
}
template <class I>
SecondAff<I> sinc(const SecondAff<I>& a) {
  return unary(a, sinc(I(a.x0)), sincSlope<I>(a.x0), std::nextafter(1.0 / 3.0, 1.0));
}
template <class I>
bool finiteAll(const SecondAff<I>& a) {
  if (!std::isfinite(a.x0) || !std::isfinite(a.err)) return false;
  for (const double c : a.x)
    if (!std::isfinite(c)) return false;
  for (const double c : a.xx)
    if (!std::isfinite(c)) return false;
  return true;
}
template <class I>
I rangeOf(const SecondAff<I>& a) { return a.range(); }
// The damped law on affine forms (t: the forms, tv: their ranges): sigma =
// min(|reach|, sigma_min(P)) with the signs of reach and det fixed over the box
// and one of the two surely the smaller (else false), l2 = max(0, 1 - (sigma /
// threshold)^2) lambda_max^2 widened below 0 by what the implementation's
// branch slack allows (a box across the threshold: l2 = 0 is the plain inverse,
// so the one formula covers both branches), J^T (J J^T + l2 I)^-1 v block-wise.
template <class I, class T>
bool dampedRates(const LegParams& leg, const DampingParams& d, const Trig<T>& t,
                 const Trig<I>& tv, const V<T>& v, V<T>* rate) {
  if (zero_in(tv.det) || zero_in(tv.reach)) return false;
  const T adet = tv.det.lower() > 0.0 ? t.det : -t.det;
  const T areach = tv.reach.lower() > 0.0 ? t.reach : -t.reach;
  const I L2(leg.a_m(1)), L3(leg.a_m(2));
  const T F = T(L2 * L2 + I(2.0) * L3 * L3) + T(I(2.0) * L2 * L3) * t.c3;
  const T d2 = T(2.0) * adet;
  const T p = d2 / (sqrt(F + d2) + sqrt(F - d2));
  if (!finiteAll(p)) return false;
  const I pr = p.range(), rr = areach.range();
  T sigma;
  const bool by_reach = pr.lower() > rr.upper();
  if (rr.lower() > pr.upper()) {
    sigma = p;
  } else if (by_reach) {
    sigma = areach;
  } else {
    return false;
  }
  const I inverse = I(1.0) / I(d.sigma_threshold_m);
  const T ratio = sigma * T(inverse);
  const I lm2 = square(I(d.lambda_max_m));
  const T open = T(1.0) - ratio * ratio;
  const T slack(I(-((I(2e-9) + I(1e-18)) * lm2).upper(), 0.0));
  const T l2 = positivePart(open) * T(lm2) + slack;
  const T a = t.c1 * v[1] - t.s1 * v[0], b = t.c1 * v[0] + t.s1 * v[1];
  const T frob = square(t.du2) + square(t.du3) + square(t.dw2) + square(t.dw3);
  // Wholly damped (open > 0 on the box): sigma^2 + l2 = lambda_max^2 + sigma^2
  // (1 - lambda_max^2 / threshold^2) exactly, and P's block's determinant
  // (sigma_1^2 + l2)(sigma^2 + l2) with sigma_1^2 = |P|_F^2 - sigma^2 when sigma is P's.
  const bool damped = open.range().lower() > 0.0;
  const T s2 = sigma * sigma;
  const T own = damped ? T(lm2) + s2 * T(I(1.0) - lm2 * square(inverse)) + slack : s2 + l2;
  const T den = by_reach || !damped ? square(t.det) + l2 * frob + square(l2) : (frob - s2 + l2) * own;
  *rate = {t.reach * a / (by_reach ? own : square(t.reach) + l2),
           (t.det * (t.dw3 * b - t.du3 * v[2]) + l2 * (t.du2 * b + t.dw2 * v[2])) / den,
           (t.det * (t.du2 * v[2] - t.dw2 * b) + l2 * (t.du3 * b + t.dw3 * v[2])) / den};
  return finiteAll((*rate)[0]) && finiteAll((*rate)[1]) && finiteAll((*rate)[2]);
}

// w = (FK(q_{k+1}) - FK(q)) / rho over the box on affine forms, by the direct
// form with the plain inverse at q and every stage point; false where that is
// not every state's map (a stage may be damped or speed-limited, a division
// fails, or without exclude_clamped a joint may reach a limit).
// A moving target: nu = v / rho (intervals, constants of the form) joins every
// stage's law, tau_i nu its error, and w loses h nu.
template <class I, class T>
bool affineChord(const Claim<I>& cl, const V<T>& Q, const V<T>& c, const T& rho,
                 const V<I>* nu, V<T>* w) {
  const LegParams& leg = cl.leg;
  const ControllerParams& k = cl.controller;
  const double threshold = k.damping.sigma_threshold_m * (1.0 + 1e-9);
  const double vmax = k.max_joint_speed_rad_s * (1.0 - 1e-9);
  const auto Kx = [&](const V<T>& x) {
    V<T> r;
    for (int i = 0; i < 3; ++i)
      r[i] = sparseSum<T>([&](int j) { return T(cl.K[i][j]); }, [&](int j) -> const T& { return x[j]; });
    return r;
  };
  const auto rates = [&](const V<T>& x, const V<T>& eps, V<T>* rate) {
    const Trig<T> t = trig(leg, x);
    const Trig<I> tv{rangeOf(t.s1), rangeOf(t.c1), rangeOf(t.s2), rangeOf(t.c2), rangeOf(t.s23),
                     rangeOf(t.c23), rangeOf(t.c3), rangeOf(t.reach), rangeOf(t.du2), rangeOf(t.du3),
                     rangeOf(t.dw2), rangeOf(t.dw3), rangeOf(t.det)};
    V<T> law = Kx(eps);
    if (nu != nullptr) law = law + V<T>{T((*nu)[0]), T((*nu)[1]), T((*nu)[2])};
    if (sigmaMin(leg, tv).lower() >= threshold) {
      *rate = Jinv(t, law);
    } else if (!dampedRates(leg, k.damping, t, tv, law, rate)) {
      return false;
    }
    for (const T& r : *rate) {
      if (!finiteAll(r)) return false;
      const I speed = rho.range() * r.range();
      if (std::isfinite(k.max_joint_speed_rad_s) && !(magnitude(speed) <= vmax)) return false;
    }
    return true;
  };
  const Trig<T> tq = trig(leg, Q);
  const T h(k.dt_s), h2 = T(I(k.dt_s) / I(2.0)), h6 = T(I(k.dt_s) / I(6.0));
  V<T> k1, delta;
  if (!rates(Q, c, &k1)) return false;
  const auto stage = [&](const V<T>& s, const I& tau, V<T>* rate) {
    V<T> eps = c - chord(leg, tq, Q, rho, s);
    if (nu != nullptr) eps = eps + V<T>{T(tau * (*nu)[0]), T(tau * (*nu)[1]), T(tau * (*nu)[2])};
    return rates(Q + rho * s, eps, rate);
  };
  if (k.integrator == Integrator::kRk4) {
    V<T> k2, k3, k4;
    const I hi(k.dt_s), hi2 = hi / 2.0;
    if (!stage(h2 * k1, hi2, &k2) || !stage(h2 * k2, hi2, &k3) || !stage(h * k3, hi, &k4)) return false;
    delta = h6 * (k1 + T(2.0) * (k2 + k3) + k4);
  } else {
    delta = h * k1;
  }
  if (!cl.region.exclude_clamped) {
    for (int j = cl.symmetric ? 1 : 0; j < 3; ++j) {
      const I next = (Q[j] + rho * delta[j]).range();
      if (!(next.upper() <= leg.q_max_rad(j) && next.lower() >= leg.q_min_rad(j))) return false;
    }
  }
  *w = chord(leg, tq, Q, rho, delta);
  if (nu != nullptr) {
    const I hi(k.dt_s);
    *w = *w - V<T>{T(hi * (*nu)[0]), T(hi * (*nu)[1]), T(hi * (*nu)[2])};
  }
  return finiteAll((*w)[0]) && finiteAll((*w)[1]) && finiteAll((*w)[2]);
}

// N' = c^T T c + S, S = 2 c^T Z R - R^T K R with R = w - M c as an affine form
// over the box (rho: its range cut at the ball); NaN where the form does not apply.
// T: Aff<I>, or SecondAff<I> for the second-order form of the damped law.
template <class I, class T = Aff<I>>
I affineDecrease(const Claim<I>& cl, const Coords& lo, const Coords& hi, int face, const I& rho,
                 const V<I>& c_iv, const V<I>* nu) {
  const auto variable = [](const I& range, int i) {
    const double mid = middle(range);
    T a(mid);
    // A coordinate of width 0 (the first joint under the rotation symmetry) is
    // the constant mid exactly: its symbol stays exactly 0 rather than a
    // denormal coefficient that every operation would carry (and round).
    if (range.lower() == range.upper()) return a;
    a.x[i] = stepUp(std::max(range.upper() - mid, mid - range.lower()));
    return a;
  };
  V<T> Q, c;
  for (int i = 0, free = 3; i < 3; ++i) {
    Q[i] = variable(I(lo[i], hi[i]), i);
    if (i == face / 2) {
      c[i] = T(c_iv[i]);
    } else {
      c[i] = variable(I(lo[free], hi[free]), free);
      ++free;
    }
  }
  V<T> w;
  if (!affineChord(cl, Q, c, variable(rho, 5), nu, &w)) return I(std::numeric_limits<double>::quiet_NaN());
  M<T> MT, ZT, KT;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      MT[i][j] = T(cl.Mw[i][j]);
      ZT[i][j] = T(cl.Z[i][j]);
      KT[i][j] = T(cl.K[i][j]);
    }
  const V<T> R = w - MT * c;
  const T S = T(2.0) * dot(c, ZT * R) - dot(R, KT * R);
  if (!finiteAll(S)) return I(std::numeric_limits<double>::quiet_NaN());
  // And N' = c^T (K + K^T) w - w^T K w - G c^T K c whole: where a stage is
  // damped, S holds the damping's share of the linear part, as large as c^T T c.
  M<T> KsT;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      KsT[i][j] = exactZero(cl.K[i][j]) && exactZero(cl.K[j][i]) ? T(0.0) : T(cl.K[i][j] + cl.K[j][i]);
  T whole = dot(c, KsT * w) - dot(w, KT * w);
  if (cl.region.margin != 0.0) whole = whole - T(I(cl.region.margin) * form(cl.K, c_iv));
  const I n = form(cl.T, c_iv) + S.range();
  if (!finiteAll(whole)) return n;
  return meet(n, whole.range());
}

enum class Leaf { kProved, kSigma, kBall, kClamped, kFails };
struct LeafCheck {
  Leaf leaf = Leaf::kFails;
  double bound = 1.0;
};

// The states of a box in the region (docs/verification.md, "The region's σ
// bound"): slices of q2 and q3 on which sigma_min(J(q)) < S everywhere hold
// none, so each end of the two is cut by halves of the width (1/2, 1/4, ...,
// 1/64) wherever the slice is so; a box wholly below S or wholly above is kept.
template <class I>
bool cutToRegion(const Claim<I>& cl, const I& sigma, Coords* lo, Coords* hi) {
  const double S = cl.region.sigma_min_m;
  if (!(S > 0.0) || sigma.lower() >= S || sigma.upper() < S) return false;
  // sigma_min's upper bound is the smaller of |reach|'s and P's (sigmaMin), so
  // a slice is below S where either is. P depends on theta3 alone: on a slice
  // of q2 it is the box's, whose upper bound is >= S (the box is not wholly
  // below S), and only the reach decides; on a slice of q3, theta2 is fixed.
  const LegParams& leg = cl.leg;
  const auto angle = [&](int j, double l, double h) { return I(l, h) + leg.theta_offset_rad(j); };
  const auto reachBelow = [&](const I& c2, const I& t23) {
    return abs(I(leg.a_m(0)) + (leg.a_m(1) * c2 + leg.a_m(2) * cos(t23))).upper() < S;
  };
  I c2_fixed;
  const auto below = [&](const Coords& l, const Coords& h, std::size_t d) {
    const I t2 = angle(1, l[1], h[1]), t3 = angle(2, l[2], h[2]);
    if (d == 1) return reachBelow(cos(t2), t2 + t3);
    if (reachBelow(c2_fixed, t2 + t3)) return true;
    return planarSigma(leg, cos(t3), -((I(leg.a_m(1)) * leg.a_m(2)) * sin(t3))).upper() < S;
  };
  bool cut = false;
  for (const std::size_t d : {std::size_t{1}, std::size_t{2}}) {
    if (d == 2) c2_fixed = cos(angle(1, (*lo)[1], (*hi)[1]));
    for (const bool low_end : {true, false}) {
      double step = (*hi)[d] - (*lo)[d];
      // Where the thinnest slice tried is not cut, no wider one is.
      {
        Coords l = *lo, h = *hi;
        const double thin = std::ldexp(step, -6);
        if (low_end) {
          h[d] = (*lo)[d] + thin;
        } else {
          l[d] = (*hi)[d] - thin;
        }
        if (!(l[d] < h[d]) || !below(l, h, d)) continue;
      }
      for (int k = 0; k < 6; ++k) {
        step *= 0.5;
        Coords l = *lo, h = *hi;
        if (low_end) {
          h[d] = (*lo)[d] + step;
        } else {
          l[d] = (*hi)[d] - step;
        }
        if (!(l[d] < h[d]) || !below(l, h, d)) continue;
        if (low_end) {
          (*lo)[d] = h[d];
        } else {
          (*hi)[d] = l[d];
        }
        cut = true;
      }
    }
  }
  return cut;
}

// The claim on one box: q in [lo, hi]_{0..2}, e = rho c with c on face `face`,
// enclosed over the box cut to the region (cutToRegion).
// `wanted`: the bound the certificate states for the box; the mean-value form
// alone ends the check only when its bound is at most that (else the direct
// form is intersected with it too, as the search does when the mean-value form
// alone does not prove the box: the two interval libraries may take different
// paths on a box whose enclosures are that close).
// `first`: the form the certificate names for the leaf (a hint): it is tried
// first, and the others after it as without a hint, so the leaf is accepted on
// the same terms whatever it names (some form's sound bound reaches `wanted`);
// only the work differs.
template <class I>
LeafCheck enclose(const Claim<I>& cl, const Coords& leaf_lo, const Coords& leaf_hi, int face,
                  double wanted = std::numeric_limits<double>::infinity(), bool affine = true,
                  std::optional<ProofForm> first = std::nullopt, bool cancelling = true) {
  const LegParams& leg = cl.leg;
  const ControllerParams& k = cl.controller;
  LeafCheck out;
  Coords lo = leaf_lo, hi = leaf_hi;
  V<I> c;
  std::size_t free = 3;  // the face's free coordinates, in order
  for (int i = 0; i < 3; ++i) {
    if (i == face / 2) {
      c[i] = I(face % 2 == 0 ? 1.0 : -1.0);
    } else {
      c[i] = I(lo[free], hi[free]);
      ++free;
    }
  }
  // Only rho <= radius / min |c| is in the ball, only rho >= error_min / max |c|
  // in the annulus, and only |u| <= 1 in the velocities' ball.
  const I c2 = square(c[0]) + square(c[1]) + square(c[2]);
  const double rho_max = (I(cl.region.radius_m) / sqrt(I(c2.lower()))).upper();
  if (lo[5] > rho_max || (square(I(lo[5])) * c2).lower() >
                             (I(cl.region.radius_m) * cl.region.radius_m).upper()) {
    out.leaf = Leaf::kBall;
    return out;
  }
  const double error_min = cl.region.error_min_m.value_or(0.0);
  double rho_min = lo[5];
  if (error_min > 0.0) {
    if ((square(I(hi[5])) * c2).upper() < (I(error_min) * error_min).lower()) {
      out.leaf = Leaf::kBall;
      return out;
    }
    rho_min = std::max(rho_min, (I(error_min) / sqrt(I(c2.upper()))).lower());
  }
  const bool moving = cl.region.target_speed_m_s > 0.0;
  V<I> u;
  if (moving) {
    for (int i = 0; i < 3; ++i) u[i] = I(lo[6 + i], hi[6 + i]);
    const I u2 = square(u[0]) + square(u[1]) + square(u[2]);
    if (u2.lower() > 1.0) {
      out.leaf = Leaf::kBall;
      return out;
    }
    // Only |u_j| <= sqrt(1 - sum of the others' smallest squares) is in the ball.
    V<I> least;
    for (int i = 0; i < 3; ++i) least[i] = zero_in(u[i]) ? I(0.0) : square(I(std::min(std::abs(u[i].lower()), std::abs(u[i].upper()))));
    for (int j = 0; j < 3; ++j) {
      const I rest = I(1.0) - least[(j + 1) % 3] - least[(j + 2) % 3];
      if (!(rest.upper() > 0.0)) continue;
      const double bound = sqrt(I(rest.upper())).upper();
      u[j] = I(std::max(u[j].lower(), -bound), std::min(u[j].upper(), bound));
    }
  }
  if (rho_min > std::min(hi[5], rho_max)) {  // below error_min / |c| for every c of the box
    out.leaf = Leaf::kBall;
    return out;
  }
  const I rho(rho_min, std::min(hi[5], rho_max));
  // nu = v / rho, with no terms at all for a fixed target (a zero would still round).
  V<I> nu_value;
  if (moving) nu_value = (I(cl.region.target_speed_m_s) / rho) * u;
  const V<I>* nu = moving ? &nu_value : nullptr;
  const auto law = [&](const V<I>& eps) { return nu ? *nu + cl.K * eps : cl.K * eps; };
  // The cut changes q2 and q3 only, so the checks above hold for the cut box;
  // the leaf's trigonometry stays where the cut leaves the box whole.
  const auto jointBox = [&] { return V<I>{I(lo[0], hi[0]), I(lo[1], hi[1]), I(lo[2], hi[2])}; };
  V<I> Q = jointBox();
  Trig<I> tq = trig(leg, Q);
  I sigma_q = sigmaMin(leg, tq);
  if (cutToRegion(cl, sigma_q, &lo, &hi)) {
    Q = jointBox();
    tq = trig(leg, Q);
    sigma_q = sigmaMin(leg, tq);
  }
  if (cl.region.sigma_min_m > 0.0 && sigma_q.upper() < cl.region.sigma_min_m) {
    out.leaf = Leaf::kSigma;
    return out;
  }
  const double threshold = k.damping.sigma_threshold_m * (1.0 + 1e-9);
  const double vmax = k.max_joint_speed_rad_s * (1.0 - 1e-9);
  const I h(k.dt_s), h2 = h / 2.0, h6 = h / 6.0, unit(0.0, 1.0);
  const bool rk4 = k.integrator == Integrator::kRk4;
  const auto finite = [](const V<I>& x) { return !undecided(x[0]) && !undecided(x[1]) && !undecided(x[2]); };
  const auto tooFast = [&](const V<I>& rate) {
    return std::isfinite(k.max_joint_speed_rad_s) && !(mag(rho * rate) <= vmax);
  };
  const bool plain_at_q = sigma_q.lower() >= threshold;
  const V<I> k1 = lawRates(k.damping, tq, sigma_q, law(c));
  if (!finite(k1) || tooFast(k1)) return out;

  // The affine form: tried first where the certificate names it, or without a
  // name where the law may be damped at q (the mean-value form does not apply
  // there and the direct form alone rarely proves a leaf; the search's bound for
  // a leaf the affine form proves is the affine form's); else after the others
  // where they do not reach the bound. First only for a leaf stated proved (a
  // finite `wanted`): an exclusion is decided below.
  bool affine_tried = false;
  const auto affineProves = [&] {
    affine_tried = true;
    const I n = affineDecrease(cl, lo, hi, face, rho, c, nu);
    const I v = form(cl.K, c);
    if (undecided(n) || undecided(v) || !(n.lower() > 0.0) || !(v.lower() > 0.0)) return;
    const double bound = (I(1.0) - I(cl.region.margin) - I(n.lower()) / I(v.upper())).upper();
    out.bound = out.leaf == Leaf::kProved ? std::min(out.bound, bound) : bound;
    out.leaf = Leaf::kProved;
  };

  // The second-order form of the damped law: first where the certificate names
  // it, else last, after every other form has left the leaf open.
  bool second_tried = false;
  const auto secondOrderProves = [&] {
    second_tried = true;
    const I n = affineDecrease<I, SecondAff<I>>(cl, lo, hi, face, rho, c, nu);
    const I v = form(cl.K, c);
    if (undecided(n) || undecided(v) || !(n.lower() > 0.0) || !(v.lower() > 0.0)) return;
    const double bound = (I(1.0) - I(cl.region.margin) - I(n.lower()) / I(v.upper())).upper();
    out.bound = out.leaf == Leaf::kProved ? std::min(out.bound, bound) : bound;
    out.leaf = Leaf::kProved;
  };

  const bool stated_proved = wanted < std::numeric_limits<double>::infinity();
  if (affine && stated_proved && first == ProofForm::kSecondOrder) {
    secondOrderProves();
    if (out.leaf == Leaf::kProved && out.bound <= wanted + 1e-9) return out;
  }
  const bool affine_first = first ? *first == ProofForm::kAffine : !plain_at_q;
  if (affine && affine_first && stated_proved) {
    affineProves();
    if (out.leaf == Leaf::kProved && out.bound <= wanted + 1e-9) return out;
  }

  // The mean-value form, when the plain inverse holds at q and every stage:
  // every point of the step lies in B = Q + G, G the hull of 0 and the stage
  // displacements (one-sided where a joint moves one way). Each displacement
  // is checked to lie in G before the next stage uses B.
  V<I> r2, r3, r4, D2, D3, D4, bk2, bk3, bk4, bdelta, G;
  Trig<I> tb, ts2, ts3, ts4;  // over B and over the stage points Q + D_i
  bool b_ok = false;
  // A moving target (docs/verification.md, "A moving target"): the joint
  // rates rho k_i = J(q_i)^-1 (V u + K (rho A_i c + rho r_i)) hold rho once,
  // where rho k_i holds it twice (nu = V u / rho); each is met with rho k_i.
  const auto both3 = [](const V<I>& x, const V<I>& y) -> V<I> {
    return {meet(x[0], y[0]), meet(x[1], y[1]), meet(x[2], y[2])};
  };
  V<I> Vu, p1, bstep;
  if (plain_at_q) {
    if (moving) {  // the plain inverse at q, as k1's
      Vu = I(cl.region.target_speed_m_s) * u;
      p1 = both3(rho * k1, Jinv(tq, Vu + cl.K * (rho * c)));
    }
    // Euler's one displacement is h rho k1 itself: G is made 1e-12 longer so that
    // rounding the same product in another order cannot put it outside G (which
    // would grow G by a quarter and loosen the bound below the search's).
    for (int j = 0; j < 3; ++j)
      G[j] = moving ? hull(I(0.0), (rk4 ? I(0.0, 1.25) : I(0.0, 1.0 + 1e-12)) * h * p1[j])
                    : hull(I(0.0), (rk4 ? I(0.0, 1.25) : I(0.0, 1.0 + 1e-12)) * (h * rho) * k1[j]);
    const auto inG = [&](const V<I>& D) {
      return subset(D[0], G[0]) && subset(D[1], G[1]) && subset(D[2], G[2]);
    };
    const auto grow = [&](const V<I>& D) {
      for (int j = 0; j < 3; ++j) {
        const I H = hull(G[j], D[j]);
        const double pad = 0.25 * width(H);
        G[j] = I(H.lower() < G[j].lower() ? H.lower() - pad : G[j].lower(),
                 H.upper() > G[j].upper() ? H.upper() + pad : G[j].upper());
      }
    };
    // With `p`: rho times the rate too, from V u + K (rho A_i c + rho r_i) = rho_ae.
    const auto plain = [&](const V<I>& D, const V<I>& eps, V<I>* rate, Trig<I>* ts,
                           const V<I>* rho_ae = nullptr, V<I>* p = nullptr) {
      *ts = trig(leg, Q + D);
      if (!(sigmaMin(leg, *ts).lower() >= threshold)) return false;
      *rate = Jinv(*ts, law(eps));
      if (p != nullptr) *p = both3(rho * *rate, Jinv(*ts, Vu + cl.K * *rho_ae));
      return finite(*rate);
    };
    bool applies = true;
    for (int growth = 0; growth <= 6 && applies && !b_ok; ++growth) {
      tb = trig(leg, Q + G);
      if (rk4 && moving) {
        V<I> p2, p3, p4;
        D2 = h2 * p1;
        if (!inG(D2)) { grow(D2); continue; }
        r2 = (-h2) * dJ(leg, tb, I(0.5) * D2, k1);
        const V<I> q2 = (-h2) * dJ(leg, tb, I(0.5) * D2, p1);  // rho r2
        const V<I> e2 = rho * (cl.A2 * c) + q2;
        if (!(applies = plain(D2, cl.A2 * c + r2, &bk2, &ts2, &e2, &p2))) break;
        D3 = h2 * p2;
        if (!inG(D3)) { grow(D3); continue; }
        r3 = (-h2) * (cl.K * r2 + dJ(leg, tb, unit * D3 - D2, bk2));
        const V<I> q3 = (-h2) * (cl.K * q2 + dJ(leg, tb, unit * D3 - D2, p2));
        const V<I> e3 = rho * (cl.A3 * c) + q3;
        if (!(applies = plain(D3, cl.A3 * c + r3, &bk3, &ts3, &e3, &p3))) break;
        D4 = h * p3;
        if (!inG(D4)) { grow(D4); continue; }
        r4 = (-h) * (cl.K * r3 + dJ(leg, tb, unit * D4 - D3, bk3));
        const V<I> q4 = (-h) * (cl.K * q3 + dJ(leg, tb, unit * D4 - D3, p3));
        const V<I> e4 = rho * (cl.A4 * c) + q4;
        if (!(applies = plain(D4, cl.A4 * c + r4, &bk4, &ts4, &e4, &p4))) break;
        bdelta = h6 * (k1 + I(2.0) * (bk2 + bk3) + bk4);
        bstep = both3(rho * bdelta, h6 * (p1 + I(2.0) * (p2 + p3) + p4));
      } else if (rk4) {
        D2 = (h2 * rho) * k1;
        if (!inG(D2)) { grow(D2); continue; }
        r2 = (-h2) * dJ(leg, tb, I(0.5) * D2, k1);
        if (!(applies = plain(D2, cl.A2 * c + r2, &bk2, &ts2))) break;
        D3 = (h2 * rho) * bk2;
        if (!inG(D3)) { grow(D3); continue; }
        r3 = (-h2) * (cl.K * r2 + dJ(leg, tb, unit * D3 - D2, bk2));
        if (!(applies = plain(D3, cl.A3 * c + r3, &bk3, &ts3))) break;
        D4 = (h * rho) * bk3;
        if (!inG(D4)) { grow(D4); continue; }
        r4 = (-h) * (cl.K * r3 + dJ(leg, tb, unit * D4 - D3, bk3));
        if (!(applies = plain(D4, cl.A4 * c + r4, &bk4, &ts4))) break;
        bdelta = h6 * (k1 + I(2.0) * (bk2 + bk3) + bk4);
      } else {
        bdelta = h * k1;
        if (moving) bstep = both3(rho * bdelta, h * p1);
      }
      const V<I> reached = moving ? bstep : rho * bdelta;
      if (!inG(reached)) { grow(reached); continue; }
      b_ok = true;
    }
  }

  // The clamp: q_next - q = theta (rho delta), theta in [0, 1] on the joints
  // that may pass a limit (with exclude_clamped: a box whose every step does is outside).
  V<I> blocked, seg;
  const auto clampOf = [&](const V<I>& delta) {
    bool excluded = false;
    for (int j = 0; j < 3; ++j) {
      const I next = Q[j] + rho * delta[j];
      // Held at one reading by the symmetry, the first joint has no limit to reach.
      const bool free = cl.symmetric && j == 0;
      const bool certainly = !free && (next.lower() > leg.q_max_rad(j) || next.upper() < leg.q_min_rad(j));
      const bool possibly = !free && (next.upper() > leg.q_max_rad(j) || next.lower() < leg.q_min_rad(j));
      excluded = excluded || (cl.region.exclude_clamped && certainly);
      const bool acts = !cl.region.exclude_clamped && possibly;
      blocked[j] = acts ? unit : I(0.0);
      seg[j] = acts ? hull(I(0.0), delta[j]) : delta[j];
    }
    return excluded;
  };
  const auto meanValue = [&](const V<I>& delta) {
    V<I> step = rho * seg;
    if (moving)  // seg is delta, or hull(0, delta) where a clamp may act
      for (int j = 0; j < 3; ++j)
        step[j] = meet(step[j], blocked[j].upper() > 0.0 ? hull(I(0.0), bstep[j]) : bstep[j]);
    const V<I> all = unit * step;
    V<I> R = rk4 ? h6 * (cl.K * (I(2.0) * (r2 + r3) + r4) + dJ(leg, tb, I(0.5) * step, k1) +
                      I(2.0) * (dJ(leg, tb, all - D2, bk2) + dJ(leg, tb, all - D3, bk3)) +
                      dJ(leg, tb, all - D4, bk4))
              : h * dJ(leg, tb, I(0.5) * step, k1);
    return R - J(tb, {blocked[0] * delta[0], blocked[1] * delta[1], blocked[2] * delta[2]});
  };
  const auto proves = [&](const V<I>& R) {
    const I n = form(cl.T, c) + I(2.0) * dot(c, cl.Z * R) - dot(R, cl.K * R);
    const I v = form(cl.K, c);
    if (undecided(n) || undecided(v) || !(n.lower() > 0.0) || !(v.lower() > 0.0)) return false;
    const double bound = (I(1.0) - I(cl.region.margin) - I(n.lower()) / I(v.upper())).upper();
    out.bound = out.leaf == Leaf::kProved ? std::min(out.bound, bound) : bound;
    out.leaf = Leaf::kProved;
    return true;
  };
  // RK4's cancelling form (docs/verification.md, "The cancelling form"): with
  // J_i = J(q + D_i), the stage curvatures Gamma_i = (int_0^1 J(q + s D_i) ds -
  // J_{i-1}) k_{i-1} and Phi_i = (int_0^1 J(q + s rho delta) ds - J_i) k_i,
  // R = sum Gm[i] Gamma_{i+2} + (h/6) (Phi_1 + 2 Phi_2 + 2 Phi_3 + Phi_4); each
  // Jacobian difference is dJ at Q (H at q) plus a third-derivative remainder,
  // and the dJ terms are gathered over b = (k1, k2 - k1, k3 - k1, k4 - k1) into
  // Cq (makeClaim). Sound for every state of the leaf with no clamp acting,
  // when the stages above hold (every point in B). A moving target's nu cancels
  // in every identity used (J_i k_i = nu + K eps_i, sum of the weights h): it is
  // in the rates only, and rho k1 and the step come from p1 and bstep.
  const auto meet3 = [](const V<I>& x, const V<I>& y) -> V<I> { return {meet(x[0], y[0]), meet(x[1], y[1]), meet(x[2], y[2])}; };
  const auto cancellingR = [&]() -> std::optional<V<I>> {
    const I sixth = I(1.0) / I(6.0), quarter(0.25), halfi(0.5);
    // int_0^1 (J(q + s v) - J(q + u) - H(q)[s v - u]) k ds, whose integrand is
    // T(xi)[u + t (s v - u), s v - u] k over t, a point xi of B: the pairs [u, v],
    // [u, u], [v, v], [v, u] with the weights (1 - t) s, -(1 - t), t s^2, -t s
    // (integrals 1/4, -1/2, 1/6, -1/4; T symmetric, so [v, u] is enclosed by [u, v]).
    const auto rest = [&](const V<I>* u, const V<I>& v, const V<I>& kk) {
      const V<I> vv = sixth * d2J(leg, tb, v, v, kk);
      if (u == nullptr) return vv;
      const V<I> uv = d2J(leg, tb, *u, v, kk);
      return vv - halfi * d2J(leg, tb, *u, *u, kk) + quarter * (uv - uv);
    };
    const std::array<I, 3> tau = {h2, h2, h};
    const std::array<const V<I>*, 3> Ds = {&D2, &D3, &D4}, bks = {&bk2, &bk3, &bk4}, rms = {&r2, &r3, &r4};
    const std::array<const Trig<I>*, 3> tss = {&ts2, &ts3, &ts4};
    std::array<V<I>, 4> bb;
    std::array<V<I>, 3> kn;      // k_2..k_4, narrowed
    bb[0] = k1;
    V<I> r_prev;
    for (int i = 0; i < 3; ++i) {
      const V<I>& kp = i == 0 ? k1 : kn[i - 1];
      const V<I>* before = i == 0 ? nullptr : Ds[i - 1];
      const V<I> arm = i == 0 ? halfi * *Ds[i] : halfi * *Ds[i] - *before;
      const V<I> gamma = dJ(leg, tq, arm, kp) + rest(before, *Ds[i], kp);
      const V<I> ri = meet3(-tau[i] * (i == 0 ? gamma : cl.K * r_prev + gamma), *rms[i]);
      r_prev = ri;
      // k_i - k1 = J_i^-1 [K (Em c + r_i) - (J_i - J(q)) k1], the last dJ at Q[D_i] k1
      // plus (1/2) T(B)[D_i, D_i] k1.
      const V<I> bend = dJ(leg, tq, *Ds[i], k1) + halfi * d2J(leg, tb, *Ds[i], *Ds[i], k1);
      const V<I> small = Jinv(*tss[i], cl.K * (cl.Em[i] * c + ri) - bend);
      const V<I> diff = *bks[i] - k1;
      for (int j = 0; j < 3; ++j) bb[i + 1][j] = undecided(small[j]) ? diff[j] : meet(small[j], diff[j]);
      kn[i] = meet3(*bks[i], k1 + bb[i + 1]);
    }
    V<I> R = {I(0.0), I(0.0), I(0.0)};
    for (int x = 0; x < 4; ++x)
      for (int y = x; y < 4; ++y) {
        bool zero = true;
        for (const auto& row : cl.Cq[x][y])
          for (const I& e : row) zero = zero && exactZero(e);
        if (!zero) R = R + cl.Cq[x][y] * dJ(leg, tq, x == 0 && moving ? p1 : rho * bb[x], bb[y]);
      }
    R = R + cl.Gm[0] * rest(nullptr, D2, k1) + cl.Gm[1] * rest(&D2, D3, kn[0]) + cl.Gm[2] * rest(&D3, D4, kn[1]);
    const V<I> full = moving ? bstep : rho * bdelta;
    R = R + h6 * (rest(nullptr, full, k1) + I(2.0) * (rest(&D2, full, kn[0]) + rest(&D3, full, kn[1])) +
                  rest(&D4, full, kn[2]));
    if (!finite(R)) return std::nullopt;
    return R;
  };
  const bool b_fast = rk4 && b_ok && (tooFast(bk2) || tooFast(bk3) || tooFast(bk4));
  std::optional<V<I>> R_cancel;
  if (b_ok && !b_fast) {
    if (clampOf(bdelta)) {
      out.leaf = Leaf::kClamped;
      return out;
    }
    const V<I> R_mv = meanValue(bdelta);
    if (proves(R_mv) && out.bound <= wanted + 1e-9) return out;
    const bool no_clamp = exactZero(blocked[0]) && exactZero(blocked[1]) && exactZero(blocked[2]);
    if (cancelling && rk4 && no_clamp) {
      R_cancel = cancellingR();
      if (R_cancel && proves(meet3(R_mv, *R_cancel)) && out.bound <= wanted + 1e-9) return out;
    }
  }

  // The direct form: stage errors c - (FK(q + rho s_i) - FK(q)) / rho, rates by
  // the control law as implemented (damped or not).
  V<I> ak2, ak3, ak4, adelta;
  bool a_ok = true;
  const auto stage = [&](const V<I>& si, const I& tau, V<I>* rate) {
    const Trig<I> ts = trig(leg, Q + rho * si);
    const V<I> eps = c - chord(leg, tq, Q, rho, si);
    *rate = lawRates(k.damping, ts, sigmaMin(leg, ts), law(nu ? eps + tau * *nu : eps));
    return finite(*rate);
  };
  if (rk4) {
    a_ok = stage(h2 * k1, h2, &ak2) && stage(h2 * ak2, h2, &ak3) && stage(h * ak3, h, &ak4);
    if (a_ok) adelta = h6 * (k1 + I(2.0) * (ak2 + ak3) + ak4);
  } else {
    adelta = h * k1;
  }
  if (!a_ok && !b_ok) return out;
  const auto both = [&](const V<I>& x, const V<I>& y) -> V<I> {
    if (!a_ok) return y;
    if (!b_ok) return x;
    return {meet(x[0], y[0]), meet(x[1], y[1]), meet(x[2], y[2])};
  };
  const V<I> delta = both(adelta, bdelta);
  if (rk4 && (tooFast(both(ak2, bk2)) || tooFast(both(ak3, bk3)) || tooFast(both(ak4, bk4)))) return out;
  if (clampOf(delta)) {
    if (out.leaf != Leaf::kProved) out.leaf = Leaf::kClamped;  // proved stays proved: sound either way
    return out;
  }
  V<I> R;
  if (a_ok) R = (nu ? chord(leg, tq, Q, rho, seg) - h * *nu : chord(leg, tq, Q, rho, seg)) - cl.Mw * c;
  if (b_ok) R = a_ok ? both(R, meanValue(delta)) : meanValue(delta);
  if (R_cancel) R = meet3(R, *R_cancel);
  proves(R);
  if (affine && !affine_tried && (out.leaf != Leaf::kProved || out.bound > wanted + 1e-9)) affineProves();
  if (affine && !second_tried && stated_proved &&
      (out.leaf != Leaf::kProved || out.bound > wanted + 1e-9))
    secondOrderProves();
  return out;
}

template <class I>
Claim<I> makeClaim(const LegParams& leg, const ControllerParams& controller,
                const CertifyRegion& region) {
  Claim<I> cl;
  cl.leg = leg;
  cl.controller = controller;
  cl.region = region;
  M<I> Id, Zero;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      cl.K[i][j] = I(controller.K(i, j));
      Id[i][j] = I(i == j ? 1.0 : 0.0);
      Zero[i][j] = I(0.0);
    }
  const I h(controller.dt_s);
  if (controller.integrator == Integrator::kEuler) {
    cl.Mw = lin(Zero, h, cl.K);
  } else {
    cl.A2 = lin(Id, -(h / 2.0), cl.K);
    cl.A3 = lin(Id, -(h / 2.0), cl.K * cl.A2);
    cl.A4 = lin(Id, -h, cl.K * cl.A3);
    cl.Mw = lin(Zero, h / 6.0, cl.K * lin(lin(lin(Id, I(2.0), cl.A2), I(2.0), cl.A3), I(1.0), cl.A4));
  }
  M<I> MtK;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      MtK[i][j] = sparseSum<I>([&](int k) { return exactZero(cl.K[k][j]) ? I(0.0) : cl.Mw[k][i]; },
                               [&](int k) -> const I& { return cl.K[k][j]; });
  cl.T = lin(lin(lin(Zero, I(2.0), cl.K * cl.Mw), I(-1.0), MtK * cl.Mw), -I(region.margin), cl.K);
  cl.Z = lin(cl.K, I(-1.0), MtK);
  if (controller.integrator == Integrator::kRk4) {
    // The cancelling form's coefficients, in closed form: r_2 = -(h/2) Gamma_2,
    // r_3 = -(h/2) (K r_2 + Gamma_3), r_4 = -h (K r_3 + Gamma_4) and R's share
    // (h/6) K (2 r_2 + 2 r_3 + r_4) give Gm[2] = -(h^2/6) K, Gm[1] = Gm[2] +
    // (h^3/12) K^2, Gm[0] = Gm[1] - (h^4/24) K^3.
    const M<I> K2 = cl.K * cl.K, K3 = K2 * cl.K;
    cl.Gm[2] = lin(Zero, -(h * h / I(6.0)), cl.K);
    cl.Gm[1] = lin(cl.Gm[2], h * h * h / I(12.0), K2);
    cl.Gm[0] = lin(cl.Gm[1], -(h * h * h * h / I(24.0)), K3);
    cl.Em[0] = lin(Zero, -(h / 2.0), cl.K);
    cl.Em[1] = lin(Zero, -(h / 2.0), cl.K * cl.A2);
    cl.Em[2] = lin(Zero, -h, cl.K * cl.A3);
    // Each Jacobian difference's H(q) term H[a] b with a / rho and b in the basis
    // (k1, k2 - k1, k3 - k1, k4 - k1): a = D_i / 2 - D_{i-1} for Gamma_i
    // (D_2 = (h/2) k1, D_3 = (h/2) k2, D_4 = h k3) and a = delta / 2 - D_i for
    // Phi_i, delta = (h/6) (k1 + 2 k2 + 2 k3 + k4).
    const I o(1.0), z(0.0), h4 = h / I(4.0), h6i = h / I(6.0), h12 = h / I(12.0), h3 = h / I(3.0);
    struct Part {
      M<I> m;
      std::array<I, 4> a, b;
    };
    const std::array<Part, 7> parts = {{
        {cl.Gm[0], {h4, z, z, z}, {o, z, z, z}},
        {cl.Gm[1], {-h4, h4, z, z}, {o, o, z, z}},
        {cl.Gm[2], {z, -(h / 2.0), h / 2.0, z}, {o, z, o, z}},
        {lin(Zero, h6i, Id), {h / 2.0, h6i, h6i, h12}, {o, z, z, z}},
        {lin(Zero, h3, Id), {z, h6i, h6i, h12}, {o, o, z, z}},
        {lin(Zero, h3, Id), {z, -h3, h6i, h12}, {o, z, o, z}},
        {lin(Zero, h6i, Id), {-(h / 2.0), h6i, -(I(5.0) * h6i), h12}, {o, z, z, o}},
    }};
    for (int x = 0; x < 4; ++x)
      for (int y = x; y < 4; ++y) {
        cl.Cq[x][y] = Zero;
        for (const Part& pt : parts) {
          const I f = x == y ? pt.a[x] * pt.b[x] : pt.a[x] * pt.b[y] + pt.a[y] * pt.b[x];
          if (!exactZero(f)) cl.Cq[x][y] = lin(cl.Cq[x][y], f, pt.m);
        }
      }
  }
  return cl;
}

inline json vec(const Eigen::Vector3d& v) { return json::array({v(0), v(1), v(2)}); }

inline json legJson(const LegParams& leg) {
  json limits = json::array();
  for (int i = 0; i < 3; ++i) limits.push_back(json::array({leg.q_min_rad(i), leg.q_max_rad(i)}));
  return {{"a", vec(leg.a_m)}, {"joint_limits", limits}, {"theta_offset", vec(leg.theta_offset_rad)}};
}

inline json controllerJson(const ControllerParams& c) {
  json K = json::array();
  for (int i = 0; i < 3; ++i) K.push_back(json::array({c.K(i, 0), c.K(i, 1), c.K(i, 2)}));
  return {{"K", K},
          {"integrator", integratorName(c.integrator)},
          {"damping",
           {{"sigma_threshold", c.damping.sigma_threshold_m}, {"lambda_max", c.damping.lambda_max_m}}},
          {"max_joint_speed", std::isfinite(c.max_joint_speed_rad_s) ? json(c.max_joint_speed_rad_s)
                                                                      : json(nullptr)}};
}


// One leaf of a certificate's tree: its line, its box (rebuilt from the
// splits) and what the certificate says of it.
struct CertificateLeaf {
  int line = 0;
  int face = 0;
  Coords lo{}, hi{};
  Leaf stated = Leaf::kFails;  // kProved, or the exclusion the line names
  double bound = 0.0;          // kProved: the line's bound B
  std::optional<ProofForm> hint;  // kProved: the form the line names, if any
};

inline const char* exclusionName(Leaf leaf) {
  return leaf == Leaf::kSigma ? "sigma" : leaf == Leaf::kBall ? "ball" : "clamped";
}

// Empty when the claim's enclosure confirms what the certificate says of the
// leaf, else why not: a proved leaf must be proved with a bound not above the
// leaf's by more than 1e-9 (and below 1 - margin), an excluded one must be
// outside the region for the reason it names.
template <class I>
std::string checkLeaf(const Claim<I>& claim, const CertificateLeaf& leaf) {
  if (leaf.stated == Leaf::kProved) {
    const LeafCheck found = enclose(claim, leaf.lo, leaf.hi, leaf.face, leaf.bound, true, leaf.hint);
    // No state of the box in the region (sigma_min < S wherever cutToRegion
    // left it): the claim holds on it whatever the bound.
    if (found.leaf == Leaf::kSigma && leaf.bound < 1.0 - claim.region.margin) return "";
    if (found.leaf != Leaf::kProved) return "the enclosure does not prove this box";
    if (!(leaf.bound < 1.0 - claim.region.margin) || leaf.bound < found.bound - 1e-9)
      return "leaf bound " + formatNumber(leaf.bound) + " is below the enclosure's " +
             formatNumber(found.bound) + " or not below 1 - margin";
    return "";
  }
  const LeafCheck found = enclose(claim, leaf.lo, leaf.hi, leaf.face);
  if (found.leaf != leaf.stated)
    return std::string("the box is not outside the region (") + exclusionName(leaf.stated) + ")";
  return "";
}

// The certificate's first two lines: the claim (its region, leaf count, worst
// bound and dt in `check`), checked against the leg file's leg and controller.
struct CertificateClaim {
  CertificateCheck check;  // leaves and worst_bound as the header states them
  ControllerParams controller;  // the leg file's, with the certificate's dt
  std::size_t tree_offset = 0;  // where the tree's first line starts in the text
};

// The text's lines as std::getline reads them (split at '\n'; no line after a final '\n').
class Lines {
 public:
  explicit Lines(std::string_view text, std::size_t offset = 0, int number = 0)
      : text_(text), pos_(offset), number_(number) {}
  // A stop point per line (docs/python.md, Ctrl-C): every box of the tree is one.
  bool next(std::string_view* line) {
    throwIfStopRequested();
    if (pos_ >= text_.size()) return false;
    const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
    *line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  int number() const { return number_; }
  std::size_t offset() const { return pos_; }

 private:
  std::string_view text_;
  std::size_t pos_;
  int number_;
};

inline CertificateClaim readClaim(const LegParams& leg, const ControllerParams& controller,
                                  std::string_view text) {
  Lines lines(text);
  std::string_view line;
  if (!lines.next(&line) || line != kCertificateMagic)
    throw CertificateError(1, std::string("expected the first line '") + kCertificateMagic + "'");
  if (!lines.next(&line)) throw CertificateError(2, "expected the claim (a JSON object)");
  CertificateClaim out;
  CertificateCheck& result = out.check;
  ControllerParams claimed = controller;
  try {
    const json header = json::parse(line);
    const json& ctl = header.at("controller");
    claimed.dt_s = ctl.at("dt").get<double>();
    const json& r = header.at("region");
    result.region.radius_m = r.at("radius").get<double>();
    result.region.sigma_min_m = r.at("sigma_min").get<double>();
    result.region.margin = r.at("margin").get<double>();
    result.region.exclude_clamped = r.at("exclude_clamped").get<bool>();
    // A moving target's keys (a fixed target's certificate, of the first
    // format, has none: target_speed 0, error_min 0).
    result.region.target_speed_m_s = r.contains("target_speed") ? r.at("target_speed").get<double>() : 0.0;
    result.region.error_min_m = r.contains("error_min") ? r.at("error_min").get<double>() : 0.0;
    if (result.region.target_speed_m_s > 0.0 && !r.contains("error_min"))
      throw CertificateError(2, "a moving target's claim without error_min");
    result.rotation_symmetry = header.contains("rotation_symmetry") && header.at("rotation_symmetry").get<bool>();
    result.mirror_symmetry = header.contains("mirror_symmetry") && header.at("mirror_symmetry").get<bool>();
    // A count read as an integer: a float such as 1e300 does not convert to
    // long (undefined behaviour), and a negative one is no count.
    const json& leaves = header.at("leaves");
    if (!leaves.is_number_unsigned() || leaves.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<long>::max()))
      throw CertificateError(2, "leaves: expected a count of leaves (an integer from 0), found " + leaves.dump());
    result.leaves = leaves.get<long>();
    result.worst_bound = header.at("worst_bound").get<double>();
    // Another leg or controller: name the first field that differs.
    const json mine_leg = legJson(leg), mine_ctl = controllerJson(controller);
    for (const auto& [key, value] : mine_leg.items())
      if (header.at("leg").at(key) != value)
        throw CertificateError(2, "the certificate is for another leg: leg." + key + " is " +
                                      header.at("leg").at(key).dump() + " there, " + value.dump() +
                                      " in the leg file");
    for (const auto& [key, value] : mine_ctl.items())
      if (ctl.at(key) != value)
        throw CertificateError(2, "the certificate is for another controller: controller." + key +
                                      " is " + ctl.at(key).dump() + " there, " + value.dump() +
                                      " in the leg file");
  } catch (const json::exception& e) {
    throw CertificateError(2, std::string("malformed claim: ") + e.what());
  }
  try {
    ControllerParams one = claimed;
    one.duration_s = claimed.dt_s;
    validate(one);
    validate(result.region);
  } catch (const ParamError& e) {
    throw CertificateError(2, std::string("invalid claim: ") + e.what());
  }
  if (result.mirror_symmetry) {
    // The reflections (q1, q2, q3; e) -> (q1, -q2, -q3; e_x, e_y, -e_z) and
    // (-q1, q2, q3; e_x, -e_y, e_z) map the region and the step onto themselves
    // only with limits symmetric about 0, no offsets and a diagonal K.
    for (int i = 0; i < 3; ++i) {
      if (!(leg.q_min_rad(i) == -leg.q_max_rad(i)))
        throw CertificateError(2, "mirror_symmetry with joint limits that are not symmetric about 0");
      if (leg.theta_offset_rad(i) != 0.0) throw CertificateError(2, "mirror_symmetry with a joint offset");
    }
    const Eigen::Matrix3d& K = claimed.K;
    if (!(K(0, 1) == 0.0 && K(1, 0) == 0.0 && K(0, 2) == 0.0 && K(2, 0) == 0.0 && K(1, 2) == 0.0 && K(2, 1) == 0.0))
      throw CertificateError(2, "mirror_symmetry with a K that is not diagonal");
  }
  if (result.rotation_symmetry) {
    // The rotation about the first joint's axis maps the step of (q, e) to that
    // of (q + a e_1, Rz(a) e) only when K commutes with Rz and no clamp of the
    // first joint is in the claim.
    const Eigen::Matrix3d& K = claimed.K;
    if (!(K(0, 0) == K(1, 1) && K(0, 1) == 0.0 && K(1, 0) == 0.0 && K(0, 2) == 0.0 && K(2, 0) == 0.0 &&
          K(1, 2) == 0.0 && K(2, 1) == 0.0))
      throw CertificateError(2, "rotation_symmetry with a K that does not commute with the rotation about the first joint's axis");
    if (!result.region.exclude_clamped)
      throw CertificateError(2, "rotation_symmetry without exclude_clamped");
  }
  result.dt_s = claimed.dt_s;
  out.controller = claimed;
  out.tree_offset = lines.offset();
  return out;
}

// Rebuilds every box of the tree from its splits and calls onLeaf(leaf) for
// each leaf in preorder (so the leaves cover the region by construction).
// Throws CertificateError at the first malformed line, a tree cut short or
// lines after its last box.
template <class OnLeaf>
void walkTree(const LegParams& leg, const CertificateClaim& claim, std::string_view text,
              OnLeaf&& onLeaf) {
  const CertifyRegion& region = claim.check.region;
  Lines lines(text, claim.tree_offset, 2);
  std::string_view line;
  // istream's words: split at whitespace.
  const auto word = [](std::string_view* rest) {
    const auto space = [](char ch) { return std::isspace(static_cast<unsigned char>(ch)) != 0; };
    std::size_t i = 0;
    while (i < rest->size() && space((*rest)[i])) ++i;
    std::size_t j = i;
    while (j < rest->size() && !space((*rest)[j])) ++j;
    const std::string_view w = rest->substr(i, j - i);
    rest->remove_prefix(j);
    return w;
  };
  struct Box {
    Coords lo, hi;
  };
  const bool moving = region.target_speed_m_s > 0.0;
  const char last_coordinate = moving ? '8' : '5';
  std::vector<Box> stack;
  CertificateLeaf leaf;
  for (int r = 0; r < 6; ++r) {
    Box root;
    for (int i = 0; i < 3; ++i) {
      root.lo[static_cast<std::size_t>(i)] = leg.q_min_rad(i);
      root.hi[static_cast<std::size_t>(i)] = leg.q_max_rad(i);
    }
    root.lo[3] = root.lo[4] = -1.0;
    root.hi[3] = root.hi[4] = 1.0;
    int face = r;
    if (claim.check.mirror_symmetry) {
      const MirrorRoot& m = kMirrorRoots[static_cast<std::size_t>(r)];
      face = m.face;
      root.lo[static_cast<std::size_t>(m.coordinate)] = m.lo;
      root.hi[static_cast<std::size_t>(m.coordinate)] = m.hi;
      root.lo[2] = 0.0;
    }
    if (claim.check.rotation_symmetry) root.lo[0] = root.hi[0] = 0.5 * leg.q_min_rad(0) + 0.5 * leg.q_max_rad(0);
    root.lo[5] = 0.0;
    root.hi[5] = region.radius_m;
    for (int i = 6; i < 9; ++i) {
      root.lo[static_cast<std::size_t>(i)] = moving ? -1.0 : 0.0;
      root.hi[static_cast<std::size_t>(i)] = moving ? 1.0 : 0.0;
    }
    stack.assign(1, root);
    while (!stack.empty()) {
      const Box b = stack.back();
      stack.pop_back();
      if (!lines.next(&line)) throw CertificateError(lines.number(), "the tree ends before every box is covered");
      const int number = lines.number();
      std::string_view rest = line;
      const std::string_view kind = word(&rest), value = word(&rest), form = word(&rest);
      if (kind.empty() || value.empty() || (!form.empty() && kind != "p") || !word(&rest).empty())
        throw CertificateError(number, "expected 's D', 'p B', 'p B F' or 'x R', found '" + std::string(line) + "'");
      if (kind == "s") {
        if (value.size() != 1 || value[0] < '0' || value[0] > last_coordinate)
          throw CertificateError(number, std::string("expected a split coordinate 0..") + last_coordinate +
                                             ", found '" + std::string(value) + "'");
        const std::size_t d = static_cast<std::size_t>(value[0] - '0');
        const double m = splitPoint(b.lo[d], b.hi[d]);
        if (!(b.lo[d] < m && m < b.hi[d])) throw CertificateError(number, "a split of a box too narrow to split");
        stack.push_back(b);
        stack.back().lo[d] = m;  // the upper half, after the lower
        stack.push_back(b);
        stack.back().hi[d] = m;
        continue;
      }
      leaf.line = number;
      leaf.face = face;
      leaf.lo = b.lo;
      leaf.hi = b.hi;
      if (kind == "p") {
        const std::string number_text(value);
        char* end = nullptr;
        leaf.bound = std::strtod(number_text.c_str(), &end);
        if (*end != '\0' || !std::isfinite(leaf.bound))
          throw CertificateError(number, "expected a bound, found '" + number_text + "'");
        leaf.stated = Leaf::kProved;
        leaf.hint.reset();
        if (!form.empty() && !(leaf.hint = proofFormOf(form)))
          throw CertificateError(number, "expected a form m, d, a or q after the bound, found '" +
                                             std::string(form) + "'");
      } else if (kind == "x") {
        leaf.stated = value == "sigma" ? Leaf::kSigma
                      : value == "ball" ? Leaf::kBall
                      : value == "clamped" ? Leaf::kClamped
                                           : Leaf::kFails;
        if (leaf.stated == Leaf::kFails)
          throw CertificateError(number, "expected an exclusion sigma, ball or clamped, found '" +
                                             std::string(value) + "'");
      } else {
        throw CertificateError(number, "expected 's', 'p' or 'x', found '" + std::string(kind) + "'");
      }
      onLeaf(static_cast<const CertificateLeaf&>(leaf));
    }
  }
  if (lines.next(&line)) throw CertificateError(lines.number(), "lines after the last box of the tree");
}

// The checker: the claim read, the tree walked once, its leaves checked in
// batches of `batch` on `jobs` threads (checkLeaf, kCheckChunk leaves a
// parallelFor index); a failure is reported at the first failing line, as a
// walk that checks each leaf as it reads it would report it.
constexpr int kCheckChunk = 64;

template <class I>
CertificateCheck checkCertificateWith(const LegParams& leg, const ControllerParams& controller,
                                      const std::string& text, int jobs = 1,
                                      int batch_leaves = CertificateCheckSettings{}.batch) {
  const std::size_t batch_size = static_cast<std::size_t>(std::max(1, batch_leaves));
  const CertificateClaim header = readClaim(leg, controller, text);
  CertificateCheck result = header.check;
  Claim<I> claim = makeClaim<I>(leg, header.controller, result.region);
  claim.symmetric = result.rotation_symmetry;
  std::vector<CertificateLeaf> batch;
  batch.reserve(batch_size);
  std::vector<std::string> why;
  double worst = 0.0;
  long leaves = 0;
  const auto checkBatch = [&] {
    const int n = static_cast<int>(batch.size());
    why.assign(batch.size(), std::string());
    parallelFor((n + kCheckChunk - 1) / kCheckChunk, jobs, [&](int chunk) {
      const int end = std::min(n, (chunk + 1) * kCheckChunk);
      for (int i = chunk * kCheckChunk; i < end; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        why[k] = checkLeaf(claim, batch[k]);
      }
    });
    for (std::size_t k = 0; k < batch.size(); ++k)
      if (!why[k].empty()) throw CertificateError(batch[k].line, why[k]);
    for (const CertificateLeaf& leaf : batch) {
      if (leaf.stated == Leaf::kProved) {
        worst = std::max(worst, leaf.bound);
        ++result.proved;
      } else {
        ++result.excluded;
      }
    }
    leaves += static_cast<long>(batch.size());
    batch.clear();
  };
  try {
    walkTree(leg, header, text, [&](const CertificateLeaf& leaf) {
      batch.push_back(leaf);
      if (batch.size() == batch_size) checkBatch();
    });
  } catch (const CertificateError&) {
    checkBatch();  // a leaf before the malformed line fails first
    throw;
  }
  checkBatch();
  if (leaves != result.leaves)
    throw CertificateError(2, "the claim says " + std::to_string(result.leaves) + " leaves, the tree has " +
                                  std::to_string(leaves));
  if (worst != result.worst_bound)
    throw CertificateError(2, "the claim's worst_bound " + formatNumber(result.worst_bound) +
                                  " is not the largest leaf bound " + formatNumber(worst));
  if (result.proved == 0) throw CertificateError(0, "no box of the region is proved");
  return result;
}

}  // namespace quadtrack::verify::checker
