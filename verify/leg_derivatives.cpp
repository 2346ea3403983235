#include "quadtrack/verify/leg_derivatives.hpp"

#include <cmath>

namespace quadtrack::verify {

namespace {

// Reach R = a1 + a2 c2 + a3 c23 and height w = -(a2 s2 + a3 s23) of eq. (9),
// with their derivatives in theta2, theta3.
struct Planar {
  double R, R2, R3, R22, R23, R33;
  double w, w2, w3, w22, w23, w33;
};

Planar planar(const LegParams& leg, const Eigen::Vector3d& theta) {
  const double a1 = leg.a_m(0), a2 = leg.a_m(1), a3 = leg.a_m(2);
  const double c2 = std::cos(theta(1)), s2 = std::sin(theta(1));
  const double c23 = std::cos(theta(1) + theta(2)), s23 = std::sin(theta(1) + theta(2));
  Planar p;
  p.R = a1 + a2 * c2 + a3 * c23;
  p.R2 = -(a2 * s2 + a3 * s23);
  p.R3 = -a3 * s23;
  p.R22 = -(a2 * c2 + a3 * c23);
  p.R23 = -a3 * c23;
  p.R33 = -a3 * c23;
  p.w = -(a2 * s2 + a3 * s23);
  p.w2 = -(a2 * c2 + a3 * c23);
  p.w3 = -a3 * c23;
  p.w22 = a2 * s2 + a3 * s23;
  p.w23 = a3 * s23;
  p.w33 = a3 * s23;
  return p;
}

// 1/L^2, 1/L^4, 1/L^2 with L the leg's length (see sigmaConstraints).
Eigen::Vector3d constraintScale(const LegParams& leg) {
  const double L2 = leg.a_m.sum() * leg.a_m.sum();
  return Eigen::Vector3d(1.0 / L2, 1.0 / (L2 * L2), 1.0 / L2);
}

}  // namespace

std::array<Eigen::Matrix3d, 3> footHessians(const LegParams& leg, const Eigen::Vector3d& q_rad) {
  const Eigen::Vector3d theta = q_rad + leg.theta_offset_rad;
  const Planar p = planar(leg, theta);
  const double c1 = std::cos(theta(0)), s1 = std::sin(theta(0));
  // Second derivatives of R in (theta1, theta2, theta3); R does not depend on theta1.
  Eigen::Matrix3d R_qq;
  R_qq << 0.0, 0.0, 0.0, 0.0, p.R22, p.R23, 0.0, p.R23, p.R33;
  const Eigen::Vector3d R_q(0.0, p.R2, p.R3);
  // x = c1 R, y = s1 R: d2/dq1^2 gives -x, -y; mixed q1 terms come from dc1, ds1.
  std::array<Eigen::Matrix3d, 3> H;
  H[0] = c1 * R_qq;
  H[1] = s1 * R_qq;
  H[0](0, 0) = -c1 * p.R;
  H[1](0, 0) = -s1 * p.R;
  for (int j = 1; j < 3; ++j) {
    H[0](0, j) = H[0](j, 0) = -s1 * R_q(j);
    H[1](0, j) = H[1](j, 0) = c1 * R_q(j);
  }
  H[2] << 0.0, 0.0, 0.0, 0.0, p.w22, p.w23, 0.0, p.w23, p.w33;
  return H;
}

SigmaConstraints sigmaConstraints(const LegParams& leg, const Eigen::Vector3d& q_rad,
                                  double sigma_min_m) {
  const Eigen::Vector3d theta = q_rad + leg.theta_offset_rad;
  const Planar p = planar(leg, theta);
  const double a2 = leg.a_m(1), a3 = leg.a_m(2);
  const double S2 = sigma_min_m * sigma_min_m;
  const double c3 = std::cos(theta(2)), s3 = std::sin(theta(2));
  const double k = a2 * a3;

  SigmaConstraints c;
  // c_0 = R^2.
  c.value(0) = p.R * p.R;
  c.gradient.row(0) << 0.0, 2.0 * p.R * p.R2, 2.0 * p.R * p.R3;
  c.hessian[0] << 0.0, 0.0, 0.0,
                  0.0, 2.0 * (p.R2 * p.R2 + p.R * p.R22), 2.0 * (p.R2 * p.R3 + p.R * p.R23),
                  0.0, 2.0 * (p.R2 * p.R3 + p.R * p.R23), 2.0 * (p.R3 * p.R3 + p.R * p.R33);
  // tr M and det M depend on theta3 only.
  const double tr = a2 * a2 + 2.0 * a3 * a3 + 2.0 * k * c3;
  const double tr_3 = -2.0 * k * s3, tr_33 = -2.0 * k * c3;
  const double det = k * k * s3 * s3;
  const double det_3 = 2.0 * k * k * s3 * c3, det_33 = 2.0 * k * k * (c3 * c3 - s3 * s3);
  c.value(1) = det - S2 * tr;
  c.gradient.row(1) << 0.0, 0.0, det_3 - S2 * tr_3;
  c.hessian[1].setZero();
  c.hessian[1](2, 2) = det_33 - S2 * tr_33;
  c.value(2) = tr;
  c.gradient.row(2) << 0.0, 0.0, tr_3;
  c.hessian[2].setZero();
  c.hessian[2](2, 2) = tr_33;
  const Eigen::Vector3d scale = constraintScale(leg);
  for (int i = 0; i < 3; ++i) {
    c.value(i) *= scale(i);
    c.gradient.row(i) *= scale(i);
    c.hessian[static_cast<std::size_t>(i)] *= scale(i);
  }
  return c;
}

Eigen::Vector3d sigmaConstraintLower(const LegParams& leg, double sigma_min_m) {
  const double S2 = sigma_min_m * sigma_min_m;
  return Eigen::Vector3d(S2, -S2 * S2, 2.0 * S2).cwiseProduct(constraintScale(leg));
}

BranchConstraints branchConstraints(const LegParams& leg, const Eigen::Vector3d& q_rad,
                                    const IkBranch& branch) {
  const Eigen::Vector3d theta = q_rad + leg.theta_offset_rad;
  const Planar p = planar(leg, theta);
  const double r = branch.reach_sign, e = branch.elbow_sign;
  const double c3 = std::cos(theta(2)), s3 = std::sin(theta(2));
  BranchConstraints b;
  b.value << r * p.R, e * s3;
  b.gradient << 0.0, r * p.R2, r * p.R3,
                0.0, 0.0, e * c3;
  b.hessian[0] << 0.0, 0.0, 0.0, 0.0, r * p.R22, r * p.R23, 0.0, r * p.R23, r * p.R33;
  b.hessian[1].setZero();
  b.hessian[1](2, 2) = -e * s3;
  return b;
}

}  // namespace quadtrack::verify
