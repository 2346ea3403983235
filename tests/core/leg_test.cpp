#include "quadtrack/leg/leg.hpp"

#include <doctest/doctest.h>

#include <Eigen/SVD>
#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/finite_diff.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using Eigen::Vector3d;

namespace {
constexpr double kJacobianTol = 1e-8;  // absolute [m/rad], FD on a 0.18 m leg
constexpr double kIkTol = 1e-9;        // [rad]

Vector3d randomAngles(const LegParams& leg) {
  Vector3d q;
  for (int i = 0; i < 3; ++i) {
    q(i) = leg.q_min_rad(i) +
           (leg.q_max_rad(i) - leg.q_min_rad(i)) * (*rc::gen::inRange(0, 10001) / 10000.0);
  }
  return q;
}

LegParams legWithOffsets() {
  LegParams leg = paper::leg();
  leg.theta_offset_rad = Vector3d(0.01, -0.02, 0.03);
  return leg;
}
}  // namespace

TEST_CASE("eq (9) at the paper's home gives (6.243, 0, 5.757) cm, not Table III's values") {
  const LegParams leg = paper::leg();
  const Vector3d p = footPosition(leg, leg.home_rad);
  CHECK(p.x() == doctest::Approx(0.02 + 0.06 * std::cos(M_PI / 4)));
  CHECK(p.y() == doctest::Approx(0.0).epsilon(1e-15));
  CHECK(p.z() == doctest::Approx(0.10 - 0.06 * std::sin(M_PI / 4)));
}

TEST_CASE("FK equals the generic DH chain product of the leg's DH table") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("FK = DH chain", [&leg] {
    const Vector3d q = randomAngles(leg);
    const Eigen::Matrix4d T = dhChainTransform(dhTable(leg), q + leg.theta_offset_rad);
    RC_ASSERT((footPosition(leg, q) - T.block<3, 1>(0, 3)).norm() < 1e-15);
  });
}

TEST_CASE("the analytic Jacobian of eq (10) matches central differences") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("J = FD(FK)", [&leg] {
    const Vector3d q = randomAngles(leg);
    const auto fk = [&leg](const Vector3d& x) { return footPosition(leg, x); };
    const Eigen::Matrix3d fd = quadtrack::test::centralJacobian<3, 3>(fk, q);
    RC_ASSERT((footJacobian(leg, q) - fd).cwiseAbs().maxCoeff() < kJacobianTol);
  });
}

TEST_CASE("legKinematics agrees with footPosition and its closed-form singular values with SVD") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("closed-form sigma = SVD", [&leg] {
    const Vector3d q = randomAngles(leg);
    const LegKinematics k = legKinematics(leg, q);
    RC_ASSERT((k.p_HF - footPosition(leg, q)).norm() < 1e-15);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(k.J_HF_q);
    RC_ASSERT((k.singular_values - svd.singularValues()).cwiseAbs().maxCoeff() < 1e-12);
  });
}

TEST_CASE("the stretched leg is singular and its sigma_min is zero") {
  const LegParams leg = paper::leg();
  const LegKinematics k = legKinematics(leg, Vector3d(0.3, 0.2, 0.0));
  CHECK(k.sigmaMin() == doctest::Approx(0.0).epsilon(1e-12));
}

TEST_CASE("IK(FK(q)) contains q, and every IK branch reproduces the target") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("IK(FK(q)) = q", [&leg] {
    const Vector3d q = randomAngles(leg);
    const LegKinematics k = legKinematics(leg, q);
    RC_PRE(k.sigmaMin() > 1e-4);  // distinct branches; near singularities they merge
    const Vector3d p = k.p_HF;
    const auto solutions = inverseKinematics(leg, p, &q);
    RC_ASSERT(!solutions.empty());
    RC_ASSERT(solutions.size() <= 4u);
    RC_ASSERT((solutions.front().q_rad - q).cwiseAbs().maxCoeff() < kIkTol);
    RC_ASSERT(solutions.front().within_limits);
    for (const IkSolution& s : solutions) {
      RC_ASSERT((footPosition(leg, s.q_rad) - p).norm() < 1e-12);
      RC_ASSERT(s.within_limits == withinLimits(leg, s.q_rad));
    }
  });
}

TEST_CASE("a generic foot position has four IK branches, two of them with the foot behind the axis") {
  LegParams leg = paper::leg();
  leg.q_min_rad = Vector3d::Constant(-M_PI);
  leg.q_max_rad = Vector3d::Constant(M_PI);
  const auto solutions = inverseKinematics(leg, Vector3d(0.08, 0.03, -0.05));
  REQUIRE(solutions.size() == 4);
  int flipped = 0, negative = 0;
  for (const IkSolution& s : solutions) {
    flipped += s.reach_flipped;
    negative += s.theta3_negative;
    CHECK(s.within_limits);
  }
  CHECK(flipped == 2);
  CHECK(negative == 2);
}

TEST_CASE("IK of an unreachable point is empty") {
  const LegParams leg = paper::leg();
  CHECK(inverseKinematics(leg, Vector3d(0.5, 0.0, 0.0)).empty());
  CHECK(inverseKinematics(leg, Vector3d(NAN, 0.0, 0.0)).empty());
  // Closer than |a2 - a3| = 4 cm to joint 2 for both signs of the reach.
  CHECK(inverseKinematics(leg, Vector3d(0.01, 0.0, 0.0)).empty());
}

TEST_CASE("on the first axis theta1 is taken from the hint") {
  LegParams leg = paper::leg();
  leg.q_min_rad = Vector3d::Constant(-M_PI);
  leg.q_max_rad = Vector3d::Constant(M_PI);
  const Vector3d hint(0.4, 0.0, 0.0);
  const auto solutions = inverseKinematics(leg, Vector3d(0.0, 0.0, -0.1), &hint);
  REQUIRE(!solutions.empty());
  CHECK(solutions.front().q_rad(0) == doctest::Approx(0.4));
  for (const IkSolution& s : solutions) CHECK((footPosition(leg, s.q_rad) - Vector3d(0, 0, -0.1)).norm() < 1e-12);
}

TEST_CASE("invalid legs are rejected with the key of the bad value") {
  LegParams leg = paper::leg();
  leg.a_m(1) = 0.0;
  CHECK_THROWS_WITH_AS(validate(leg), doctest::Contains("leg.a[1]"), ParamError);
  leg = paper::leg();
  leg.q_min_rad(2) = 1.0;
  leg.q_max_rad(2) = 0.5;
  CHECK_THROWS_WITH_AS(validate(leg), doctest::Contains("leg.joint_limits[2]"), ParamError);
  leg = paper::leg();
  leg.home_rad(1) = 2.0;
  CHECK_THROWS_WITH_AS(validate(leg), doctest::Contains("leg.home[1]"), ParamError);
}
