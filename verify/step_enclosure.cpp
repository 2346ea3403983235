#include "verify/step_enclosure.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "verify/affine_form.hpp"

namespace quadtrack::verify {

using iv::Interval;
using enclosure_detail::Kin;
using enclosure_detail::V3;
using M3 = std::array<V3, 3>;

namespace {

// Branch decisions of the implementation (sigma_min >= threshold, the speed
// limit) are taken in floating point; a relative 1e-9 between the enclosure
// and the threshold makes them agree with the exact values.
constexpr double kBranchSlack = 1e-9;
// B (the box holding every point of the step) is grown at most this often.
constexpr int kMaxGrowths = 6;
// The affine form is tried on boxes whose step may move q2 or q3 this far [rad].
constexpr double kAffineMinStep_rad = 0.05;
// regionBox halves the slice it tries to cut off each end this often.
constexpr int kShaveSteps = 6;

// The small vector helpers are forced inline: called dozens of times per
// enclosure, out of line they pass every Interval through memory.
[[gnu::always_inline]] inline V3 add(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
[[gnu::always_inline]] inline V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
[[gnu::always_inline]] inline V3 scale(Interval s, const V3& a) { return {s * a[0], s * a[1], s * a[2]}; }
// A matrix entry that is exactly 0 (K's off-diagonal ones, and so those of
// every matrix of the model when K is diagonal) contributes exactly 0 to a
// product whatever the other factor's value: it is left out of the sums below
// instead of adding [-4.9e-324, 4.9e-324] (the rounding of 0 times it) and an
// ulp of widening to each.
bool exactZero(const Interval& x) { return x.lo == 0.0 && x.hi == 0.0; }
Interval dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
// c^T A c with the squares taken tight.
Interval quadratic(const M3& A, const V3& c) {
  Interval r = A[0][0] * sqr(c[0]) + A[1][1] * sqr(c[1]) + A[2][2] * sqr(c[2]);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (!exactZero(A[i][j]) || !exactZero(A[j][i])) r += (A[i][j] + A[j][i]) * (c[i] * c[j]);
  return r;
}
// The model's matrices, exact zeros kept exact (mul above).
M3 mmul(const M3& a, const M3& b) {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      bool any = false;
      for (int k = 0; k < 3; ++k) {
        if (exactZero(a[i][k]) || exactZero(b[k][j])) continue;
        r[i][j] = any ? r[i][j] + a[i][k] * b[k][j] : a[i][k] * b[k][j];
        any = true;
      }
      if (!any) r[i][j] = Interval(0.0);
    }
  return r;
}
M3 madd(const M3& a, const M3& b, Interval sb) {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r[i][j] = exactZero(b[i][j]) ? a[i][j] : exactZero(a[i][j]) ? sb * b[i][j] : a[i][j] + sb * b[i][j];
  return r;
}
M3 transpose(const M3& a) {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[j][i];
  return r;
}
M3 identity() {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = Interval(i == j ? 1.0 : 0.0);
  return r;
}
double mag(const V3& v) { return std::max({v[0].mag(), v[1].mag(), v[2].mag()}); }
V3 meet(const V3& a, const V3& b) { return {intersect(a[0], b[0]), intersect(a[1], b[1]), intersect(a[2], b[2])}; }

// The box's rho range within the region: |e|_2 = rho |c| in [error_min, radius]
// cuts rho to [error_min / max |c|, radius / min |c|] (rounded outward, so every
// state of the region in the box keeps its rho), and u within the unit ball;
// none when no state of the box is in the region (kExcludedBall).
std::optional<Interval> regionRho(const StepModel& model, const StateBox& box, const V3& c) {
  const Interval c2 = sqr(c[0]) + sqr(c[1]) + sqr(c[2]);
  const double rho_in_ball = (Interval(model.radius_m) / sqrt(Interval(c2.lo))).hi;
  if (box.lo[kRhoDim] > rho_in_ball ||
      (sqr(Interval(box.lo[kRhoDim])) * c2).lo > (Interval(model.radius_m) * model.radius_m).hi)
    return std::nullopt;
  double rho_lo = box.lo[kRhoDim];
  if (model.error_min_m > 0.0) {
    if ((sqr(Interval(box.hi[kRhoDim])) * c2).hi < (Interval(model.error_min_m) * model.error_min_m).lo)
      return std::nullopt;
    rho_lo = std::max(rho_lo, (Interval(model.error_min_m) / sqrt(Interval(c2.hi))).lo);
  }
  if (model.target_speed_m_s > 0.0) {
    const V3 u = velocityVector(box);
    double u2_lo = 0.0;
    for (const Interval& x : u) {
      const double mig = x.containsZero() ? 0.0 : std::min(std::abs(x.lo), std::abs(x.hi));
      u2_lo = (Interval(u2_lo) + sqr(Interval(mig))).lo;
    }
    if (u2_lo > 1.0) return std::nullopt;
  }
  // rho_lo is below error_min / |c| for every c of the box: above the box's
  // rho (by rounding at the inner edge) no state of the box is in the annulus.
  const double rho_hi = std::min(box.hi[kRhoDim], rho_in_ball);
  if (rho_lo > rho_hi) return std::nullopt;
  return Interval(rho_lo, rho_hi);
}

// The box's u cut to the velocities' ball: |u_j| <= sqrt(1 - sum_{i != j}
// min |u_i|^2) for every u of the box with |u| <= 1 (a box reaching beyond the
// ball's surface at a corner of the cube holds u up to sqrt(3) long otherwise).
// The bound is taken 1e-12 relative wider than its enclosure, so that the
// checker, which cuts with its own arithmetic, cuts at least as much.
V3 regionVelocity(const StateBox& box) {
  V3 u = velocityVector(box);
  std::array<Interval, 3> mig2;
  for (std::size_t i = 0; i < 3; ++i) {
    const double m = u[i].containsZero() ? 0.0 : std::min(std::abs(u[i].lo), std::abs(u[i].hi));
    mig2[i] = sqr(Interval(m));
  }
  for (std::size_t j = 0; j < 3; ++j) {
    const Interval rest = Interval(1.0) - mig2[(j + 1) % 3] - mig2[(j + 2) % 3];
    if (!(rest.hi > 0.0)) continue;  // outside the ball: regionRho excludes the box
    const double bound = iv::nextUp(sqrt(Interval(rest.hi)).hi * (1.0 + 1e-12));
    if (bound < u[j].hi || -bound > u[j].lo) u[j] = intersect(u[j], Interval(-bound, bound));
  }
  return u;
}

// nu = v / rho = (V / rho) u over the box (rho: regionRho's, > 0 with a moving
// target since error_min > 0; u: regionVelocity's); none for a fixed target,
// whose forms then have no nu terms at all (not zeros: adding a zero interval
// still rounds outward).
std::optional<V3> targetVelocityOverRho(const StepModel& model, const StateBox& box, Interval rho) {
  if (!(model.target_speed_m_s > 0.0)) return std::nullopt;
  const Interval scale = Interval(model.target_speed_m_s) / rho;
  const V3 u = regionVelocity(box);
  return V3{scale * u[0], scale * u[1], scale * u[2]};
}

// --- the affine form (docs/verification.md, "The affine form") ------------
//
// The direct form once more, written on a scalar type T (an Interval, or an
// affine form over the box's six coordinates), for the plain inverse at every
// stage only: the step's remainder R = w - M c is then one smooth function of
// the box coordinates, and with T = iv::Affine its every stage keeps its
// first-order dependence on them, so the cancellations of the exact map (the
// step's linear part M c, J(q) J(q)^-1 = I) survive to second order instead
// of being lost at each stage's interval.
template <class T>
using TV = std::array<T, 3>;

template <class T>
struct KinT {
  T s1, c1, s3, c3, reach, du2, du3, dw2, dw3, det;
};

template <class T>
KinT<T> kinT(const LegParams& leg, const TV<T>& q) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const T t1 = q[0] + leg.theta_offset_rad(0);
  const T t2 = q[1] + leg.theta_offset_rad(1);
  const T t3 = q[2] + leg.theta_offset_rad(2);
  const T t23 = t2 + t3;
  KinT<T> k;
  k.s1 = sin(t1), k.c1 = cos(t1), k.s3 = sin(t3), k.c3 = cos(t3);
  const T s2 = sin(t2), c2 = cos(t2), s23 = sin(t23), c23 = cos(t23);
  const T u = L2 * c2 + L3 * c23;
  k.reach = Interval(leg.a_m(0)) + u;
  k.du2 = -(L2 * s2 + L3 * s23);
  k.du3 = -(L3 * s23);
  k.dw2 = -u;
  k.dw3 = -(L3 * c23);
  k.det = -((Interval(L2) * L3) * k.s3);
  return k;
}

template <class T>
TV<T> jacobianInverseT(const KinT<T>& k, const TV<T>& v) {
  const T t1 = k.c1 * v[1] - k.s1 * v[0];
  const T t2 = k.c1 * v[0] + k.s1 * v[1];
  return {t1 / k.reach, (k.dw3 * t2 - k.du3 * v[2]) / k.det, (k.du2 * v[2] - k.dw2 * t2) / k.det};
}

template <int N>
bool finiteT(const iv::Affine<N>& x) { return iv::isFinite(x); }
template <int N>
bool finiteT(const iv::Quad<N>& x) { return iv::isFinite(x); }
template <class T>
bool finiteT(const TV<T>& v) { return finiteT(v[0]) && finiteT(v[1]) && finiteT(v[2]); }

// The damped law J^T (J J^T + l2 I)^-1 v on T, block-wise as controlRates
// writes it, with l2 = max(0, 1 - (sigma / threshold)^2) lambda_max^2 and
// sigma = min(|reach|, sigma_min(P)) as smooth functions of the box: the signs
// of reach and det P fixed over it and one of the two surely the smaller (else
// false). The positive part (positivePart) covers a box across the threshold:
// l2 = 0 there is the plain inverse, so one formula holds on both branches; the
// exact sigma within kBranchSlack of the threshold, where the implementation
// may take either branch, is covered by widening l2 by that much below 0 too.
template <class T>
bool dampedRatesT(const LegParams& leg, const DampingParams& damping, const KinT<T>& k,
                  const TV<T>& v, TV<T>* out) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval det_r = iv::valueOf(k.det), reach_r = iv::valueOf(k.reach);
  if (det_r.containsZero() || reach_r.containsZero()) return false;
  const T adet = det_r.lo > 0.0 ? k.det : -k.det;
  const T areach = reach_r.lo > 0.0 ? k.reach : -k.reach;
  const T F = (Interval(L2) * L2 + 2.0 * (Interval(L3) * L3)) + (2.0 * (Interval(L2) * L3)) * k.c3;
  const T d2 = 2.0 * adet;
  const T sigma_p = d2 / (sqrt(F + d2) + sqrt(F - d2));
  const Interval sp = iv::valueOf(sigma_p), ar = iv::valueOf(areach);
  if (!sp.isFinite()) return false;
  const bool reach_smaller = sp.lo > ar.hi;
  if (!(ar.lo > sp.hi) && !reach_smaller) return false;
  const T& sigma = reach_smaller ? areach : sigma_p;
  const Interval inv_threshold = Interval(1.0) / Interval(damping.sigma_threshold_m);
  const T ratio = sigma * inv_threshold;
  const Interval lm2 = sqr(Interval(damping.lambda_max_m));
  const T open = 1.0 - ratio * ratio;
  // 1 - (sigma / threshold)^2 >= -(2 + kBranchSlack) kBranchSlack where either branch may be taken.
  const Interval slack(-(Interval(2.0 * kBranchSlack + kBranchSlack * kBranchSlack) * lm2).hi, 0.0);
  const T l2 = positivePart(open) * lm2 + slack;
  const T t1 = k.c1 * v[1] - k.s1 * v[0];
  const T t2 = k.c1 * v[0] + k.s1 * v[1];
  const T& t3 = v[2];
  const T Fp = sqr(k.du2) + sqr(k.du3) + sqr(k.dw2) + sqr(k.dw3);
  // The singular value sigma that sets l2 gives sigma^2 + l2 = lambda_max^2 +
  // sigma^2 (1 - lambda_max^2 / threshold^2) exactly where the box is wholly
  // damped (no positive part): written so, the two terms' variation over the
  // box cancels instead of adding (exactly, for lambda_max = threshold). On
  // P's block, det P^2 + l2 |P|_F^2 + l2^2 = (sigma_1^2 + l2)(sigma^2 + l2) with
  // sigma_1^2 = |P|_F^2 - sigma^2 when sigma is P's smaller singular value.
  const bool wholly_damped = iv::valueOf(open).lo > 0.0;
  const T sigma2 = sigma * sigma;
  const T own = wholly_damped ? lm2 + sigma2 * (Interval(1.0) - lm2 * sqr(inv_threshold)) + slack
                              : sigma2 + l2;
  const T den1 = reach_smaller ? own : sqr(k.reach) + l2;
  const T den = reach_smaller || !wholly_damped ? sqr(k.det) + l2 * Fp + sqr(l2) : (Fp - sigma2 + l2) * own;
  *out = {k.reach * t1 / den1,
          (k.det * (k.dw3 * t2 - k.du3 * t3) + l2 * (k.du2 * t2 + k.dw2 * t3)) / den,
          (k.det * (k.du2 * t3 - k.dw2 * t2) + l2 * (k.du3 * t2 + k.dw3 * t3)) / den};
  return finiteT(*out);
}

