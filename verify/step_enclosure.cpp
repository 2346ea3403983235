#include "verify/step_enclosure.hpp"

#include <algorithm>
#include <cmath>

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
constexpr int kMaxGrowths = 4;

V3 add(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 scale(Interval s, const V3& a) { return {s * a[0], s * a[1], s * a[2]}; }
V3 mul(const M3& m, const V3& v) {
  V3 r;
  for (int i = 0; i < 3; ++i) r[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
  return r;
}
Interval dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
// c^T A c with the squares taken tight.
Interval quadratic(const M3& A, const V3& c) {
  Interval r = A[0][0] * sqr(c[0]) + A[1][1] * sqr(c[1]) + A[2][2] * sqr(c[2]);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) r += (A[i][j] + A[j][i]) * (c[i] * c[j]);
  return r;
}
M3 mmul(const M3& a, const M3& b) {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
  return r;
}
M3 madd(const M3& a, const M3& b, Interval sb) {
  M3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][j] + sb * b[i][j];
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

}  // namespace

namespace enclosure_detail {

Kin kinematics(const LegParams& leg, const V3& q) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval t1 = q[0] + leg.theta_offset_rad(0);
  const Interval t2 = q[1] + leg.theta_offset_rad(1);
  const Interval t3 = q[2] + leg.theta_offset_rad(2);
  const Interval t23 = t2 + t3;
  Kin k;
  k.s1 = sin(t1), k.c1 = cos(t1), k.s2 = sin(t2), k.c2 = cos(t2);
  k.s23 = sin(t23), k.c23 = cos(t23), k.s3 = sin(t3), k.c3 = cos(t3);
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

V3 jacobianDerivativeTimes(const LegParams& leg, const Kin& k, const V3& d, const V3& b) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const Interval m = k.reach * b[0];
  const Interval n = k.du2 * b[1] + k.du3 * b[2];
  const Interval u = -k.dw2;
  const Interval d23 = d[1] + d[2];
  const Interval dm = (k.du2 * d[1] + k.du3 * d[2]) * b[0];
  const Interval dn = (-(u * d[1]) - L3 * k.c23 * d[2]) * b[1] - L3 * k.c23 * d23 * b[2];
  const Interval dO = ((L2 * k.s2 + L3 * k.s23) * d[1] + L3 * k.s23 * d[2]) * b[1] +
                      L3 * k.s23 * d23 * b[2];
  return {k.c1 * dn - k.s1 * dm - d[0] * (k.c1 * m + k.s1 * n),
          k.c1 * dm + k.s1 * dn + d[0] * (k.c1 * n - k.s1 * m), dO};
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

}  // namespace enclosure_detail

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

StepModel makeStepModel(const LegParams& leg, const ControllerParams& controller,
                        double radius_m, double sigma_min_m, double margin, bool exclude_clamped) {
  StepModel m;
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
  }
  const M3 MtK = mmul(transpose(m.M), m.K);
  // T = 2 K M - M^T K M - G K, Z = K - M^T K.
  m.T = madd(madd(madd(M3{}, mmul(m.K, m.M), 2.0), mmul(MtK, m.M), -1.0), m.K, -Interval(margin));
  m.Z = madd(m.K, MtK, -1.0);
  return m;
}

