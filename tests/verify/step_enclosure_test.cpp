// Every enclosure of the certificate search contains the values of the
// implementation at states sampled from its box: the kinematics (against
// legKinematics and Eigen's inverse), the second derivative of FK (against
// finite differences) and the step's decrease (against integrateStep).

#include "verify/step_enclosure.hpp"

#include "verify/affine_form.hpp"

#include <doctest/doctest.h>

#include <Eigen/LU>
#include <random>
#include "quadtrack/common/random.hpp"

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/verify/lyapunov.hpp"
#include "support/second_order_samples.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;
using iv::Interval;
using Eigen::Vector3d;
namespace ed = quadtrack::verify::enclosure_detail;

namespace {
constexpr int kBoxes = 300;        // random boxes per test
constexpr int kPointsPerBox = 20;  // sampled states per box

bool inside(const Interval& x, double v, double slack = 0.0) {
  return x.lo - slack <= v && v <= x.hi + slack;
}

struct RandomBox {
  std::mt19937_64 rng{11};
  std::uniform_real_distribution<double> unit{0.0, 1.0};

  // A q box of width up to `w` inside the paper leg's limits.
  ed::V3 qBox(const LegParams& leg, double w, Vector3d* lo, Vector3d* hi) {
    ed::V3 Q;
    for (int i = 0; i < 3; ++i) {
      const double width = w * unit(rng);
      (*lo)(i) = leg.q_min_rad(i) + (leg.q_max_rad(i) - leg.q_min_rad(i) - width) * unit(rng);
      (*hi)(i) = (*lo)(i) + width;
      Q[static_cast<std::size_t>(i)] = Interval((*lo)(i), (*hi)(i));
    }
    return Q;
  }
  Vector3d point(const Vector3d& lo, const Vector3d& hi) {
    return lo + (hi - lo).cwiseProduct(drawVector<3>(unit, rng));
  }

  // A box of states: q within the leg's limits (widths up to q_width), c on
  // `face` (a random one when face < 0) in a square of side up to 0.2, rho from
  // rho_min + [0, 0.01] over a width up to rho_width, and with `moving` u in a
  // cube of side up to 0.4 (else u = [0, 0]).
  StateBox stateBox(const LegParams& leg, double q_width, int face, double rho_min, double rho_width,
                    bool moving) {
    Vector3d lo, hi;
    qBox(leg, q_width, &lo, &hi);
    StateBox box;
    box.face = face >= 0 ? face : static_cast<int>(unit(rng) * 6.0) % 6;
    for (int i = 0; i < 3; ++i) {
      box.lo[static_cast<std::size_t>(i)] = lo(i);
      box.hi[static_cast<std::size_t>(i)] = hi(i);
    }
    for (std::size_t i = 3; i < 5; ++i) {
      box.lo[i] = -1.0 + 1.8 * unit(rng);
      box.hi[i] = box.lo[i] + 0.2 * unit(rng);
    }
    box.lo[kRhoDim] = rho_min + 0.01 * unit(rng);
    box.hi[kRhoDim] = box.lo[kRhoDim] + rho_width * unit(rng);
    for (std::size_t i = kVelocityDim; i < kBoxDims && moving; ++i) {
      box.lo[i] = -1.0 + 1.6 * unit(rng);
      box.hi[i] = box.lo[i] + 0.4 * unit(rng);
    }
    return box;
  }

  // A state of the box: q, e = rho c (c on the box's face) and u.
  struct State {
    Vector3d q, c, u;
    double rho = 0.0;
  };
  State state(const StateBox& box) {
    State s;
    const auto at = [&](std::size_t d) { return box.lo[d] + (box.hi[d] - box.lo[d]) * unit(rng); };
    s.q = point(Vector3d(box.lo[0], box.lo[1], box.lo[2]), Vector3d(box.hi[0], box.hi[1], box.hi[2]));
    for (int i = 0, free = 3; i < 3; ++i)
      s.c(i) = i == box.face / 2 ? (box.face % 2 == 0 ? 1.0 : -1.0) : at(static_cast<std::size_t>(free++));
    s.rho = at(kRhoDim);
    for (int i = 0; i < 3; ++i) {
      const std::size_t d = static_cast<std::size_t>(kVelocityDim + i);
      s.u(i) = box.lo[d] == box.hi[d] ? box.lo[d] : at(d);
    }
    return s;
  }
};
}  // namespace

