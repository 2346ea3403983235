#pragma once
// Second-order leg kinematics for the Ipopt problems, which take exact
// Hessians: the Hessians of eq. (9) and a smooth form of sigma_min(J) >= S.

#include <Eigen/Core>
#include <array>

#include "quadtrack/leg/leg.hpp"
#include "quadtrack/leg/step_reach.hpp"

namespace quadtrack::verify {

/// d^2 p_HF,k / dq^2 for k = x, y, z [m/rad^2]: eq. (9) differentiated twice.
std::array<Eigen::Matrix3d, 3> footHessians(const LegParams& leg, const Eigen::Vector3d& q_rad);

/// sigma_min(J) >= S as three smooth inequalities c_i(q) >= lower_i. J's first
/// column is orthogonal to the other two (leg.hpp), so its singular values are
/// |reach| and those of the planar 2x2 block P, whose Gram matrix M = P^T P has
/// tr M = a2^2 + 2 a3^2 + 2 a2 a3 cos(theta3) and det M = (a2 a3 sin theta3)^2.
/// lambda_min(M) >= S^2 holds exactly when tr M >= 2 S^2 and
/// det M - S^2 tr M + S^4 >= 0 (both eigenvalues on the same side of S^2, and
/// not both below it). With L = a1 + a2 + a3 (so that the values are of order
/// one, which the solver's tolerances assume):
///   c_0 = reach^2 / L^2              >= S^2 / L^2
///   c_1 = (det M - S^2 tr M) / L^4   >= -S^4 / L^4
///   c_2 = tr M / L^2                 >= 2 S^2 / L^2
struct SigmaConstraints {
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();  // row i: dc_i/dq
  std::array<Eigen::Matrix3d, 3> hessian{};            // d^2 c_i / dq^2
};

SigmaConstraints sigmaConstraints(const LegParams& leg, const Eigen::Vector3d& q_rad,
                                  double sigma_min_m);

/// The lower bounds of c_0, c_1, c_2 for a required sigma_min S [m/rad].
Eigen::Vector3d sigmaConstraintLower(const LegParams& leg, double sigma_min_m);

/// IK branches (quadtrack/leg/step_reach.hpp).
using quadtrack::branchOf;
using quadtrack::IkBranch;
using quadtrack::onBranch;

/// Staying on a branch as two smooth inequalities, each >= 0:
///   b_0 = reach_sign R(q),  b_1 = elbow_sign sin(theta3).
struct BranchConstraints {
  Eigen::Vector2d value = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 3> gradient = Eigen::Matrix<double, 2, 3>::Zero();
  std::array<Eigen::Matrix3d, 2> hessian{};
};

BranchConstraints branchConstraints(const LegParams& leg, const Eigen::Vector3d& q_rad,
                                    const IkBranch& branch);

}  // namespace quadtrack::verify