BoxEnclosure encloseStep(const StepModel& model, const StateBox& box) {
  using namespace enclosure_detail;
  const LegParams& leg = model.leg;
  const ControllerParams& ctl = model.controller;
  BoxEnclosure out;
  const V3 Q = {Interval(box.lo[0], box.hi[0]), Interval(box.lo[1], box.hi[1]),
                Interval(box.lo[2], box.hi[2])};
  const V3 c = faceVector(box);
  // The region: |e|_2 = rho |c| <= radius, sigma_min(J(q)) >= S. The states of
  // the box in the ball have rho <= radius / min |c|: rho is cut there.
  const Interval c2 = sqr(c[0]) + sqr(c[1]) + sqr(c[2]);
  const double rho_in_ball = (Interval(model.radius_m) / sqrt(Interval(c2.lo))).hi;
  if (box.lo[5] > rho_in_ball ||
      (sqr(Interval(box.lo[5])) * c2).lo > (Interval(model.radius_m) * model.radius_m).hi) {
    out.outcome = BoxOutcome::kExcludedBall;
    return out;
  }
  const Interval rho(box.lo[5], std::min(box.hi[5], rho_in_ball));
  const Kin kq = kinematics(leg, Q);
  if (model.sigma_min_m > 0.0 && sigmaMin(leg, kq).hi < model.sigma_min_m) {
    out.outcome = BoxOutcome::kExcludedSigma;
    return out;
  }

  const Interval h(ctl.dt_s);
  const V3 Kc = mul(model.K, c);
  const V3 k1 = jacobianInverseTimes(kq, Kc);
  const bool rk4 = ctl.integrator == Integrator::kRk4;
  const double threshold = ctl.damping.sigma_threshold_m * (1.0 + kBranchSlack);
  const bool speed_limited = std::isfinite(ctl.max_joint_speed_rad_s);
  const double speed_max = ctl.max_joint_speed_rad_s * (1.0 - kBranchSlack);
  const auto tooFast = [&](const V3& k) {
    return speed_limited && !(mag(scale(rho, k)) <= speed_max);
  };
  out.sigma_lo = sigmaMin(leg, kq).lo;
  if (out.sigma_lo < threshold) {
    out.outcome = BoxOutcome::kUndecidedDamping;
    out.damping_at_q = true;
    return out;
  }
  if (tooFast(k1)) {
    out.outcome = BoxOutcome::kUndecidedSpeed;
    return out;
  }

  // B = Q + [-g, g] must hold every point of the step; grown until the
  // displacements computed within it fit.
  const Interval half = h * 0.5;
  // Per joint: a fast first joint (the foot near its axis) must not widen B in q2, q3.
  std::array<double, 3> g;
  for (std::size_t j = 0; j < 3; ++j) g[j] = (rk4 ? 2.0 : 1.01) * (h * rho.hi).hi * k1[j].mag();
  V3 r2, r3, r4, k2, k3, k4, D2, D3, D4, Dstep, delta;
  Kin kb;
  bool fits = false;
  for (int growth = 0; growth <= kMaxGrowths && !fits; ++growth) {
    const V3 B = {Q[0] + Interval(-g[0], g[0]), Q[1] + Interval(-g[1], g[1]),
                  Q[2] + Interval(-g[2], g[2])};
    kb = kinematics(leg, B);
    out.growth_23 = std::max(g[1], g[2]);
    if (sigmaMin(leg, kb).lo < threshold) {
      out.outcome = BoxOutcome::kUndecidedDamping;
      return out;
    }
    if (rk4) {
      D2 = scale(half * rho, k1);
      // eps2 = A2 c + r2, r2 = -(h/2) E2, E2 in H(B) (D2 / 2) k1.
      r2 = scale(-half, jacobianDerivativeTimes(leg, kb, scale(0.5, D2), k1));
      k2 = jacobianInverseTimes(kb, mul(model.K, add(mul(model.A2, c), r2)));
      D3 = scale(half * rho, k2);
      const V3 seg3 = sub(scale(Interval(0.0, 1.0), D3), D2);
      r3 = scale(-half, add(mul(model.K, r2), jacobianDerivativeTimes(leg, kb, seg3, k2)));
      k3 = jacobianInverseTimes(kb, mul(model.K, add(mul(model.A3, c), r3)));
      D4 = scale(h * rho, k3);
      const V3 seg4 = sub(scale(Interval(0.0, 1.0), D4), D3);
      r4 = scale(-h, add(mul(model.K, r3), jacobianDerivativeTimes(leg, kb, seg4, k3)));
      k4 = jacobianInverseTimes(kb, mul(model.K, add(mul(model.A4, c), r4)));
      delta = scale(h / 6.0, add(add(k1, scale(2.0, add(k2, k3))), k4));
    } else {
      delta = scale(h, k1);
    }
    Dstep = scale(rho, delta);
    fits = true;
    for (std::size_t j = 0; j < 3; ++j) {
      double need = Dstep[j].mag();
      if (rk4) need = std::max({need, D2[j].mag(), D3[j].mag(), D4[j].mag()});
      if (need > g[j]) {
        fits = false;
        g[j] = 2.0 * need;
      }
    }
  }
  if (!fits) {
    out.outcome = BoxOutcome::kUndecidedBound;
    return out;
  }
  if (rk4 && (tooFast(k2) || tooFast(k3) || tooFast(k4))) {
    out.outcome = BoxOutcome::kUndecidedSpeed;
    return out;
  }

  // The clamp after the step: q_next = clamp(q + rho delta) = q + theta (rho delta)
  // with theta_j in [0, 1] for the joints that may reach a limit.
  V3 blocked;  // 1 - theta: [0, 1] where a clamp may act, else 0
  V3 Dseg = Dstep;  // the step's displacements, over which the mean value is taken
  bool any_clamp = false;
  for (int j = 0; j < 3; ++j) {
    const Interval next = Q[j] + Dstep[j];
    const bool certainly = next.lo > leg.q_max_rad(j) || next.hi < leg.q_min_rad(j);
    const bool possibly = next.hi > leg.q_max_rad(j) || next.lo < leg.q_min_rad(j);
    if (model.exclude_clamped && certainly) {
      out.outcome = BoxOutcome::kExcludedClamped;
      return out;
    }
    blocked[j] = Interval(0.0);
    if (!model.exclude_clamped && possibly) {
      blocked[j] = Interval(0.0, 1.0);
      Dseg[j] = hull(Interval(0.0), Dstep[j]);
      any_clamp = true;
    }
  }

  // w = (h/6) sum b_i (K eps_i + F_i), F_i in H(B) ([0,1] Dstep - D_i) k_i
  // (F_1 with Dstep / 2); Euler: w = h (K c + F_1). R = w - M c.
  const V3 seg_all = scale(Interval(0.0, 1.0), Dseg);
  V3 R;
  const V3 F1 = jacobianDerivativeTimes(leg, kb, scale(0.5, Dseg), k1);
  if (rk4) {
    const V3 F2 = jacobianDerivativeTimes(leg, kb, sub(seg_all, D2), k2);
    const V3 F3 = jacobianDerivativeTimes(leg, kb, sub(seg_all, D3), k3);
    const V3 F4 = jacobianDerivativeTimes(leg, kb, sub(seg_all, D4), k4);
    const V3 Kr = mul(model.K, add(scale(2.0, add(r2, r3)), r4));
    const V3 F = add(add(F1, scale(2.0, add(F2, F3))), F4);
    R = scale(h / 6.0, add(Kr, F));
  } else {
    R = scale(h, F1);
  }
  if (any_clamp) {
    const V3 lost = {blocked[0] * delta[0], blocked[1] * delta[1], blocked[2] * delta[2]};
    R = sub(R, jacobianTimes(kb, lost));
  }

  const Interval n = quadratic(model.T, c) + 2.0 * dot(c, mul(model.Z, R)) -
                     dot(R, mul(model.K, R));
  const Interval v = quadratic(model.K, c);
  out.decrease = n / v;
  if (n.lo > 0.0 && v.lo > 0.0) {
    out.outcome = BoxOutcome::kProved;
    out.ratio_bound = (Interval(1.0) - Interval(model.margin) - Interval(n.lo) / Interval(v.hi)).hi;
  } else {
    out.outcome = BoxOutcome::kUndecidedBound;
  }
  return out;
}

}  // namespace quadtrack::verify