TEST_CASE("the kinematic enclosures contain FK's Jacobian, its inverse and sigma_min at sampled q") {
  const LegParams leg = paper::leg();
  RandomBox r;
  for (int b = 0; b < kBoxes; ++b) {
    Vector3d lo, hi;
    const ed::V3 Q = r.qBox(leg, 0.3, &lo, &hi);
    const ed::Kin k = ed::kinematics(leg, Q);
    const Interval sigma = ed::sigmaMin(leg, k);
    const ed::V3 x = {Interval(0.3), Interval(-1.2), Interval(0.7)};
    const ed::V3 Jx = ed::jacobianTimes(k, x);
    const ed::V3 Jinv = ed::jacobianInverseTimes(k, x);
    for (int p = 0; p < kPointsPerBox; ++p) {
      const Vector3d q = r.point(lo, hi);
      const LegKinematics kin = legKinematics(leg, q);
      const Vector3d y = kin.J_HF_q * Vector3d(0.3, -1.2, 0.7);
      CHECK(inside(sigma, kin.sigmaMin(), 1e-15));
      for (int i = 0; i < 3; ++i) CHECK(inside(Jx[static_cast<std::size_t>(i)], y(i), 1e-15));
      if (Jinv[0].isFinite() && Jinv[1].isFinite() && Jinv[2].isFinite()) {
        const Vector3d z = kin.J_HF_q.inverse() * Vector3d(0.3, -1.2, 0.7);
        for (int i = 0; i < 3; ++i)
          CHECK(inside(Jinv[static_cast<std::size_t>(i)], z(i), 1e-9 * std::abs(z(i))));
      }
    }
  }
}

TEST_CASE("the second-derivative enclosure contains d/dt J(q + t d) b by finite differences") {
  const LegParams leg = paper::leg();
  RandomBox r;
  for (int b = 0; b < kBoxes; ++b) {
    Vector3d lo, hi;
    const ed::V3 Q = r.qBox(leg, 0.2, &lo, &hi);
    const Vector3d d = drawVector<3>(r.unit, r.rng) - Vector3d::Constant(0.5);
    const Vector3d bv(2.0 * r.unit(r.rng) - 1.0, 3.0, -1.0);
    const ed::V3 D = {Interval(d(0)), Interval(d(1)), Interval(d(2))};
    const ed::V3 B = {Interval(bv(0)), Interval(bv(1)), Interval(bv(2))};
    const ed::V3 H = ed::jacobianDerivativeTimes(leg, ed::kinematics(leg, Q), D, B);
    for (int p = 0; p < kPointsPerBox; ++p) {
      const Vector3d q = r.point(lo, hi);
      constexpr double t = 1e-6;
      const Vector3d fd = (footJacobian(leg, q + t * d) * bv - footJacobian(leg, q - t * d) * bv) /
                          (2.0 * t);
      for (int i = 0; i < 3; ++i) CHECK(inside(H[static_cast<std::size_t>(i)], fd(i), 1e-7));
    }
  }
}

TEST_CASE("the third-derivative enclosure contains d/ds H(q + s g)[d] b by finite differences") {
  const LegParams leg = paper::leg();
  RandomBox r;
  for (int b = 0; b < kBoxes; ++b) {
    Vector3d lo, hi;
    const ed::V3 Q = r.qBox(leg, 0.2, &lo, &hi);
    const Vector3d g = drawVector<3>(r.unit, r.rng) - Vector3d::Constant(0.5);
    const Vector3d d = drawVector<3>(r.unit, r.rng) - Vector3d::Constant(0.5);
    const Vector3d bv(2.0 * r.unit(r.rng) - 1.0, 3.0, -1.0);
    const auto point = [](const Vector3d& v) { return ed::V3{Interval(v(0)), Interval(v(1)), Interval(v(2))}; };
    const ed::V3 T = ed::jacobianSecondDerivativeTimes(leg, ed::kinematics(leg, Q), point(g), point(d), point(bv));
    for (int p = 0; p < kPointsPerBox; ++p) {
      const Vector3d q = r.point(lo, hi);
      constexpr double t = 1e-5;
      const auto H = [&](const Vector3d& at) { return ed::jacobianDerivativeTimes(leg, ed::kinematics(leg, point(at)), point(d), point(bv)); };
      const ed::V3 up = H(q + t * g), down = H(q - t * g);
      for (std::size_t i = 0; i < 3; ++i) CHECK(inside(T[i], (up[i].mid() - down[i].mid()) / (2.0 * t), 1e-7));
    }
  }
}