// footDifference on T.
template <class T>
TV<T> chordT(const LegParams& leg, const T& reach_q, const TV<T>& Q, const T& rho, const TV<T>& s) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const auto halfChord = [&](const T& si) { return (0.5 * si) * sinc((0.5 * rho) * si); };
  const T s23 = s[1] + s[2];
  const T t1 = Q[0] + leg.theta_offset_rad(0);
  const T t2 = Q[1] + leg.theta_offset_rad(1);
  const T t23 = t2 + Q[2] + leg.theta_offset_rad(2);
  const T h1 = (0.5 * rho) * s[0], h2 = (0.5 * rho) * s[1], h23 = (0.5 * rho) * s23;
  const T S1 = halfChord(s[0]), S2 = halfChord(s[1]), S23 = halfChord(s23);
  const T m2 = t2 + h2, m23 = t23 + h23, m1 = t1 + h1;
  const T dReach = -2.0 * (L2 * sin(m2) * S2 + L3 * sin(m23) * S23);
  const T dz = -2.0 * (L3 * cos(m23) * S23 + L2 * cos(m2) * S2);
  const T c1n = cos(m1 + h1), s1n = sin(m1 + h1);
  return {c1n * dReach - reach_q * (2.0 * sin(m1) * S1), s1n * dReach + reach_q * (2.0 * cos(m1) * S1),
          dz};
}


template <class T>
TV<T> mulT(const M3& m, const TV<T>& v) {
  TV<T> r;
  for (int i = 0; i < 3; ++i) {
    bool any = false;
    for (int j = 0; j < 3; ++j) {
      if (exactZero(m[i][j])) continue;
      r[i] = any ? r[i] + m[i][j] * v[j] : m[i][j] * v[j];
      any = true;
    }
    if (!any) r[i] = T(Interval(0.0));
  }
  return r;
}
// M v over intervals: the same rule as mulT's (TV<Interval> is V3).
V3 mul(const M3& m, const V3& v) { return mulT(m, v); }

// w = (FK(q_{k+1}) - FK(q)) / rho over (Q, c, rho) by the direct form with the plain
// inverse at q and at every stage point; false where that is not the map of
// every state of the box: a stage may be damped or speed-limited, a division
// or sinc's derivative bound fails, or (without exclude_clamped) a joint may
// reach a limit. With exclude_clamped the unclamped step is the map of every
// state of the region, which is all the claim is about.
// With a moving target (nu: the target's velocity / rho, a constant of the
// form) the stage errors gain tau_i nu and w loses h nu (the target moved).
template <class T>
bool plainStepChord(const StepModel& model, const TV<T>& Q, const TV<T>& c, const T& rho,
                    const V3* nu, TV<T>* w, bool damped = false) {
  const LegParams& leg = model.leg;
  const ControllerParams& ctl = model.controller;
  const double threshold = ctl.damping.sigma_threshold_m * (1.0 + kBranchSlack);
  const bool speed_limited = std::isfinite(ctl.max_joint_speed_rad_s);
  const double speed_max = ctl.max_joint_speed_rad_s * (1.0 - kBranchSlack);
  const auto plain = [&](const KinT<T>& k) {
    enclosure_detail::Kin v;
    v.reach = iv::valueOf(k.reach);
    v.det = iv::valueOf(k.det);
    v.c3 = iv::valueOf(k.c3);
    return enclosure_detail::sigmaMin(leg, v).lo >= threshold;
  };
  const auto rates = [&](const KinT<T>& k, const TV<T>& eps, TV<T>* out) {
    TV<T> v = mulT(model.K, eps);
    if (nu != nullptr)
      for (int j = 0; j < 3; ++j) v[j] = v[j] + T((*nu)[j]);
    if (plain(k)) {
      *out = jacobianInverseT(k, v);
    } else if (!damped || !dampedRatesT(leg, ctl.damping, k, v, out)) {
      return false;
    }
    if (!finiteT(*out)) return false;
    if (speed_limited) {
      const Interval r = iv::valueOf(rho);
      for (const T& x : *out)
        if (!((r * iv::valueOf(x)).mag() <= speed_max)) return false;
    }
    return true;
  };
  const Interval h(ctl.dt_s);
  const Interval half = h * 0.5;
  const KinT<T> kq = kinT(leg, Q);
  TV<T> k1, delta;
  if (!rates(kq, c, &k1)) return false;
  const auto stage = [&](const TV<T>& s, Interval tau, TV<T>* out) {
    const TV<T> moved = {Q[0] + rho * s[0], Q[1] + rho * s[1], Q[2] + rho * s[2]};
    const TV<T> w = chordT(leg, kq.reach, Q, rho, s);
    TV<T> eps = {c[0] - w[0], c[1] - w[1], c[2] - w[2]};
    if (nu != nullptr)
      for (int j = 0; j < 3; ++j) eps[j] = eps[j] + T(tau * (*nu)[j]);
    return rates(kinT(leg, moved), eps, out);
  };
  if (ctl.integrator == Integrator::kRk4) {
    TV<T> k2, k3, k4;
    if (!stage({half * k1[0], half * k1[1], half * k1[2]}, half, &k2)) return false;
    if (!stage({half * k2[0], half * k2[1], half * k2[2]}, half, &k3)) return false;
    if (!stage({h * k3[0], h * k3[1], h * k3[2]}, h, &k4)) return false;
    const Interval h6 = h / 6.0;
    for (int j = 0; j < 3; ++j) delta[j] = h6 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
  } else {
    for (int j = 0; j < 3; ++j) delta[j] = h * k1[j];
  }
  if (!model.exclude_clamped) {
    for (int j = model.rotation_symmetric ? 1 : 0; j < 3; ++j) {
      const Interval next = iv::valueOf(Q[j]) + iv::valueOf(rho) * iv::valueOf(delta[j]);
      if (next.hi > leg.q_max_rad(j) || next.lo < leg.q_min_rad(j)) return false;
    }
  }
  *w = chordT(leg, kq.reach, Q, rho, delta);
  if (nu != nullptr)
    for (int j = 0; j < 3; ++j) (*w)[j] = (*w)[j] - T(h * (*nu)[j]);
  return finiteT(*w);
}

}  // namespace

