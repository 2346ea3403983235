#include "quadtrack/control/controller.hpp"

#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {
constexpr double kRk4RelTol = 1e-7;  // RK4 at dt = 1 ms against the closed form

// expm(-K t) for symmetric K.
Matrix3d decay(const Matrix3d& K, double t) {
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(K);
  return eig.eigenvectors() * (-eig.eigenvalues().array() * t).exp().matrix().asDiagonal() *
         eig.eigenvectors().transpose();
}

Matrix3d randomSpd() {
  Matrix3d A;
  for (int i = 0; i < 9; ++i) A(i / 3, i % 3) = *rc::gen::inRange(-1000, 1001) / 1000.0;
  return A * A.transpose() + (*rc::gen::inRange(500, 8000) / 1000.0) * Matrix3d::Identity();
}
}  // namespace

TEST_CASE("with K = kI and a fixed target |e(t)| = |e0| exp(-k t)") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.K = 4.0 * Matrix3d::Identity();
  params.duration_s = 1.5;
  const TrackResult r = simulateCrabStep(leg, params, 0.02, 0.3);
  const double e0 = r.samples.front().e_H.norm();
  CHECK(e0 == doctest::Approx(0.02));
  for (const TrackSample& s : r.samples) {
    const double expected = e0 * std::exp(-4.0 * s.t_s);
    CHECK(std::abs(s.e_H.norm() - expected) <= kRk4RelTol * e0);
  }
  CHECK(r.v_monotone);
  CHECK_FALSE(r.damping_used);
}

TEST_CASE("with a full SPD K the error follows e(t) = expm(-K t) e0") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.K << 6.0, 1.0, 0.5, 1.0, 3.0, -0.4, 0.5, -0.4, 2.0;
  params.duration_s = 1.0;
  const TrackResult r = simulateCrabStep(leg, params, 0.015, -1.0);
  const Vector3d e0 = r.samples.front().e_H;
  for (std::size_t k = 0; k < r.samples.size(); k += 50) {
    const TrackSample& s = r.samples[k];
    CHECK((s.e_H - decay(params.K, s.t_s) * e0).norm() <= kRk4RelTol * e0.norm());
  }
}

TEST_CASE("the pdot_d feed-forward makes a moving target decay like a fixed one") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.K = 5.0 * Matrix3d::Identity();
  params.duration_s = 1.0;
  const Vector3d p0 = footPosition(leg, leg.home_rad);
  const Vector3d offset(0.01, 0.0, -0.005), velocity(0.0, 0.01, 0.0);
  const TrackResult r = simulateStep(leg, params, leg.home_rad, [&](double t) {
    return FootTarget{p0 + offset + velocity * t, velocity};
  });
  for (const TrackSample& s : r.samples)
    CHECK((s.e_H - std::exp(-5.0 * s.t_s) * offset).norm() <= kRk4RelTol * offset.norm());
}

TEST_CASE("V decreases monotonically along the closed loop for random reachable targets") {
  const LegParams leg = paper::leg();
  quadtrack::test::checkProperty("V(t_k+1) <= V(t_k)", [&leg] {
    ControllerParams params;
    params.K = randomSpd();
    params.dt_s = 1e-3;
    params.duration_s = 0.5;
    // Start and target away from singularities and limits.
    Vector3d q0, q_target;
    for (int i = 0; i < 3; ++i) {
      const double lo = leg.q_min_rad(i) + 0.2, hi = leg.q_max_rad(i) - 0.2;
      q0(i) = lo + (hi - lo) * (*rc::gen::inRange(0, 1001) / 1000.0);
      q_target(i) = q0(i) + *rc::gen::inRange(-150, 151) / 1000.0;
    }
    RC_PRE(legKinematics(leg, q0).sigmaMin() > 0.01);
    RC_PRE(legKinematics(leg, q_target).sigmaMin() > 0.01);
    const TrackResult r =
        simulateStep(leg, params, q0, fixedTarget(footPosition(leg, q_target)));
    RC_PRE(!r.joint_limit_hit);
    RC_ASSERT(r.v_monotone);
    RC_ASSERT(r.samples.back().V <= r.samples.front().V);
  });
}

TEST_CASE("explicit Euler with dt k > 2 makes V grow: the discrete map is not the continuous law") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.K = 5.0 * Matrix3d::Identity();
  params.integrator = Integrator::kEuler;
  params.dt_s = 0.5;  // dt k = 2.5
  params.duration_s = 1.5;
  const TrackResult r = simulateCrabStep(leg, params, 0.002, M_PI / 4);
  CHECK_FALSE(r.v_monotone);
  params.dt_s = 0.05;  // dt k = 0.25
  CHECK(simulateCrabStep(leg, params, 0.002, M_PI / 4).v_monotone);
}

TEST_CASE("the paper step settles at ln(100)/k") {
  const TrackResult r = simulateCrabStep(paper::leg(), paper::controller(), paper::kStepR_m,
                                         paper::kStepBeta_rad);
  CHECK(r.converged);
  CHECK(r.settle_time_s == doctest::Approx(std::log(100.0) / 5.0).epsilon(2e-3));
  CHECK(r.final_error_m < 1e-7);
  CHECK(r.p_desired_H.isApprox(r.p_initial_H + Vector3d(0.02 * std::sin(M_PI / 4),
                                                        0.02 * std::cos(M_PI / 4), 0.0)));
  CHECK(r.samples.size() == 3001);
  CHECK(r.samples.back().t_s == doctest::Approx(3.0));
}