namespace {
struct CancellingCounts {
  int compared = 0, only_cancelling = 0, narrower = 0;
};
// RK4 at 20 ms on boxes up to 0.02 rad wide with 1-2 cm errors (the mean-value
// form's stage-by-stage remainders do not shrink with the box there), the
// target moving at up to `speed` (u in a sub-box of the cube, |e| >= error_min):
// every sampled state's decrease lies in the enclosure with the cancelling form.
CancellingCounts compareCancelling(double speed, double error_min) {
  const LegParams leg = paper::leg();
  ControllerParams ctl = paper::controller();
  ctl.dt_s = 0.02;
  const double margin = 0.001;
  const bool moving = speed > 0.0;
  StepModel with = makeStepModel(leg, ctl, 0.02, 0.01, margin, true, speed, error_min);
  StepModel without = with;
  without.cancelling_form = false;
  RandomBox r;
  CancellingCounts n;
  for (int b = 0; b < kBoxes; ++b) {
    const StateBox box = r.stateBox(leg, 0.02, b % 6, 0.01, 0.005, moving);
    const BoxEnclosure e = encloseStep(with, box), e0 = encloseStep(without, box);
    if (e.outcome != BoxOutcome::kProved && e.outcome != BoxOutcome::kUndecidedBound) continue;
    if (e.outcome == BoxOutcome::kProved && e0.outcome != BoxOutcome::kProved) ++n.only_cancelling;
    if (e.decrease.lo > e0.decrease.lo) ++n.narrower;
    for (int p = 0; p < kPointsPerBox; ++p) {
      const RandomBox::State st = r.state(box);
      const Vector3d ev = st.rho * st.c;
      if (ev.norm() > 0.02) continue;
      if (moving && (ev.norm() < error_min || st.u.norm() > 1.0)) continue;  // outside the region
      const LyapunovState s = evaluateState(leg, ctl, st.q, footPosition(leg, st.q) + ev, speed * st.u);
      if (s.clamped) continue;
      CHECK(inside(e.decrease, 1.0 - s.ratio - margin, 1e-9));
      if (e.outcome == BoxOutcome::kProved) CHECK(s.ratio <= e.ratio_bound + 1e-9);
      ++n.compared;
    }
  }
  CHECK(n.compared > 1000);
  CHECK(n.only_cancelling > 0);
  return n;
}
}  // namespace

TEST_CASE("the cancelling form contains integrateStep's decrease and proves boxes the mean-value form does not") {
  const CancellingCounts n = compareCancelling(0.0, 0.0);
  MESSAGE("cancelling form: " << n.compared << " states compared, " << n.narrower << " boxes narrowed, "
                              << n.only_cancelling << " proved with it and not without");
}

TEST_CASE("the cancelling form contains integrateStep's decrease with a moving target") {
  // Up to 0.1 m/s (nu up to 10 /s against K c's 5 /s): nu cancels in the
  // form's identities and stays in the rates (docs/verification.md, "A moving target").
  const CancellingCounts n = compareCancelling(0.1, 0.01);
  MESSAGE("cancelling form, moving target: " << n.compared << " states compared, " << n.only_cancelling
                                             << " boxes proved with it and not without");
}

namespace {
// Encloses the step over random boxes of the leg's joint space (faces, c and
// rho random too) and checks that every sampled state's decrease, by
// integrateStep, lies in the enclosure; returns how many states were compared.
// With target_speed > 0 the target moves (u random in a sub-box of the cube,
// |e| >= kErrorMin).
constexpr double kErrorMin_m = 0.001;
int compareSteps(const LegParams& leg, const ControllerParams& ctl, double sigma_min,
                 bool exclude, RandomBox& r, double target_speed = 0.0) {
  const double margin = 0.001;
  const bool moving = target_speed > 0.0;
  const StepModel model = makeStepModel(leg, ctl, 0.02, sigma_min, margin, exclude, target_speed,
                                        moving ? kErrorMin_m : 0.0);
  int compared = 0;
  for (int b = 0; b < kBoxes; ++b) {
    const StateBox box = r.stateBox(leg, 0.05, -1, 0.001, 0.005, moving);
    const BoxEnclosure e = encloseStep(model, box);
    if (e.outcome != BoxOutcome::kProved && e.outcome != BoxOutcome::kUndecidedBound) continue;
    for (int p = 0; p < kPointsPerBox; ++p) {
      const RandomBox::State st = r.state(box);
      const Vector3d ev = st.rho * st.c;
      if (ev.norm() > 0.02) continue;  // outside the ball: the enclosure cuts rho there
      if (moving && (st.u.norm() > 1.0 || ev.norm() < kErrorMin_m)) continue;  // outside the region
      const LyapunovState s =
          evaluateState(leg, ctl, st.q, footPosition(leg, st.q) + ev, target_speed * st.u);
      if (exclude && s.clamped) continue;
      // decrease = 1 - ratio - G; the double evaluation's own rounding is
      // ~1e-16 / rho relative.
      CHECK(inside(e.decrease, 1.0 - s.ratio - margin, 1e-9));
      if (e.outcome == BoxOutcome::kProved) CHECK(s.ratio <= e.ratio_bound + 1e-9);
      ++compared;
    }
  }
  return compared;
}
}  // namespace