namespace enclosure_detail {

template <class A>
std::optional<AffineDecrease> affineDecreaseWith(const StepModel& model, const StateBox& box,
                                                 Interval rho) {
  TV<A> Q, c;
  V3 c_iv = faceVector(box);
  for (int i = 0; i < 3; ++i)
    Q[i] = A::variable(Interval(box.lo[static_cast<std::size_t>(i)], box.hi[static_cast<std::size_t>(i)]), i);
  for (int i = 0, free = 3; i < 3; ++i) {
    if (i == box.face / 2) {
      c[i] = A(c_iv[static_cast<std::size_t>(i)]);
    } else {
      c[i] = A::variable(c_iv[static_cast<std::size_t>(i)], free);
      ++free;
    }
  }
  TV<A> w;
  const std::optional<V3> nu = targetVelocityOverRho(model, box, rho);
  if (!plainStepChord(model, Q, c, A::variable(rho, kRhoDim), nu ? &*nu : nullptr, &w, true))
    return std::nullopt;
  // R = w - M c; N' = c^T T c + S, S = 2 c^T Z R - R^T K R: c^T T c in
  // intervals (its squares tight), S as an affine form (R small, its
  // dependence on the coordinates kept).
  const TV<A> Mc = mulT(model.M, c);
  const TV<A> R = {w[0] - Mc[0], w[1] - Mc[1], w[2] - Mc[2]};
  const TV<A> ZR = mulT(model.Z, R), KR = mulT(model.K, R);
  const A S = 2.0 * (c[0] * ZR[0] + c[1] * ZR[1] + c[2] * ZR[2]) - (R[0] * KR[0] + R[1] * KR[1] + R[2] * KR[2]);
  if (!iv::isFinite(S)) return std::nullopt;
  AffineDecrease out;
  out.n = quadratic(model.T, c_iv) + S.range();
  // N' = c^T (K + K^T) w - w^T K w - G c^T K c as one affine form: where a
  // stage is damped, R holds the damping's share of the linear part (as large
  // as c^T T c), and only the whole expression keeps the two from being
  // bounded apart.
  M3 Ks;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      Ks[i][j] = exactZero(model.K[i][j]) && exactZero(model.K[j][i]) ? Interval(0.0) : model.K[i][j] + model.K[j][i];
  const TV<A> Ksw = mulT(Ks, w), Kw = mulT(model.K, w);
  A whole = (c[0] * Ksw[0] + c[1] * Ksw[1] + c[2] * Ksw[2]) - (w[0] * Kw[0] + w[1] * Kw[1] + w[2] * Kw[2]);
  if (model.margin != 0.0) whole = whole - quadratic(model.K, c_iv) * Interval(model.margin);
  if (iv::isFinite(whole)) out.n = intersect(out.n, whole.range());
  return out;
}
std::optional<AffineDecrease> affineDecrease(const StepModel& model, const StateBox& box, Interval rho) {
  return affineDecreaseWith<iv::Affine<kStateDims>>(model, box, rho);
}
std::optional<AffineDecrease> secondOrderDecrease(const StepModel& model, const StateBox& box, Interval rho) {
  return affineDecreaseWith<iv::Quad<kStateDims>>(model, box, rho);
}

}  // namespace enclosure_detail

namespace enclosure_detail {

Kin kinematics(const LegParams& leg, const V3& q) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval t1 = q[0] + leg.theta_offset_rad(0);
  const Interval t2 = q[1] + leg.theta_offset_rad(1);
  const Interval t3 = q[2] + leg.theta_offset_rad(2);
  const Interval t23 = t2 + t3;
  Kin k;
  const iv::SinCos sc1 = iv::sinCos(t1), sc2 = iv::sinCos(t2), sc23 = iv::sinCos(t23), sc3 = iv::sinCos(t3);
  k.s1 = sc1.s, k.c1 = sc1.c, k.s2 = sc2.s, k.c2 = sc2.c;
  k.s23 = sc23.s, k.c23 = sc23.c, k.s3 = sc3.s, k.c3 = sc3.c;
  const Interval u = L2 * k.c2 + L3 * k.c23;
  k.reach = Interval(leg.a_m(0)) + u;
  k.du2 = -(L2 * k.s2 + L3 * k.s23);
  k.du3 = -(L3 * k.s23);
  k.dw2 = -u;
  k.dw3 = -(L3 * k.c23);
  k.det = -(Interval(L2) * L3 * k.s3);  // du2 dw3 - du3 dw2 in closed form
  return k;
}

// J = [b1 b2 b3] diag(reach, P) with b1 = (-s1, c1, 0), b2 = (c1, s1, 0),
// b3 = (0, 0, 1) orthonormal and P = [[du2, du3], [dw2, dw3]] the planar
// Jacobian of joints 2-3 (the structure legKinematics uses for sigma).
V3 jacobianTimes(const Kin& k, const V3& x) {
  const Interval m = k.reach * x[0];
  const Interval n = k.du2 * x[1] + k.du3 * x[2];
  const Interval o = k.dw2 * x[1] + k.dw3 * x[2];
  return {k.c1 * n - k.s1 * m, k.c1 * m + k.s1 * n, o};
}

V3 jacobianInverseTimes(const Kin& k, const V3& v) {
  const Interval t1 = k.c1 * v[1] - k.s1 * v[0];
  const Interval t2 = k.c1 * v[0] + k.s1 * v[1];
  const Interval& t3 = v[2];
  return {t1 / k.reach, (k.dw3 * t2 - k.du3 * t3) / k.det, (k.du2 * t3 - k.dw2 * t2) / k.det};
}

V3 jacobianDerivativeTimes(const LegParams&, const Kin& k, const V3& d, const V3& b) {
  const Interval m = k.reach * b[0];
  const Interval n = k.du2 * b[1] + k.du3 * b[2];
  const Interval u = -k.dw2;
  const Interval d23 = d[1] + d[2];
  const Interval dm = (k.du2 * d[1] + k.du3 * d[2]) * b[0];
  // L3 c23 = -dw3, L2 s2 + L3 s23 = -du2 and L3 s23 = -du3 bit for bit (kinematics
  // negates them, which is exact): the products are not computed again.
  const Interval l3c23 = -k.dw3, l3s23 = -k.du3;
  const Interval dn = (-(u * d[1]) - l3c23 * d[2]) * b[1] - l3c23 * d23 * b[2];
  const Interval dO = ((-k.du2) * d[1] + l3s23 * d[2]) * b[1] + l3s23 * d23 * b[2];
  return {k.c1 * dn - k.s1 * dm - d[0] * (k.c1 * m + k.s1 * n),
          k.c1 * dm + k.s1 * dn + d[0] * (k.c1 * n - k.s1 * m), dO};
}

