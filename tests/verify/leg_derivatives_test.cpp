#include "quadtrack/verify/leg_derivatives.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/paper/paper.hpp"
#include "support/finite_diff.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {
constexpr double kHessianTol = 1e-7;     // absolute, FD of analytic first derivatives
// Central differences at h = sqrt(eps) carry a rounding error of about
// eps |c| / h = 1.5e-8 |c| (|c| up to ~1 here): 1e-8 was at that noise and
// failed on an unlucky draw (1.01e-8); 5e-8 stays well below any real error.
constexpr double kGradientTol = 5e-8;
constexpr double kSigmaS = 0.012;        // a required sigma_min [m/rad] in the checks

LegParams legWithOffsets() {
  LegParams leg = paper::leg();
  leg.theta_offset_rad = Vector3d(0.01, -0.02, 0.03);
  return leg;
}

Vector3d randomAngles() {
  Vector3d q;
  for (int i = 0; i < 3; ++i) q(i) = *rc::gen::inRange(-3140, 3141) / 1000.0;
  return q;
}
}  // namespace

TEST_CASE("the FK Hessians match central differences of the analytic Jacobian") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("FK Hessians = d J / d q", [&leg] {
    const Vector3d q = randomAngles();
    const std::array<Matrix3d, 3> H = footHessians(leg, q);
    for (int k = 0; k < 3; ++k) {
      const auto row = [&leg, k](const Vector3d& x) -> Vector3d {
        return footJacobian(leg, x).row(k).transpose();
      };
      const Matrix3d numeric = quadtrack::test::centralJacobian<3, 3>(row, q);
      RC_ASSERT((H[static_cast<std::size_t>(k)] - numeric).cwiseAbs().maxCoeff() < kHessianTol);
      RC_ASSERT((H[static_cast<std::size_t>(k)] - H[static_cast<std::size_t>(k)].transpose())
                    .cwiseAbs()
                    .maxCoeff() == 0.0);
    }
  });
}

TEST_CASE("the sigma and branch constraints' gradients and Hessians match central differences") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("sigma/branch constraint derivatives", [&leg] {
    const Vector3d q = randomAngles();
    const SigmaConstraints c = sigmaConstraints(leg, q, kSigmaS);
    const IkBranch branch{-1.0, 1.0};
    const BranchConstraints b = branchConstraints(leg, q, branch);
    const auto value = [&leg](const Vector3d& x) { return sigmaConstraints(leg, x, kSigmaS).value; };
    RC_ASSERT((c.gradient - quadtrack::test::centralJacobian<3, 3>(value, q)).cwiseAbs().maxCoeff() <
              kGradientTol);
    const auto bvalue = [&leg, &branch](const Vector3d& x) {
      return branchConstraints(leg, x, branch).value;
    };
    RC_ASSERT((b.gradient - quadtrack::test::centralJacobian<2, 3>(bvalue, q)).cwiseAbs().maxCoeff() <
              kGradientTol);
    for (int i = 0; i < 3; ++i) {
      const auto grad = [&leg, i](const Vector3d& x) -> Vector3d {
        return sigmaConstraints(leg, x, kSigmaS).gradient.row(i).transpose();
      };
      RC_ASSERT((c.hessian[static_cast<std::size_t>(i)] -
                 quadtrack::test::centralJacobian<3, 3>(grad, q))
                    .cwiseAbs()
                    .maxCoeff() < kHessianTol);
    }
    for (int i = 0; i < 2; ++i) {
      const auto grad = [&leg, &branch, i](const Vector3d& x) -> Vector3d {
        return branchConstraints(leg, x, branch).gradient.row(i).transpose();
      };
      RC_ASSERT((b.hessian[static_cast<std::size_t>(i)] -
                 quadtrack::test::centralJacobian<3, 3>(grad, q))
                    .cwiseAbs()
                    .maxCoeff() < kHessianTol);
    }
  });
}

TEST_CASE("the three sigma constraints hold exactly when sigma_min(J) >= S") {
  const LegParams leg = legWithOffsets();
  quadtrack::test::checkProperty("c(q) >= lower <=> sigma_min >= S", [&leg] {
    const Vector3d q = randomAngles();
    const double sigma = legKinematics(leg, q).sigmaMin();
    // S on either side of sigma_min, away from equality (round-off).
    const double S = sigma * (*rc::gen::inRange(0, 2) == 0 ? 0.97 : 1.03) + 1e-6;
    const bool holds = (sigmaConstraints(leg, q, S).value - sigmaConstraintLower(leg, S)).minCoeff() >= 0.0;
    RC_ASSERT(holds == (sigma >= S));
  });
}

TEST_CASE("branchOf gives the labels of the IK solution a configuration is") {
  const LegParams leg = paper::leg();
  const IkBranch home = branchOf(leg, leg.home_rad);
  CHECK(home.reach_sign == 1.0);   // the foot in front of the first axis
  CHECK(home.elbow_sign == -1.0);  // sin(theta3) < 0 at theta3 = -3 pi / 4
  int on_home_branch = 0;
  for (const IkSolution& s : inverseKinematics(leg, footPosition(leg, leg.home_rad))) {
    const IkBranch b = branchOf(leg, s.q_rad);
    CHECK(onBranch(s, b));
    on_home_branch += onBranch(s, home) ? 1 : 0;
  }
  CHECK(on_home_branch == 1);
}