TEST_CASE("the step enclosure contains the decrease of integrateStep at sampled states") {
  const LegParams leg = paper::leg();
  RandomBox r;
  for (Integrator integrator : {Integrator::kRk4, Integrator::kEuler}) {
    for (bool exclude : {true, false}) {
      ControllerParams ctl = paper::controller();
      ctl.integrator = integrator;
      ctl.dt_s = integrator == Integrator::kEuler ? 0.02 : 0.05;  // larger steps, larger remainders
      CHECK(compareSteps(leg, ctl, 0.01, exclude, r) > 500);
    }
  }
}

TEST_CASE("the step enclosure contains the decrease with a moving target") {
  // 0.3 m/s: nu = v / rho up to 300 /s at the boxes' smallest rho, so the
  // target's motion is the larger part of the stages' rates.
  const LegParams leg = paper::leg();
  RandomBox r;
  for (Integrator integrator : {Integrator::kRk4, Integrator::kEuler}) {
    for (bool exclude : {true, false}) {
      ControllerParams ctl = paper::controller();
      ctl.integrator = integrator;
      ctl.dt_s = integrator == Integrator::kEuler ? 0.01 : 0.02;
      CHECK(compareSteps(leg, ctl, 0.01, exclude, r, 0.3) > 300);
    }
  }
}

TEST_CASE("the step enclosure contains the decrease where the damped law acts, at q or at a stage") {
  // A damping threshold of 3 cm/rad makes a large part of the joint space
  // damped; with no sigma bound the region holds those states at q, and
  // dt = 0.2 s carries the RK4 stages of many others across the threshold.
  const LegParams leg = paper::leg();
  RandomBox r;
  ControllerParams ctl = paper::controller();
  ctl.damping.sigma_threshold_m = 0.03;
  ctl.damping.lambda_max_m = 0.02;
  for (double dt : {0.01, 0.2}) {
    ctl.dt_s = dt;
    CHECK(compareSteps(leg, ctl, 0.0, true, r) > 500);
    CHECK(compareSteps(leg, ctl, 0.0, false, r) > 500);
  }
}

TEST_CASE("the control-law enclosure contains the implementation's qdot, damped or not") {
  const LegParams leg = paper::leg();
  RandomBox r;
  ControllerParams ctl = paper::controller();
  ctl.K = Eigen::Matrix3d::Identity();  // controlLaw's v = K e = e
  ctl.damping.sigma_threshold_m = 0.03;
  ctl.damping.lambda_max_m = 0.02;
  int damped = 0, plain = 0;
  for (int b = 0; b < kBoxes; ++b) {
    Vector3d lo, hi;
    const ed::V3 Q = r.qBox(leg, 0.02, &lo, &hi);
    const ed::Kin k = ed::kinematics(leg, Q);
    const Vector3d v(0.3, -1.2, 0.7);
    const ed::V3 rates = ed::controlRates(ctl.damping, k, ed::sigmaMin(leg, k), {Interval(v(0)), Interval(v(1)), Interval(v(2))});
    if (!(rates[0].isFinite() && rates[1].isFinite() && rates[2].isFinite())) continue;
    for (int p = 0; p < kPointsPerBox; ++p) {
      const Vector3d q = r.point(lo, hi);
      const LegKinematics kin = legKinematics(leg, q);
      const ControlCommand cmd = controlLaw(ctl, kin.J_HF_q, kin.sigmaMin(), v, Vector3d::Zero());
      for (int i = 0; i < 3; ++i)
        CHECK(inside(rates[static_cast<std::size_t>(i)], cmd.qdot_rad_s(i), 1e-9 * std::abs(cmd.qdot_rad_s(i))));
      (cmd.lambda_m > 0.0 ? damped : plain) += 1;
    }
  }
  CHECK(damped > 100);
  CHECK(plain > 100);
}