namespace {
// A value over a box and its derivative along a direction g (forward mode),
// for the third derivatives of FK.
struct Dual {
  Interval v, d;
};
[[gnu::always_inline]] inline Dual operator+(const Dual& a, const Dual& b) { return {a.v + b.v, a.d + b.d}; }
[[gnu::always_inline]] inline Dual operator-(const Dual& a, const Dual& b) { return {a.v - b.v, a.d - b.d}; }
[[gnu::always_inline]] inline Dual operator-(const Dual& a) { return {-a.v, -a.d}; }
[[gnu::always_inline]] inline Dual operator*(const Dual& a, const Dual& b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
[[gnu::always_inline]] inline Dual operator*(const Dual& a, const Interval& s) { return {a.v * s, a.d * s}; }
[[gnu::always_inline]] inline Dual operator*(double s, const Dual& a) { return {s * a.v, s * a.d}; }
}  // namespace

V3 jacobianSecondDerivativeTimes(const LegParams& leg, const Kin& k, const V3& g, const V3& d, const V3& b) {
  // jacobianDerivativeTimes' formula on values and their derivatives along g.
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval g23 = g[1] + g[2];
  const Dual c1{k.c1, -(k.s1 * g[0])}, s1{k.s1, k.c1 * g[0]};
  const Dual s2{k.s2, k.c2 * g[1]}, c2{k.c2, -(k.s2 * g[1])};
  const Dual s23{k.s23, k.c23 * g23}, c23{k.c23, -(k.s23 * g23)};
  const Dual u = L2 * c2 + L3 * c23;
  const Dual reach = Dual{Interval(leg.a_m(0)), Interval(0.0)} + u;
  const Dual du2 = -(L2 * s2 + L3 * s23), du3 = -(L3 * s23);
  const Interval d23 = d[1] + d[2];
  const Dual m = reach * b[0];
  const Dual n = du2 * b[1] + du3 * b[2];
  const Dual dm = (du2 * d[1] + du3 * d[2]) * b[0];
  const Dual dn = (-(u * d[1]) - (L3 * c23) * d[2]) * b[1] - (L3 * c23) * (d23 * b[2]);
  const Dual dO = ((L2 * s2 + L3 * s23) * d[1] + (L3 * s23) * d[2]) * b[1] + (L3 * s23) * (d23 * b[2]);
  const Dual x = c1 * dn - s1 * dm - (c1 * m + s1 * n) * d[0];
  const Dual y = c1 * dm + s1 * dn + (c1 * n - s1 * m) * d[0];
  return {x.d, y.d, dO.d};
}

// The singular values of J are |reach| and those of P; P's smaller one is
// 2 |det| / (sqrt(F + 2 |det|) + sqrt(F - 2 |det|)), F = |P|_F^2 =
// a2^2 + 2 a3^2 + 2 a2 a3 cos(theta3).
Interval sigmaMin(const LegParams& leg, const Kin& k) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval F = Interval(L2) * L2 + 2.0 * (Interval(L3) * L3) + 2.0 * (Interval(L2) * L3) * k.c3;
  const Interval d2 = 2.0 * abs(k.det);
  const Interval p_min = d2 / (sqrt(F + d2) + sqrt(F - d2));
  const Interval p = p_min.lo >= 0.0 ? p_min : Interval(0.0, std::max(0.0, p_min.hi));
  return min(abs(k.reach), p);
}

V3 controlRates(const DampingParams& damping, const Kin& k, Interval sigma, const V3& v) {
  // The implementation decides the branch on its floating-point sigma_min:
  // the exact sigma is taken 1e-9 relative either way of the enclosure's.
  const double threshold = damping.sigma_threshold_m;
  if (sigma.lo * (1.0 - kBranchSlack) >= threshold) return jacobianInverseTimes(k, v);
  // J = [b1 b2 b3] diag(reach, P), so J^T (J J^T + l2 I)^-1 is block-wise:
  // reach / (reach^2 + l2) on the first axis and, for P (2x2),
  // P^T (P P^T + l2 I)^-1 = (det P adj P + l2 P^T) / (det P^2 + l2 |P|_F^2 + l2^2).
  const Interval ratio =
      Interval(std::max(0.0, sigma.lo * (1.0 - kBranchSlack)), sigma.hi * (1.0 + kBranchSlack)) /
      Interval(threshold);
  const Interval open = Interval(1.0) - sqr(ratio);
  const Interval l2 = Interval(std::max(0.0, open.lo), std::max(0.0, open.hi)) *
                      sqr(Interval(damping.lambda_max_m));
  const Interval t1 = k.c1 * v[1] - k.s1 * v[0];
  const Interval t2 = k.c1 * v[0] + k.s1 * v[1];
  const Interval& t3 = v[2];
  const Interval F = sqr(k.du2) + sqr(k.du3) + sqr(k.dw2) + sqr(k.dw3);
  const Interval den = sqr(k.det) + l2 * F + sqr(l2);
  const V3 damped = {k.reach * t1 / (sqr(k.reach) + l2),
                     (k.det * (k.dw3 * t2 - k.du3 * t3) + l2 * (k.du2 * t2 + k.dw2 * t3)) / den,
                     (k.det * (k.du2 * t3 - k.dw2 * t2) + l2 * (k.du3 * t2 + k.dw3 * t3)) / den};
  if (sigma.hi * (1.0 + kBranchSlack) < threshold) return damped;
  const V3 plain = jacobianInverseTimes(k, v);
  return {hull(plain[0], damped[0]), hull(plain[1], damped[1]), hull(plain[2], damped[2])};
}

V3 footDifference(const LegParams& leg, const Kin& k, const V3& Q, Interval rho, const V3& s) {
  // cos(x + d) - cos(x) = -2 sin(x + d/2) sin(d/2), sin(x + d) - sin(x) =
  // 2 cos(x + d/2) sin(d/2), and sin(rho s / 2) / rho = (s / 2) sinc(rho s / 2):
  // no term grows as rho -> 0, and the result narrows with the box.
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval s23 = s[1] + s[2];
  const Interval t1 = Q[0] + leg.theta_offset_rad(0);
  const Interval t2 = Q[1] + leg.theta_offset_rad(1);
  const Interval t23 = t2 + Q[2] + leg.theta_offset_rad(2);
  const Interval half_rho = 0.5 * rho;
  const Interval h1 = half_rho * s[0], h2 = half_rho * s[1], h23 = half_rho * s23;
  // sin(rho s / 2) / rho = (s / 2) sinc(h), h = (rho / 2) s
  const Interval S1 = 0.5 * s[0] * sinc(h1), S2 = 0.5 * s[1] * sinc(h2), S23 = 0.5 * s23 * sinc(h23);
  const Interval m2 = t2 + h2, m23 = t23 + h23, m1 = t1 + h1;
  const iv::SinCos sc2 = iv::sinCos(m2), sc23 = iv::sinCos(m23), sc1 = iv::sinCos(m1),
                   sc1n = iv::sinCos(m1 + h1);
  const Interval dReach = -2.0 * (L2 * sc2.s * S2 + L3 * sc23.s * S23);
  const Interval dz = -2.0 * (L3 * sc23.c * S23 + L2 * sc2.c * S2);
  return {sc1n.c * dReach - k.reach * (2.0 * sc1.s * S1), sc1n.s * dReach + k.reach * (2.0 * sc1.c * S1),
          dz};
}

}  // namespace enclosure_detail

void refineWithAffine(const StepModel& model, BoxEnclosure* e, AffineScope scope) {
  if (e->outcome != BoxOutcome::kUndecidedBound) return;
  if (!(scope == AffineScope::kTrial ? e->affine_open : e->affine_applies)) return;
  e->affine_open = false;
  const StateBox& box = e->region_box;
  const V3 c = faceVector(box);
  const std::optional<Interval> rho = regionRho(model, box, c);
  e->affine_applies = false;  // tried
  if (!rho) return;
  // The second-order form where the damped law is part of the region's steps
  // (sigma_min >= S admits the band S <= sigma < threshold) and the direct form
  // met it; elsewhere, e.g. where only a box's part below S > threshold meets
  // it, the first-order form as before, so those trees stay as they were.
  const bool second_order = e->damped && model.sigma_min_m < model.controller.damping.sigma_threshold_m;
  const std::optional<enclosure_detail::AffineDecrease> affine =
      second_order ? enclosure_detail::secondOrderDecrease(model, box, *rho)
                   : enclosure_detail::affineDecrease(model, box, *rho);
  if (!affine) return;
  const Interval v = quadratic(model.K, c);
  e->decrease = intersect(e->decrease, affine->n / v);
  if (affine->n.lo > 0.0 && v.lo > 0.0) {
    e->outcome = BoxOutcome::kProved;
    e->proved_by = second_order ? ProofForm::kSecondOrder : ProofForm::kAffine;
    e->ratio_bound = (Interval(1.0) - Interval(model.margin) - Interval(affine->n.lo) / Interval(v.hi)).hi;
  }
}

std::array<Interval, 3> faceVector(const StateBox& box) {
  const int axis = box.face / 2;
  const double sign = box.face % 2 == 0 ? 1.0 : -1.0;
  std::array<Interval, 3> c;
  int free = 0;
  for (int i = 0; i < 3; ++i) {
    if (i == axis) {
      c[static_cast<std::size_t>(i)] = Interval(sign);
    } else {
      c[static_cast<std::size_t>(i)] = Interval(box.lo[static_cast<std::size_t>(3 + free)],
                                                 box.hi[static_cast<std::size_t>(3 + free)]);
      ++free;
    }
  }
  return c;
}

std::array<Interval, 3> velocityVector(const StateBox& box) {
  return {Interval(box.lo[kVelocityDim], box.hi[kVelocityDim]),
          Interval(box.lo[kVelocityDim + 1], box.hi[kVelocityDim + 1]),
          Interval(box.lo[kVelocityDim + 2], box.hi[kVelocityDim + 2])};
}

const char* outcomeName(BoxOutcome outcome) {
  switch (outcome) {
    case BoxOutcome::kProved: return "proved";
    case BoxOutcome::kExcludedSigma: return "sigma";
    case BoxOutcome::kExcludedBall: return "ball";
    case BoxOutcome::kExcludedClamped: return "clamped";
    case BoxOutcome::kUndecidedDamping: return "damping";
    case BoxOutcome::kUndecidedSpeed: return "speed_limit";
    case BoxOutcome::kUndecidedBound: return "bound";
  }
  return "unknown";
}