TEST_CASE("damped least squares keeps qdot bounded at a singular pose") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  const Vector3d q_singular(0.0, 0.3, 0.0);  // theta3 = 0: the leg is stretched
  const LegKinematics k = legKinematics(leg, q_singular);
  REQUIRE(k.sigmaMin() < 1e-12);
  const Vector3d e(0.0, 0.0, 0.01);
  const ControlCommand cmd = controlLaw(params, k.J_HF_q, k.sigmaMin(), e, Vector3d::Zero());
  CHECK(cmd.lambda_m == doctest::Approx(params.damping.lambda_max_m));
  CHECK(cmd.qdot_rad_s.allFinite());
  // |J+_lambda| <= 1/(2 lambda): the damped inverse's largest gain.
  CHECK(cmd.qdot_rad_s.norm() <= (params.K * e).norm() / (2 * params.damping.lambda_max_m) + 1e-12);
  // Away from singularities the law is eq. (16) exactly.
  const LegKinematics h = legKinematics(leg, leg.home_rad);
  const ControlCommand plain = controlLaw(params, h.J_HF_q, h.sigmaMin(), e, Vector3d::Zero());
  CHECK(plain.lambda_m == 0.0);
  CHECK((h.J_HF_q * plain.qdot_rad_s - params.K * e).norm() < 1e-12);
}

TEST_CASE("a step through a singularity is damped and V still decreases") {
  LegParams leg = paper::leg();
  leg.home_rad = Vector3d(0.0, 0.2, -0.02);  // almost stretched
  ControllerParams params;
  params.duration_s = 2.0;
  const TrackResult r = simulateCrabStep(leg, params, 0.01, 0.0);
  CHECK(r.damping_used);
  CHECK(r.v_monotone);
  CHECK(r.min_sigma_m < params.damping.sigma_threshold_m);
}

TEST_CASE("the joint-speed limit scales qdot uniformly and is never exceeded") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.max_joint_speed_rad_s = 0.2;
  const TrackResult r = simulateCrabStep(leg, params, 0.02, M_PI / 4);
  CHECK(r.speed_limit_hit);
  CHECK(r.max_joint_speed_rad_s <= 0.2 + 1e-12);
  CHECK(r.v_monotone);
  const LegKinematics k = legKinematics(leg, leg.home_rad);
  const Vector3d e(0.01, 0.01, 0.0);
  ControllerParams unlimited;
  const Vector3d free = controlLaw(unlimited, k.J_HF_q, k.sigmaMin(), e, Vector3d::Zero()).qdot_rad_s;
  const Vector3d held = controlLaw(params, k.J_HF_q, k.sigmaMin(), e, Vector3d::Zero()).qdot_rad_s;
  CHECK(held.normalized().isApprox(free.normalized()));
}

TEST_CASE("a target beyond the joint limits drives a joint onto its limit, which is reported") {
  LegParams leg = paper::leg();
  leg.q_max_rad(0) = 0.05;
  ControllerParams params;
  const TrackResult r = simulateCrabStep(leg, params, 0.02, 0.0);  // needs theta1 = 0.31
  CHECK(r.joint_limit_hit);
  CHECK_FALSE(r.converged);
  for (const TrackSample& s : r.samples) CHECK(s.q_rad(0) <= 0.05);
}

TEST_CASE("controller params are validated: SPD K, positive dt and duration") {
  ControllerParams p;
  p.K << 1, 2, 0, 0, 1, 0, 0, 0, 1;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("non-symmetric"), ParamError);
  p.K = Vector3d(1, -1, 1).asDiagonal();
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("controller.K"), ParamError);
  p = ControllerParams{};
  p.dt_s = 0.0;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("controller.dt"), ParamError);
  p = ControllerParams{};
  p.duration_s = 1e-4;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("controller.duration"), ParamError);
  CHECK(spdDefect(Matrix3d::Identity()).empty());
}

TEST_CASE("a duration that is not a whole number of dt is simulated exactly, with a shorter last step") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.dt_s = 0.4;
  params.duration_s = 1.0;
  const TrackResult r = simulateCrabStep(leg, params, 0.02, 0.4);
  REQUIRE(r.samples.size() == 4);
  CHECK(r.samples[2].t_s == doctest::Approx(0.8));
  CHECK(r.samples.back().t_s == 1.0);
  params.dt_s = 0.001;
  params.duration_s = 3.0;  // 3000 dt up to rounding: no extra sliver of a step
  CHECK(simulateCrabStep(leg, params, 0.02, 0.4).samples.size() == 3001);
}

TEST_CASE("a tiny damping at an exactly singular pose still gives a finite joint speed") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.damping.lambda_max_m = 1e-200;  // lambda^2 underflows: J J^T + lambda^2 I is singular
  const LegKinematics k = legKinematics(leg, Vector3d(0.0, 0.3, 0.0));
  const ControlCommand cmd =
      controlLaw(params, k.J_HF_q, 0.0, Vector3d(0.0, 0.0, 0.01), Vector3d::Zero());
  CHECK(cmd.qdot_rad_s.allFinite());
}

TEST_CASE("integrateStep is the simulation's one-step map") {
  const LegParams leg = paper::leg();
  ControllerParams params;
  params.duration_s = 0.01;
  const Vector3d p_d = crabStepTarget(footPosition(leg, leg.home_rad), 0.02, 0.4);
  const TrackResult r = simulateStep(leg, params, leg.home_rad, fixedTarget(p_d));
  Vector3d q = leg.home_rad;
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    bool clamped = true;
    q = integrateStep(leg, params, q, r.samples[k - 1].t_s, fixedTarget(p_d), &clamped);
    CHECK_FALSE(clamped);
    CHECK((q - r.samples[k].q_rad).norm() == 0.0);
  }
}