TEST_CASE("the chord enclosure contains (FK(q + rho s) - FK(q)) / rho, also as rho -> 0") {
  const LegParams leg = paper::leg();
  RandomBox r;
  for (int b = 0; b < kBoxes; ++b) {
    Vector3d lo, hi;
    // Every other box narrow, so that the enclosure is tight and a wrong term shows.
    const bool narrow = b % 2 == 1;
    const ed::V3 Q = r.qBox(leg, narrow ? 1e-7 : 0.05, &lo, &hi);
    // rho from [0, tiny] to [0.01, 0.03]; s up to 60 rad per unit error (a
    // 2 cm error moving a joint by up to 1.2 rad).
    const double rho_lo = b % 3 == 0 ? 0.0 : 0.01 * r.unit(r.rng);
    const double rho_hi = rho_lo + (b % 3 == 0 ? 1e-12 : (narrow ? 1e-9 : 0.02) * r.unit(r.rng));
    ed::V3 S;
    Vector3d s_lo, s_hi;
    for (int i = 0; i < 3; ++i) {
      s_lo(i) = 120.0 * r.unit(r.rng) - 60.0;
      s_hi(i) = s_lo(i) + (narrow ? 1e-7 : 2.0) * r.unit(r.rng);
      S[static_cast<std::size_t>(i)] = Interval(s_lo(i), s_hi(i));
    }
    const ed::V3 d = ed::footDifference(leg, ed::kinematics(leg, Q), Q, Interval(rho_lo, rho_hi), S);
    for (int p = 0; p < kPointsPerBox; ++p) {
      const Vector3d q = r.point(lo, hi), s = r.point(s_lo, s_hi);
      const double rho = rho_lo + (rho_hi - rho_lo) * r.unit(r.rng);
      using V3L = Eigen::Matrix<long double, 3, 1>;
      const V3L a = leg.a_m.cast<long double>();
      const V3L theta = (q + leg.theta_offset_rad).cast<long double>();
      // The reference in long double; at rho ~ 0 the derivative J(q) s.
      const Vector3d ref =
          rho > 1e-9 ? ((footPositionDh<long double>(a, theta + static_cast<long double>(rho) * s.cast<long double>()) -
                         footPositionDh<long double>(a, theta)) /
                        static_cast<long double>(rho))
                           .cast<double>()
                     : Vector3d(footJacobian(leg, q) * s);
      const double slack = rho > 1e-9 ? 1e-12 / rho : 1e-8 * s.norm();
      for (int i = 0; i < 3; ++i) CHECK(inside(d[static_cast<std::size_t>(i)], ref(i), slack));
    }
    if (narrow) {
      for (const Interval& x : d) CHECK(x.width() < 1e-4 * (1.0 + x.mag()));
    }
  }
}

TEST_CASE("affine forms contain products, quotients, sin, cos and sinc at sampled points of their box") {
  // Two coordinates x, y in a box; every operation's form evaluated at the
  // point's symbols must contain the exact value (long double reference).
  using A = iv::Affine<2>;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int compared = 0;
  for (int b = 0; b < kBoxes; ++b) {
    const double x_lo = 6.0 * unit(rng) - 3.0, y_lo = 0.5 + 2.0 * unit(rng);
    const double x_hi = x_lo + (b % 2 == 0 ? 0.5 : 1e-6) * unit(rng), y_hi = y_lo + 0.3 * unit(rng);
    const A x = A::variable(Interval(x_lo, x_hi), 0), y = A::variable(Interval(y_lo, y_hi), 1);
    const std::array<A, 8> forms = {x * y, x / y, sin(x * y), cos(x - y), sinc(x), sqr(x) - 2.0 * y,
                                    sqrt(y), positivePart(x - 0.1 * y)};
    for (int p = 0; p < kPointsPerBox; ++p) {
      const double xv = x_lo + (x_hi - x_lo) * unit(rng), yv = y_lo + (y_hi - y_lo) * unit(rng);
      // The point's symbols: coordinate = mid + rad eps.
      const double ex = (xv - x.x0.lo) / x.x[0].lo, ey = (yv - y.x0.lo) / y.x[1].lo;
      REQUIRE(std::abs(ex) <= 1.0);
      REQUIRE(std::abs(ey) <= 1.0);
      const long double X = xv, Y = yv;
      const std::array<long double, 8> exact = {X * Y, X / Y, std::sin(X * Y), std::cos(X - Y),
                                                X == 0 ? 1.0L : std::sin(X) / X, X * X - 2 * Y,
                                                std::sqrt(Y), std::max(0.0L, X - 0.1L * Y)};
      for (std::size_t k = 0; k < forms.size(); ++k) {
        const A& f = forms[k];
        const Interval at = f.x0 + f.x[0] * Interval(ex) + f.x[1] * Interval(ey);
        const double slack = 1e-13 * (1.0 + std::abs(static_cast<double>(exact[k])));
        CHECK(inside(Interval(at.lo - f.err, at.hi + f.err), static_cast<double>(exact[k]), slack));
        CHECK(inside(f.range(), static_cast<double>(exact[k]), slack));
      }
      ++compared;
    }
  }
  CHECK(compared == kBoxes * kPointsPerBox);
  // A narrow box's forms are tight (second order in the width).
  const A x = A::variable(Interval(0.7, 0.7 + 1e-6), 0), y = A::variable(Interval(1.1, 1.1 + 1e-6), 1);
  CHECK(sin(x * y).err < 1e-11);
  CHECK(sinc(x).err < 1e-11);
  CHECK((x / y).err < 1e-11);
  CHECK(sqrt(y).err < 1e-11);
  // The positive part across 0 is a band as wide as the chord's gap, and exact away from 0.
  const A z = A::variable(Interval(-1.0, 3.0), 0);
  CHECK(positivePart(z).range().lo <= 0.0);
  CHECK(positivePart(z).range().hi >= 3.0);
  CHECK(positivePart(z).radius() <= 2.0);  // s = 3/4: 3/4 * 2 + 3/8 + 3/8
  CHECK(positivePart(z + 2.0).err == (z + 2.0).err);
}