namespace {

// RK4's cancelling form (docs/verification.md, "The cancelling form"). With
// J_i = J(q_i) at the stage points (d_1 = 0, d_i = rho tau_i k_{i-1}), Jbar_i =
// int_0^1 J(q + s d_i) ds and Jbar = int_0^1 J(q + s rho delta) ds, the stage
// errors are eps_i = c - tau_i (K eps_{i-1} + Gamma_i) with Gamma_i = (Jbar_i -
// J_{i-1}) k_{i-1}, and w = sum_i beta_i (K eps_i + Phi_i) with Phi_i = (Jbar -
// J_i) k_i, so R = w - M c = sum_i Pg[i] Gamma_{i+2} + sum_i beta_i Phi_i. Every
// Jacobian difference is H(q)[x - y] plus a third-derivative remainder; the
// H(q) terms, bilinear in x - y and the rate, both linear combinations of b =
// (k1, k2 - k1, k3 - k1, k4 - k1), are summed here into C[x][y] H(q)[rho b_x] b_y.
// The coefficient of H(q)[k1] k1 is O(h^5 K^3) and that of H(q)[k1] (k4 - k1)
// cancels by H's symmetry: the first-order cancellation of the exact step.
void cancellingCoefficients(StepModel* m) {
  const Interval h(m->controller.dt_s);
  const Interval half = h * 0.5;
  const M3 I = identity();
  const std::array<Interval, 3> tau = {half, half, h};  // stages 2..4
  const std::array<Interval, 4> beta = {h / 6.0, h / 3.0, h / 3.0, h / 6.0};
  // rc[i][j]: the coefficient of Gamma_{j+2} in r_{i+2} (r_i = -tau_i (K r_{i-1} + Gamma_i)).
  std::array<std::array<M3, 3>, 3> rc{};
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j <= i; ++j)
      rc[i][j] = j == i ? madd(M3{}, I, -tau[i]) : madd(M3{}, mmul(m->K, rc[i - 1][j]), -tau[i]);
  for (std::size_t j = 0; j < 3; ++j) {
    m->Pg[j] = M3{};
    for (std::size_t i = j; i < 3; ++i) m->Pg[j] = madd(m->Pg[j], mmul(m->K, rc[i][j]), beta[i + 1]);
  }
  m->E[0] = madd(M3{}, m->K, -half);
  m->E[1] = madd(M3{}, mmul(m->K, m->A2), -half);
  m->E[2] = madd(M3{}, mmul(m->K, m->A3), -h);
  // Each term: matrix, first argument / rho and second argument in the basis b.
  struct Term {
    M3 m;
    std::array<Interval, 4> a, b;
  };
  const Interval z(0.0), one(1.0);
  const Interval sb = beta[0] + beta[1] + beta[2] + beta[3];
  const std::array<Interval, 4> d_half = {sb * 0.5, beta[1] * 0.5, beta[2] * 0.5, beta[3] * 0.5};  // delta / 2
  const auto less = [&](std::array<Interval, 4> a, Interval t, std::size_t other) {  // a - t (b_0 + b_other)
    a[0] = a[0] - t;
    if (other != 0) a[other] = a[other] - t;
    return a;
  };
  const std::array<Term, 7> terms = {{
      {m->Pg[0], {tau[0] * 0.5, z, z, z}, {one, z, z, z}},
      {m->Pg[1], {tau[1] * 0.5 - tau[0], tau[1] * 0.5, z, z}, {one, one, z, z}},
      {m->Pg[2], {tau[2] * 0.5 - tau[1], -tau[1], tau[2] * 0.5, z}, {one, z, one, z}},
      {madd(M3{}, I, beta[0]), d_half, {one, z, z, z}},
      {madd(M3{}, I, beta[1]), less(d_half, tau[0], 0), {one, one, z, z}},
      {madd(M3{}, I, beta[2]), less(d_half, tau[1], 1), {one, z, one, z}},
      {madd(M3{}, I, beta[3]), less(d_half, tau[2], 2), {one, z, z, one}},
  }};
  for (auto& row : m->C)
    for (auto& cell : row) cell = M3{};
  for (const Term& t : terms)
    for (std::size_t x = 0; x < 4; ++x)
      for (std::size_t y = x; y < 4; ++y) {
        const Interval f = x == y ? t.a[x] * t.b[x] : t.a[x] * t.b[y] + t.a[y] * t.b[x];
        if (!exactZero(f)) m->C[x][y] = madd(m->C[x][y], t.m, f);
      }
}

}  // namespace

StepModel makeStepModel(const LegParams& leg, const ControllerParams& controller,
                        double radius_m, double sigma_min_m, double margin, bool exclude_clamped,
                        double target_speed_m_s, double error_min_m) {
  StepModel m;
  m.target_speed_m_s = target_speed_m_s;
  m.error_min_m = error_min_m;
  m.leg = leg;
  m.controller = controller;
  m.radius_m = radius_m;
  m.sigma_min_m = sigma_min_m;
  m.margin = margin;
  m.exclude_clamped = exclude_clamped;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.K[i][j] = Interval(controller.K(i, j));
  const Interval h(controller.dt_s);
  const M3 I = identity();
  if (controller.integrator == Integrator::kEuler) {
    m.M = madd(M3{}, m.K, h);  // w = h K c + R
  } else {
    // eps_i = A_i c + r_i (stage errors / rho); w = (h/6) K sum b_i A_i c + R.
    const Interval half = h * 0.5;
    m.A2 = madd(I, m.K, -half);
    m.A3 = madd(I, mmul(m.K, m.A2), -half);
    m.A4 = madd(I, mmul(m.K, m.A3), -h);
    M3 sum = madd(madd(madd(I, m.A2, 2.0), m.A3, 2.0), m.A4, 1.0);
    m.M = madd(M3{}, mmul(m.K, sum), h / 6.0);
    cancellingCoefficients(&m);
  }
  const M3 MtK = mmul(transpose(m.M), m.K);
  // T = 2 K M - M^T K M - G K, Z = K - M^T K.
  m.T = madd(madd(madd(M3{}, mmul(m.K, m.M), 2.0), mmul(MtK, m.M), -1.0), m.K, -Interval(margin));
  m.Z = madd(m.K, MtK, -1.0);
  return m;
}

namespace {

V3 jointBox(const StateBox& b) {
  return {Interval(b.lo[0], b.hi[0]), Interval(b.lo[1], b.hi[1]), Interval(b.lo[2], b.hi[2])};
}

// RK4 only: with explicit Euler the cut made leg_other_euler.yaml's tree at
// dt = 0.0405 s `unknown` within 5e5 boxes (97.9 % proved) where the whole
// boxes certify it in 493 234 (docs/verification.md, "The region's σ bound").
bool cutsRegion(const StepModel& model) {
  return model.sigma_min_m > 0.0 && model.controller.integrator == Integrator::kRk4;
}

// regionBox with the box's kinematics (kinematics(leg, jointBox(box))) given.
StateBox regionCut(const StepModel& model, const StateBox& box, const Kin& kin) {
  const double S = model.sigma_min_m;
  if (!cutsRegion(model)) return box;
  const LegParams& leg = model.leg;
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval sigma = enclosure_detail::sigmaMin(leg, kin);
  if (sigma.lo >= S || sigma.hi < S) return box;
  // sigmaMin reads the reach (theta2, theta2 + theta3) and P's c3 and det
  // (theta3): a slice of q2 keeps the box's c3 and det, one of q3 the cos(theta2)
  // of the box's q2 range; the rest is what kinematics computes over the slice.
  Kin part = kin;
  const auto sigmaOver = [&](const StateBox& b, std::size_t d) {
    const Interval t2 = Interval(b.lo[1], b.hi[1]) + leg.theta_offset_rad(1);
    const Interval t3 = Interval(b.lo[2], b.hi[2]) + leg.theta_offset_rad(2);
    if (d == 1) {
      part.c2 = iv::sinCos(t2).c;
    } else {
      const iv::SinCos sc3 = iv::sinCos(t3);
      part.c3 = sc3.c;
      part.det = -(Interval(L2) * L3 * sc3.s);
    }
    part.c23 = iv::sinCos(t2 + t3).c;
    part.reach = Interval(leg.a_m(0)) + (L2 * part.c2 + L3 * part.c23);
    return enclosure_detail::sigmaMin(leg, part);
  };
  // A slice is cut only when sigma_min < S (1 - kBranchSlack) on it: the
  // checker, which cuts where sigma_min < S, then cuts at least as much.
  const double below = S * (1.0 - kBranchSlack);
  StateBox out = box;
  for (const std::size_t d : {std::size_t{1}, std::size_t{2}}) {
    if (d == 2) part.c2 = iv::sinCos(Interval(out.lo[1], out.hi[1]) + leg.theta_offset_rad(1)).c;
    for (const bool low_end : {true, false}) {
      const double width = out.hi[d] - out.lo[d];
      // Every slice tried below holds the thinnest one: where that is not cut,
      // none is (interval enclosures grow with their argument).
      StateBox thinnest = out;
      const double thin = std::ldexp(width, -kShaveSteps);
      if (low_end) {
        thinnest.hi[d] = out.lo[d] + thin;
      } else {
        thinnest.lo[d] = out.hi[d] - thin;
      }
      if (!(thinnest.lo[d] < thinnest.hi[d]) || !(sigmaOver(thinnest, d).hi < below)) continue;
      double step = width;
      for (int k = 0; k < kShaveSteps; ++k) {
        step *= 0.5;
        StateBox slice = out;
        if (low_end) {
          slice.hi[d] = out.lo[d] + step;
        } else {
          slice.lo[d] = out.hi[d] - step;
        }
        if (!(slice.lo[d] < slice.hi[d]) || !(sigmaOver(slice, d).hi < below)) continue;
        (low_end ? out.lo[d] : out.hi[d]) = low_end ? slice.hi[d] : slice.lo[d];
      }
    }
  }
  return out;
}

}  // namespace