TEST_CASE("the affine form of the step contains the decrease of integrateStep and proves boxes the other forms do not") {
  const LegParams leg = paper::leg();
  RandomBox r;
  for (Integrator integrator : {Integrator::kRk4, Integrator::kEuler}) {
    for (bool exclude : {true, false}) {
      ControllerParams ctl = paper::controller();
      ctl.integrator = integrator;
      ctl.dt_s = integrator == Integrator::kEuler ? 0.03 : 0.09;
      const double margin = 0.001;
      StepModel model = makeStepModel(leg, ctl, 0.02, 0.01, margin, exclude);
      int compared = 0, only_affine = 0;
      for (int b = 0; b < kBoxes; ++b) {
        const StateBox box = r.stateBox(leg, 0.04, b % 6, 0.005, 0.004, false);
        const std::optional<ed::AffineDecrease> affine = ed::affineDecrease(model, box, Interval(box.lo[5], box.hi[5]));
        if (!affine) continue;
        BoxEnclosure e = encloseStep(model, box);
        const bool before = e.outcome == BoxOutcome::kProved;
        refineWithAffine(model, &e);
        if (!before && e.outcome == BoxOutcome::kProved) ++only_affine;
        for (int p = 0; p < kPointsPerBox; ++p) {
          const RandomBox::State st = r.state(box);
          const Vector3d& c = st.c;
          const LyapunovState s = evaluateState(leg, ctl, st.q, footPosition(leg, st.q) + st.rho * c);
          if (exclude && s.clamped) continue;
          // N' = (1 - ratio - G) c^T K c.
          const double v = c.dot(ctl.K * c);
          CHECK(inside(affine->n, (1.0 - s.ratio - margin) * v, 1e-9 * v));
          if (e.outcome == BoxOutcome::kProved) CHECK(s.ratio <= e.ratio_bound + 1e-9);
          ++compared;
        }
      }
      CHECK(compared > 500);
      if (integrator == Integrator::kRk4 && exclude) CHECK(only_affine > 0);
      MESSAGE("affine form: " << compared << " states compared, " << only_affine << " boxes proved by it alone");
    }
  }
}