StateBox regionBox(const StepModel& model, const StateBox& box) {
  if (!cutsRegion(model)) return box;
  return regionCut(model, box, enclosure_detail::kinematics(model.leg, jointBox(box)));
}

BoxEnclosure encloseStep(const StepModel& model, const StateBox& leaf) {
  using namespace enclosure_detail;
  BoxEnclosure out;
  out.region_box = leaf;  // cut below (regionBox), after the checks that the cut leaves as they are
  const StateBox& box = out.region_box;
  const LegParams& leg = model.leg;
  const ControllerParams& ctl = model.controller;
  const V3 c = faceVector(box);
  // The region: error_min <= |e|_2 = rho |c| <= radius, |u| <= 1, sigma_min(J(q)) >= S;
  // rho is cut to the states of the box in the annulus.
  const std::optional<Interval> rho_cut = regionRho(model, box, c);
  if (!rho_cut) {
    out.outcome = BoxOutcome::kExcludedBall;
    return out;
  }
  const Interval rho = *rho_cut;
  // A moving target: every stage's rates are J^+(nu + K eps_i) and its error
  // eps_i = c + tau_i nu - (FK(q + D_i) - FK(q)) / rho (tau = 0, h/2, h/2, h).
  const std::optional<V3> nu = targetVelocityOverRho(model, box, rho);
  const auto law = [&](const V3& eps) { return nu ? add(*nu, mul(model.K, eps)) : mul(model.K, eps); };
  // The cut changes q2 and q3 only (not c, rho or u); the leaf's kinematics
  // stay where it leaves the box whole.
  Kin kq = kinematics(leg, jointBox(leaf));
  out.region_box = regionCut(model, leaf, kq);
  if (std::memcmp(&box.lo, &leaf.lo, sizeof box.lo) != 0 || std::memcmp(&box.hi, &leaf.hi, sizeof box.hi) != 0)
    kq = kinematics(leg, jointBox(box));
  const V3 Q = jointBox(box);
  const Interval sigma_q = sigmaMin(leg, kq);
  if (model.sigma_min_m > 0.0 && sigma_q.hi < model.sigma_min_m) {
    out.outcome = BoxOutcome::kExcludedSigma;
    return out;
  }

  const Interval h(ctl.dt_s);
  const Interval half = h * 0.5;
  const V3 Kc = law(c);
  const bool rk4 = ctl.integrator == Integrator::kRk4;
  const double threshold = ctl.damping.sigma_threshold_m * (1.0 + kBranchSlack);
  const bool speed_limited = std::isfinite(ctl.max_joint_speed_rad_s);
  const double speed_max = ctl.max_joint_speed_rad_s * (1.0 - kBranchSlack);
  const auto tooFast = [&](const V3& k) {
    return speed_limited && !(mag(scale(rho, k)) <= speed_max);
  };
  const auto finite = [](const V3& v) {
    return v[0].isFinite() && v[1].isFinite() && v[2].isFinite();
  };
  out.sigma_lo = sigma_q.lo;
  const bool undamped_at_q = out.sigma_lo >= threshold;
  const V3 k1 = controlRates(ctl.damping, kq, sigma_q, Kc);
  if (!finite(k1)) {
    out.outcome = undamped_at_q ? BoxOutcome::kUndecidedBound : BoxOutcome::kUndecidedDamping;
    out.damping_at_q = !undamped_at_q;
    return out;
  }
  // How far the step reaches in q2, q3 (refined below): splitDimension cuts a
  // box across the sigma boundary in q while it is wider than that.
  out.growth_23 = (h * rho.hi).hi * std::max(k1[1].mag(), k1[2].mag());
  if (tooFast(k1)) {
    out.outcome = BoxOutcome::kUndecidedSpeed;
    return out;
  }

  // Two enclosures of the same step; each holds the true value, so their
  // intersection does too. The direct form (A) evaluates every stage error as
  // c - (FK(q + rho s_i) - FK(q)) / rho with footDifference and every stage's
  // rates with the control law as implemented (damped or not): it narrows with
  // the box, whatever dt. The mean-value form (B) writes the step as its exact
  // linear part M c plus remainders bounded by FK's second derivatives over a
  // box B holding the whole step: its dominant term is exact, so it is the
  // tight one for small steps and wide boxes in c; it needs the plain inverse
  // at every stage.
  struct Stages {
    bool ok = false;
    V3 k2, k3, k4, delta;  // stage rates and the step / rho (unclamped)
  };
  // B: the stages, within B = Q + G, G one-sided where a joint moves one way
  // (a box symmetric about Q reached twice as far towards the singular set as
  // the step goes). Each stage's displacement is computed from the stages
  // before it, so checking that it lies in G before the next stage uses B is an
  // induction: when every check passes, every point the step evaluates lies in B.
  Stages Bm;
  V3 r2, r3, r4, D2, D3, D4;
  Kin kb, ks2, ks3, ks4;  // over B and over the stage points q + D_i
  V3 G;
  // A moving target's joint rates, p_i = rho k_i = J(q_i)^-1 (V u + rho K eps_i)
  // (docs/verification.md, "A moving target"): rho k_i with k_i holding
  // nu = (V / rho) u counts rho twice (its range over the box, e.g. a factor 2
  // at the inner edge, enters the displacements twice over), p_i once.
  // rho r_i (the stage remainders times rho) and the step rho delta likewise;
  // each p is intersected with rho k_i, both being enclosures.
  V3 Vu, p1;
  std::optional<V3> step;  // rho delta, the step in joint space (moving target)
  if (undamped_at_q) {
    if (nu) {  // the plain inverse at q, as k1's
      Vu = scale(Interval(model.target_speed_m_s), regionVelocity(box));
      p1 = meet(scale(rho, k1), jacobianInverseTimes(kq, add(Vu, scale(rho, mul(model.K, c)))));
    }
    {
      const Interval reach = (rk4 ? Interval(0.0, 1.25) : Interval(0.0, 1.0)) * (h * rho);
      for (std::size_t j = 0; j < 3; ++j) G[j] = hull(Interval(0.0), reach * k1[j]);
      if (nu) {
        const Interval reach_p = (rk4 ? Interval(0.0, 1.25) : Interval(0.0, 1.0)) * h;
        for (std::size_t j = 0; j < 3; ++j) G[j] = hull(Interval(0.0), reach_p * p1[j]);
      }
    }
    const auto inG = [&](const V3& D) {
      for (std::size_t j = 0; j < 3; ++j)
        if (D[j].lo < G[j].lo || D[j].hi > G[j].hi) return false;
      return true;
    };
    // Grows G to hold D, with room for the next pass's slightly larger rates.
    const auto growTo = [&](const V3& D) {
      for (std::size_t j = 0; j < 3; ++j) {
        const Interval H = hull(G[j], D[j]);
        const double pad = 0.25 * (H.hi - H.lo);
        G[j] = Interval(H.lo < G[j].lo ? H.lo - pad : G[j].lo, H.hi > G[j].hi ? H.hi + pad : G[j].hi);
      }
    };
    // The plain inverse at a stage point, or false (the form does not apply).
    // p (moving target): rho k from V u + K (rho A_i c + rho r_i).
    const auto stageRates = [&](const V3& D, const V3& eps, V3* k, Kin* ks, const V3* Ac = nullptr,
                                const V3* pr = nullptr, V3* p = nullptr) {
      *ks = kinematics(leg, add(Q, D));
      if (!(sigmaMin(leg, *ks).lo >= threshold)) return false;
      *k = jacobianInverseTimes(*ks, law(eps));
      if (p != nullptr)
        *p = meet(scale(rho, *k),
                  jacobianInverseTimes(*ks, add(Vu, mul(model.K, add(scale(rho, *Ac), *pr)))));
      return finite(*k);
    };
    bool applies = true;
    for (int growth = 0; growth <= kMaxGrowths && applies && !Bm.ok; ++growth) {
      kb = kinematics(leg, add(Q, G));
      if (rk4 && nu) {
        V3 p2, p3, p4;
        D2 = scale(half, p1);
        if (!inG(D2)) { growTo(D2); continue; }
        const V3 A2c = mul(model.A2, c);
        r2 = scale(-half, jacobianDerivativeTimes(leg, kb, scale(0.5, D2), k1));
        const V3 pr2 = scale(-half, jacobianDerivativeTimes(leg, kb, scale(0.5, D2), p1));
        applies = stageRates(D2, add(A2c, r2), &Bm.k2, &ks2, &A2c, &pr2, &p2);
        if (!applies) break;
        D3 = scale(half, p2);
        if (!inG(D3)) { growTo(D3); continue; }
        const V3 seg3 = sub(scale(Interval(0.0, 1.0), D3), D2);
        const V3 A3c = mul(model.A3, c);
        r3 = scale(-half, add(mul(model.K, r2), jacobianDerivativeTimes(leg, kb, seg3, Bm.k2)));
        const V3 pr3 = scale(-half, add(mul(model.K, pr2), jacobianDerivativeTimes(leg, kb, seg3, p2)));
        applies = stageRates(D3, add(A3c, r3), &Bm.k3, &ks3, &A3c, &pr3, &p3);
        if (!applies) break;
        D4 = scale(h, p3);
        if (!inG(D4)) { growTo(D4); continue; }
        const V3 seg4 = sub(scale(Interval(0.0, 1.0), D4), D3);
        const V3 A4c = mul(model.A4, c);
        r4 = scale(-h, add(mul(model.K, r3), jacobianDerivativeTimes(leg, kb, seg4, Bm.k3)));
        const V3 pr4 = scale(-h, add(mul(model.K, pr3), jacobianDerivativeTimes(leg, kb, seg4, p3)));
        applies = stageRates(D4, add(A4c, r4), &Bm.k4, &ks4, &A4c, &pr4, &p4);
        if (!applies) break;
        Bm.delta = scale(h / 6.0, add(add(k1, scale(2.0, add(Bm.k2, Bm.k3))), Bm.k4));
        step = meet(scale(rho, Bm.delta), scale(h / 6.0, add(add(p1, scale(2.0, add(p2, p3))), p4)));
      } else if (rk4) {
        D2 = scale(half * rho, k1);
        if (!inG(D2)) { growTo(D2); continue; }
        // eps2 = A2 c + r2, r2 = -(h/2) E2, E2 in H(B) (D2 / 2) k1.
        r2 = scale(-half, jacobianDerivativeTimes(leg, kb, scale(0.5, D2), k1));
        applies = stageRates(D2, add(mul(model.A2, c), r2), &Bm.k2, &ks2);
        if (!applies) break;
        D3 = scale(half * rho, Bm.k2);
        if (!inG(D3)) { growTo(D3); continue; }
        const V3 seg3 = sub(scale(Interval(0.0, 1.0), D3), D2);
        r3 = scale(-half, add(mul(model.K, r2), jacobianDerivativeTimes(leg, kb, seg3, Bm.k2)));
        applies = stageRates(D3, add(mul(model.A3, c), r3), &Bm.k3, &ks3);
        if (!applies) break;
        D4 = scale(h * rho, Bm.k3);
        if (!inG(D4)) { growTo(D4); continue; }
        const V3 seg4 = sub(scale(Interval(0.0, 1.0), D4), D3);
        r4 = scale(-h, add(mul(model.K, r3), jacobianDerivativeTimes(leg, kb, seg4, Bm.k3)));
        applies = stageRates(D4, add(mul(model.A4, c), r4), &Bm.k4, &ks4);
        if (!applies) break;
        Bm.delta = scale(h / 6.0, add(add(k1, scale(2.0, add(Bm.k2, Bm.k3))), Bm.k4));
      } else {
        Bm.delta = scale(h, k1);
        if (nu) step = meet(scale(rho, Bm.delta), scale(h, p1));
      }
      const V3 reached = step ? *step : scale(rho, Bm.delta);
      if (!inG(reached)) { growTo(reached); continue; }
      Bm.ok = true;
    }
  }
  // The clamp after the step: q_next = clamp(q + rho delta) = q + theta (rho delta)
  // with theta_j in [0, 1] for the joints that may reach a limit.
  struct Clamp {
    bool excluded = false;  // (--exclude-clamped) every step of the box clamps a joint
    bool any = false;
    V3 blocked;             // 1 - theta: [0, 1] where a clamp may act, else 0
    V3 delta_seg;           // (q_next - q) / rho: delta, or hull(0, delta) where a clamp may act
  };
  const auto clampOf = [&](const V3& delta) {
    Clamp cl;
    cl.delta_seg = delta;
    for (int j = model.rotation_symmetric ? 1 : 0; j < 3; ++j) {
      const Interval next = Q[j] + rho * delta[j];
      const bool certainly = next.lo > leg.q_max_rad(j) || next.hi < leg.q_min_rad(j);
      const bool possibly = next.hi > leg.q_max_rad(j) || next.lo < leg.q_min_rad(j);
      if (model.exclude_clamped && certainly) cl.excluded = true;
      cl.blocked[j] = Interval(0.0);
      if (!model.exclude_clamped && possibly) {
        cl.blocked[j] = Interval(0.0, 1.0);
        cl.delta_seg[j] = hull(Interval(0.0), delta[j]);
        cl.any = true;
      }
    }
    return cl;
  };
  // R = w - M c, w = (FK(q_next) - FK(q)) / rho - h nu, by the mean-value form
  // (a moving target's nu cancels exactly: J(q_i) k_i = nu + K eps_i at every
  // stage and sum_i (h/6) b_i nu = h nu, the target's own motion; nu enters
  // only through the rates k_i, docs/verification.md "A moving target"):
  // w = (h/6) sum b_i (K eps_i + F_i), F_i in H(B) ([0,1] Dstep - D_i) k_i
  // (F_1 with Dstep / 2); Euler: w = h (K c + F_1).
  const auto meanValueRemainder = [&](const V3& delta, const Clamp& cl) {
    V3 Dseg = scale(rho, cl.delta_seg);
    if (step) {
      for (std::size_t j = 0; j < 3; ++j)
        Dseg[j] = intersect(Dseg[j], cl.blocked[j].hi > 0.0 ? hull(Interval(0.0), (*step)[j]) : (*step)[j]);
    }
    const V3 seg_all = scale(Interval(0.0, 1.0), Dseg);
    V3 R;
    const V3 F1 = jacobianDerivativeTimes(leg, kb, scale(0.5, Dseg), k1);
    if (rk4) {
      const V3 F2 = jacobianDerivativeTimes(leg, kb, sub(seg_all, D2), Bm.k2);
      const V3 F3 = jacobianDerivativeTimes(leg, kb, sub(seg_all, D3), Bm.k3);
      const V3 F4 = jacobianDerivativeTimes(leg, kb, sub(seg_all, D4), Bm.k4);
      const V3 Kr = mul(model.K, add(scale(2.0, add(r2, r3)), r4));
      const V3 F = add(add(F1, scale(2.0, add(F2, F3))), F4);
      R = scale(h / 6.0, add(Kr, F));
    } else {
      R = scale(h, F1);
    }
    if (cl.any) {
      const V3 lost = {cl.blocked[0] * delta[0], cl.blocked[1] * delta[1], cl.blocked[2] * delta[2]};
      R = sub(R, jacobianTimes(kb, lost));
    }
    return R;
  };
  std::optional<V3> R_mean_value;  // meanValueRemainder(Bm.delta, clampOf(Bm.delta))
  // RK4's cancelling form (docs/verification.md, "The cancelling form"; the
  // coefficients in cancellingCoefficients): R = sum C[x][y] H(q)[rho b_x] b_y
  // plus third-derivative remainders over B, b = (k1, k2 - k1, k3 - k1, k4 - k1)
  // with k_i - k1 = J(q_i)^-1 [K (E_i c + r_i) - (J(q_i) - J(q)) k1] enclosed
  // as the small quantity it is. Needs the B stages and no clamp that may act.
  // A moving target's nu cancels in every identity the form uses (J(q_i) k_i =
  // nu + K eps_i, J(q) k1 = nu + K c, sum_i beta_i nu = h nu; docs/verification.md,
  // "A moving target"): only the rates carry it, and rho k1 and the step are
  // taken from p1 and `step`, which count rho once.
  const auto cancellingRemainder = [&]() -> std::optional<V3> {
    const std::array<const V3*, 3> rs = {&r2, &r3, &r4}, Ds = {&D2, &D3, &D4}, ks = {&Bm.k2, &Bm.k3, &Bm.k4};
    const std::array<const Kin*, 3> kin = {&ks2, &ks3, &ks4};
    // The remainders. int_0^1 (J(q + s v) - J(q + u) - H(q)[s v - u]) k ds =
    // int int int T(xi)[u + t (s v - u), s v - u] k du dt ds with xi in B: split
    // into nonnegative weights times fixed pairs, (1 - t) s [u, v], -(1 - t)
    // [u, u], t s^2 [v, v], -t s [v, u], each integral of T(xi)[.,.] k against a
    // nonnegative weight lies in the weight's integral times T(B)[.,.] k (a
    // box, convex), and T(xi)[v, u] = T(xi)[u, v]: the sum lies in (1/6)
    // T(B)[v, v] k - (1/2) T(B)[u, u] k + (1/4) (X - X), X = T(B)[u, v] k.
    const Interval sixth = Interval(1.0) / 6.0, quarter(0.25), halfw(0.5);
    const auto remainder = [&](const V3* u, const V3& v, const V3& k) {
      V3 r = scale(sixth, jacobianSecondDerivativeTimes(leg, kb, v, v, k));
      if (u == nullptr) return r;  // u = 0
      const V3 X = jacobianSecondDerivativeTimes(leg, kb, *u, v, k);
      r = sub(r, scale(halfw, jacobianSecondDerivativeTimes(leg, kb, *u, *u, k)));
      return add(r, scale(quarter, sub(X, X)));
    };
    // The stages again at q: r_i = -tau_i (K r_{i-1} + Gamma_i), Gamma_i =
    // H(q)[D_i / 2 - D_{i-1}] k_{i-1} + remainder, and b_{i-1} = k_i - k1 =
    // J(q_i)^-1 [K (E_i c + r_i) - (J(q_i) - J(q)) k1] with (J(q_i) - J(q)) k1 =
    // H(q)[D_i] k1 + int_0^1 (H(q + t D_i) - H(q))[D_i] k1 dt, the last in
    // (1/2) T(B)[D_i, D_i] k1 (weight t); each intersected with the form above's.
    const std::array<Interval, 3> tau = {half, half, h};
    const std::array<const V3*, 3> prev = {nullptr, &D2, &D3};
    std::array<V3, 4> b;
    std::array<V3, 3> r_at_q, rate;  // r_i, and k_i = k1 + b_{i-1}
    b[0] = k1;
    const V3* rate_prev = &k1;
    for (std::size_t i = 0; i < 3; ++i) {
      V3 arm = scale(halfw, *Ds[i]);
      if (prev[i] != nullptr) arm = sub(arm, *prev[i]);
      const V3 gamma = add(jacobianDerivativeTimes(leg, kq, arm, *rate_prev), remainder(prev[i], *Ds[i], *rate_prev));
      const V3 ri = scale(-tau[i], i == 0 ? gamma : add(mul(model.K, r_at_q[i - 1]), gamma));
      r_at_q[i] = meet(ri, *rs[i]);
      const V3 bend = add(jacobianDerivativeTimes(leg, kq, *Ds[i], k1),
                          scale(halfw, jacobianSecondDerivativeTimes(leg, kb, *Ds[i], *Ds[i], k1)));
      const V3 inner = sub(mul(model.K, add(mul(model.E[i], c), r_at_q[i])), bend);
      const V3 small = jacobianInverseTimes(*kin[i], inner);
      const V3 plain = sub(*ks[i], k1);
      for (std::size_t j = 0; j < 3; ++j) b[i + 1][j] = small[j].isFinite() ? intersect(small[j], plain[j]) : plain[j];
      rate[i] = meet(*ks[i], add(k1, b[i + 1]));
      rate_prev = &rate[i];
    }
    std::optional<V3> R;
    const auto accumulate = [&](const V3& x) { R = R ? add(*R, x) : x; };
    for (std::size_t x = 0; x < 4; ++x) {
      const V3 rb = x == 0 && nu ? p1 : scale(rho, b[x]);
      for (std::size_t y = x; y < 4; ++y) {
        const M3& C = model.C[x][y];
        bool zero = true;
        for (const V3& row : C)
          for (const Interval& v : row) zero = zero && exactZero(v);
        if (!zero) accumulate(mul(C, jacobianDerivativeTimes(leg, kq, rb, b[y])));
      }
    }
    const std::array<const V3*, 3> rates_prev = {&k1, &rate[0], &rate[1]};
    for (std::size_t i = 0; i < 3; ++i) accumulate(mul(model.Pg[i], remainder(prev[i], *Ds[i], *rates_prev[i])));
    const V3 full = step ? *step : scale(rho, Bm.delta);
    const Interval h6 = h / 6.0, h3 = h / 3.0;
    accumulate(scale(h6, remainder(nullptr, full, k1)));
    accumulate(scale(h3, remainder(&D2, full, rate[0])));
    accumulate(scale(h3, remainder(&D3, full, rate[1])));
    accumulate(scale(h6, remainder(&D4, full, rate[2])));
    if (!R || !finite(*R)) return std::nullopt;
    return R;
  };
  // N' = c^T T c + 2 c^T Z R - R^T K R > 0 proves the box; else, after the
  // last try, refineWithAffine may.
  bool damping_seen = !undamped_at_q;  // the direct form below met the damped law
  const auto decide = [&](const V3& R, bool last) {
    out.damped = damping_seen;
    for (const Interval& x : R) {
      if (!(x.lo <= x.hi)) {  // two sound enclosures always meet: never taken
        out.outcome = BoxOutcome::kUndecidedBound;
        return;
      }
    }
    const Interval n = quadratic(model.T, c) + 2.0 * dot(c, mul(model.Z, R)) -
                       dot(R, mul(model.K, R));
    const Interval v = quadratic(model.K, c);
    out.decrease = n / v;
    if (n.lo > 0.0 && v.lo > 0.0) {
      out.outcome = BoxOutcome::kProved;
      out.proved_by = last ? ProofForm::kDirect : ProofForm::kMeanValue;
      out.ratio_bound = (Interval(1.0) - Interval(model.margin) - Interval(n.lo) / Interval(v.hi)).hi;
      return;
    }
    out.outcome = BoxOutcome::kUndecidedBound;
    // The affine form pays where the step moves the joints far (its gain is
    // the stages' compounding, which grows with the step); below, the
    // mean-value form's remainders are already second order.
    if (last) {
      const bool large_step = out.growth_23 >= kAffineMinStep_rad;
      out.affine_applies = large_step || damping_seen;
      // Explicit Euler's one stage makes the form cheap (about two
      // enclosures), so the trial bisections use it too (AffineScope::kTrial);
      // not RK4's (five) nor the damped law's (docs/verification.md, "The affine form").
      out.affine_in_trials = large_step && !rk4 && !damping_seen;
      out.affine_open = !damping_seen;
    }
  };
  const auto speedLimited = [&](const Stages& st) {
    return rk4 && (tooFast(st.k2) || tooFast(st.k3) || tooFast(st.k4));
  };

  // The mean-value form alone proves most boxes of small steps: the direct
  // form is computed only for the others.
  std::optional<V3> R_cancelling;  // cancellingRemainder(), where it applies
  if (Bm.ok && !speedLimited(Bm)) {
    const Clamp cl = clampOf(Bm.delta);
    if (cl.excluded) {
      out.outcome = BoxOutcome::kExcludedClamped;
      return out;
    }
    out.growth_23 = std::max(rho.hi * Bm.delta[1].mag(), rho.hi * Bm.delta[2].mag());
    R_mean_value = meanValueRemainder(Bm.delta, cl);
    decide(*R_mean_value, false);
    if (out.outcome == BoxOutcome::kProved) return out;
    if (model.cancelling_form && rk4 && !cl.any) {
      R_cancelling = cancellingRemainder();
      if (R_cancelling) {
        R_mean_value = meet(*R_mean_value, *R_cancelling);
        decide(*R_mean_value, false);
        if (out.outcome == BoxOutcome::kProved) return out;
      }
    }
  }

  // A: the stages.
  Stages A;
  {
    const auto rates = [&](const V3& si, const V3& eps, V3* k) {
      const Kin ks = kinematics(leg, add(Q, scale(rho, si)));
      const Interval sigma = sigmaMin(leg, ks);
      if (!(sigma.lo >= threshold)) damping_seen = true;
      *k = controlRates(ctl.damping, ks, sigma, law(eps));
      return finite(*k);
    };
    const auto stageError = [&](const V3& si, Interval tau) {
      const V3 eps = sub(c, footDifference(leg, kq, Q, rho, si));
      return nu ? add(eps, scale(tau, *nu)) : eps;
    };
    if (rk4) {
      const V3 s2 = scale(half, k1);
      A.ok = rates(s2, stageError(s2, half), &A.k2);
      const V3 s3 = scale(half, A.k2);
      A.ok = A.ok && rates(s3, stageError(s3, half), &A.k3);
      const V3 s4 = scale(h, A.k3);
      A.ok = A.ok && rates(s4, stageError(s4, h), &A.k4);
      if (A.ok) A.delta = scale(h / 6.0, add(add(k1, scale(2.0, add(A.k2, A.k3))), A.k4));
    } else {
      A.ok = true;
      A.delta = scale(h, k1);
    }
  }

  if (!A.ok && !Bm.ok) {
    out.outcome = damping_seen ? BoxOutcome::kUndecidedDamping : BoxOutcome::kUndecidedBound;
    return out;
  }
  const auto both = [&](const V3& a, const V3& b) -> V3 {
    if (!A.ok) return b;
    if (!Bm.ok) return a;
    return {intersect(a[0], b[0]), intersect(a[1], b[1]), intersect(a[2], b[2])};
  };
  Stages S;
  S.k2 = both(A.k2, Bm.k2);
  S.k3 = both(A.k3, Bm.k3);
  S.k4 = both(A.k4, Bm.k4);
  S.delta = both(A.delta, Bm.delta);
  if (speedLimited(S)) {
    out.outcome = BoxOutcome::kUndecidedSpeed;
    return out;
  }
  const Clamp cl = clampOf(S.delta);
  if (cl.excluded) {
    out.outcome = BoxOutcome::kExcludedClamped;
    return out;
  }
  out.growth_23 = std::max(rho.hi * S.delta[1].mag(), rho.hi * S.delta[2].mag());
  V3 R;
  if (A.ok) {
    // w = (FK(q_next) - FK(q)) / rho - h nu: the target moved by h v.
    const V3 chord = footDifference(leg, kq, Q, rho, cl.delta_seg);
    R = sub(nu ? sub(chord, scale(h, *nu)) : chord, mul(model.M, c));
  }
  if (Bm.ok) {
    // Where the direct form does not narrow the step (S.delta is Bm.delta bit
    // for bit, hence the same clamp), the remainder is the one computed above.
    const bool same_delta = std::memcmp(S.delta.data(), Bm.delta.data(), sizeof(V3)) == 0;
    V3 Rb = R_mean_value && same_delta ? *R_mean_value : meanValueRemainder(S.delta, cl);
    if (R_cancelling && !same_delta) Rb = meet(Rb, *R_cancelling);
    R = A.ok ? meet(R, Rb) : Rb;
  }
  decide(R, true);
  return out;
}

}  // namespace quadtrack::verify