TEST_CASE("the affine form of a damped step contains integrateStep's decrease and proves boxes the other forms do not") {
  // Boxes of the damped band sigma_min(J) in [S, threshold] = [0.002, 0.005]:
  // the elbow near stretched (theta3 near 0), near folded (theta3 near -pi)
  // and the foot near the first axis (reach near 0), each a small box of q and
  // c with rho up to the radius; the mean-value form does not apply there.
  const LegParams leg = paper::leg();
  const ControllerParams ctl = paper::controller();
  const StepModel model = makeStepModel(leg, ctl, 0.02, 0.002, 0.0, true);
  struct Patch {
    double q2, q3;
  };
  const std::array<Patch, 3> patches = {{{-0.35, -0.105}, {0.3, -3.1416 + 0.06}, {-1.25, -0.86}}};
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int compared = 0, damped = 0, only_affine = 0, only_second = 0;
  for (int b = 0; b < kBoxes; ++b) {
    const Patch& p = patches[static_cast<std::size_t>(b % 3)];
    StateBox box;
    box.face = static_cast<int>(unit(rng) * 6.0) % 6;
    box.lo[0] = -0.1 + 0.2 * unit(rng);
    box.hi[0] = box.lo[0] + 0.01 * unit(rng);
    box.lo[1] = p.q2 - 0.05 + 0.1 * unit(rng);
    box.hi[1] = box.lo[1] + 0.02 * unit(rng);
    box.lo[2] = p.q3 - 0.02 + 0.04 * unit(rng);
    box.hi[2] = std::min(leg.q_max_rad(2), box.lo[2] + 0.005 * unit(rng));
    for (std::size_t i = 3; i < 5; ++i) {
      box.lo[i] = -1.0 + 1.8 * unit(rng);
      box.hi[i] = box.lo[i] + 0.2 * unit(rng);
    }
    box.lo[kRhoDim] = 0.02 * unit(rng);
    box.hi[kRhoDim] = box.lo[kRhoDim] + 0.002;
    const ed::Kin k = ed::kinematics(leg, {Interval(box.lo[0], box.hi[0]), Interval(box.lo[1], box.hi[1]),
                                           Interval(box.lo[2], box.hi[2])});
    const Interval sigma = ed::sigmaMin(leg, k);
    if (!(sigma.lo >= 0.002 && sigma.hi < ctl.damping.sigma_threshold_m)) continue;
    const std::optional<ed::AffineDecrease> affine = ed::affineDecrease(model, box, Interval(box.lo[5], box.hi[5]));
    if (!affine) continue;
    const std::optional<ed::AffineDecrease> second =
        ed::secondOrderDecrease(model, box, Interval(box.lo[5], box.hi[5]));
    REQUIRE(second);
    {
      // The box as the search meets it in the band (rho over the whole radius, 4 times
      // as wide in c, 2.5 times in q2), where the first-order form's loss of the
      // q-c products tells; at one q1, as under the rotation symmetry.
      StateBox wide = box;
      wide.hi[0] = wide.lo[0];
      wide.hi[1] = wide.lo[1] + 2.5 * (box.hi[1] - box.lo[1]);
      for (std::size_t i = 3; i < 5; ++i) wide.hi[i] = std::min(1.0, wide.lo[i] + 4.0 * (box.hi[i] - box.lo[i]));
      wide.lo[kRhoDim] = 0.0;
      wide.hi[kRhoDim] = 0.02;
      const Interval rho(0.0, 0.02);
      const std::optional<ed::AffineDecrease> a = ed::affineDecrease(model, wide, rho);
      const std::optional<ed::AffineDecrease> q = ed::secondOrderDecrease(model, wide, rho);
      if (a && q && q->n.lo > 0.0 && !(a->n.lo > 0.0)) ++only_second;
    }
    ++damped;
    BoxEnclosure e = encloseStep(model, box);
    const bool before = e.outcome == BoxOutcome::kProved;
    if (!isExcluded(e.outcome)) CHECK(e.damped);
    refineWithAffine(model, &e);
    if (!before && e.outcome == BoxOutcome::kProved) ++only_affine;
    RandomBox r;
    for (int s_i = 0; s_i < kPointsPerBox; ++s_i) {
      const RandomBox::State st = r.state(box);
      const Vector3d& c = st.c;
      if (st.rho * c.norm() > 0.02 || st.rho == 0.0) continue;
      const LyapunovState s = evaluateState(leg, ctl, st.q, footPosition(leg, st.q) + st.rho * c);
      if (s.clamped) continue;
      CHECK(s.lambda_m > 0.0);
      const double v = c.dot(ctl.K * c);
      CHECK(inside(affine->n, (1.0 - s.ratio) * v, 1e-9 * v));
      CHECK(inside(second->n, (1.0 - s.ratio) * v, 1e-9 * v));
      if (e.outcome == BoxOutcome::kProved) CHECK(s.ratio <= e.ratio_bound + 1e-9);
      ++compared;
    }
  }
  CHECK(damped > 50);
  CHECK(compared > 500);
  CHECK(only_affine > 0);
  // The second-order form (refineWithAffine's on these boxes) proves boxes the first-order one does not.
  CHECK(only_second > 0);
  MESSAGE("damped affine form: " << damped << " boxes, " << compared << " states compared, " << only_affine
                                 << " boxes proved by it alone, " << only_second
                                 << " by the second-order form and not the first-order one");
}

TEST_CASE("the second-order form contains the exact value of every operation at sampled points of its box") {
  // iv::Quad's coefficients are doubles whose rounding goes to err: every form,
  // evaluated at a point's symbols (x0 + sum x_i e_i + sum x_ij e_i e_j), must
  // contain the exact value (long double reference). Symbols 1 and 2 keep
  // their products; symbol 0 (z) is first order only.
  using Q = iv::Quad<3>;
  const int compared = quadtrack::testing::sampleSecondOrderBoxes(7, [](const quadtrack::testing::SecondOrderBox& b) {
    const Q x = Q::variable(Interval(b.x_lo, b.x_hi), 1), y = Q::variable(Interval(b.y_lo, b.y_hi), 2);
    const Q z = Q::variable(Interval(b.z_lo, b.z_hi), 0);
    const Q third(Interval(1.0) / Interval(3.0));
    const std::array<Q, 10> forms = {x * y,         x / y,            sin(x * y) * z, cos(x - y),
                                     sinc(x),       sqr(x) - 2.0 * y, sqrt(y),        positivePart(x - 0.1 * y),
                                     third * x + y, (x + z) * (y - z)};
    return [=](long double X, long double Y, long double Z, const std::array<long double, 10>& exact) {
      const long double e[3] = {(Z - z.x0) / z.x[0], (X - x.x0) / x.x[1], (Y - y.x0) / y.x[2]};
      for (std::size_t k = 0; k < forms.size(); ++k) {
        const Q& f = forms[k];
        long double at = f.x0;
        for (int i = 0; i < 3; ++i) at += f.x[static_cast<std::size_t>(i)] * e[i];
        for (int i = iv::kQuadFirst, q = 0; i < 3; ++i)
          for (int j = i; j < 3; ++j, ++q) at += f.q[static_cast<std::size_t>(q)] * e[i] * e[j];
        CHECK(std::abs(at - exact[k]) <= f.err + 1e-15L * (1.0L + std::abs(exact[k])));
        CHECK(f.range().lo <= static_cast<double>(exact[k]) + 1e-15);
        CHECK(f.range().hi >= static_cast<double>(exact[k]) - 1e-15);
      }
    };
  });
  CHECK(compared == 2000);
  // The product of two symbols is exact: x y keeps x_1 y_2 e_1 e_2, with only rounding in err.
  const Q x = Q::variable(Interval(0.5, 1.5), 1), y = Q::variable(Interval(1.0, 3.0), 2);
  CHECK((x * y).err < 1e-12);
  CHECK((x * y).q[1] == x.x[1] * y.x[2]);
}

TEST_CASE("regionBox keeps every state of a box with sigma_min >= S and cuts slices below S off boxes across it") {
  // Boxes of the paper leg's joint space across sigma_min = 0.01 (the folded
  // and the stretched elbow): every sampled q of the box with sigma_min(J(q))
  // >= S must lie in the cut box, and the cuts must shrink some boxes.
  const LegParams leg = paper::leg();
  const ControllerParams ctl = paper::controller();
  const double S = 0.01;
  const StepModel model = makeStepModel(leg, ctl, 0.02, S, 0.0, true);
  RandomBox r;
  int across = 0, cut = 0, kept = 0;
  for (int b = 0; b < kBoxes * 10 && across < kBoxes; ++b) {
    StateBox box = r.stateBox(leg, 0.1, -1, 0.0, 0.02, false);
    // Move the box's q3 next to a singular elbow (theta3 = 0 or -pi).
    const double w3 = box.hi[2] - box.lo[2];
    box.lo[2] = (b % 2 == 0 ? -0.15 : -3.1416 + 0.05) + 0.1 * r.unit(r.rng);
    box.hi[2] = box.lo[2] + w3;
    const ed::V3 Q = {Interval(box.lo[0], box.hi[0]), Interval(box.lo[1], box.hi[1]), Interval(box.lo[2], box.hi[2])};
    const Interval sigma = ed::sigmaMin(leg, ed::kinematics(leg, Q));
    if (!(sigma.lo < S && sigma.hi >= S)) continue;
    ++across;
    const StateBox in = regionBox(model, box);
    bool smaller = false;
    for (std::size_t d = 0; d < kBoxDims; ++d) {
      REQUIRE(box.lo[d] <= in.lo[d]);
      REQUIRE(in.hi[d] <= box.hi[d]);
      REQUIRE(in.lo[d] <= in.hi[d]);
      smaller = smaller || in.lo[d] > box.lo[d] || in.hi[d] < box.hi[d];
    }
    cut += smaller ? 1 : 0;
    for (int p = 0; p < kPointsPerBox; ++p) {
      const RandomBox::State st = r.state(box);
      if (legKinematics(leg, st.q).sigmaMin() < S) continue;
      ++kept;
      for (int i = 0; i < 3; ++i) {
        const std::size_t d = static_cast<std::size_t>(i);
        CHECK(in.lo[d] <= st.q(i));
        CHECK(st.q(i) <= in.hi[d]);
      }
    }
  }
  CHECK(across == kBoxes);
  CHECK(cut > kBoxes / 2);
  CHECK(kept > 500);
  MESSAGE("regionBox: " << cut << " of " << across << " boxes across sigma_min = S cut, " << kept << " states kept");
}
