#include "quadtrack/loop/pose_filter.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "quadtrack/common/geometry.hpp"

namespace quadtrack::loop {

PoseFilter::PoseFilter(const Pose& initial, const PoseFilterParams& params)
    : params_(params), x_(initial) {
  const double sp = params.initial_position_sigma_m, sh = params.initial_heading_sigma_rad;
  P_ = Eigen::Vector3d(sp * sp, sp * sp, sh * sh).asDiagonal();
}

PoseFilter::Pose PoseFilter::motion(const Pose& x, const Eigen::Vector2d& d) {
  const double c = std::cos(x(2)), s = std::sin(x(2));
  return Pose(x(0) + c * d.x() - s * d.y(), x(1) + s * d.x() + c * d.y(), x(2));
}

Eigen::Matrix3d PoseFilter::motionJacobian(const Pose& x, const Eigen::Vector2d& d) {
  const double c = std::cos(x(2)), s = std::sin(x(2));
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = -s * d.x() - c * d.y();
  F(1, 2) = c * d.x() - s * d.y();
  return F;
}

void PoseFilter::predict(const Eigen::Vector2d& d_B) {
  const Eigen::Matrix3d F = motionJacobian(x_, d_B);
  x_ = motion(x_, d_B);
  const double sp = params_.odometry_fraction * d_B.norm() + params_.odometry_floor_m;
  const double sh = params_.heading_walk_rad + params_.heading_slip_rad_per_m * d_B.norm();
  // What the body left of the last displacement it may make now, with its
  // slip (late_share). The two intervals' shares are not independent (what one
  // leaves the other makes), so adding both overstates the uncertainty of the
  // two together; the camera's fix between them (taken at 0.5 mm at least,
  // kCameraPositionFloor_m) takes the excess back. The heading's noise is not
  // widened: the yaw of a shift made late (10-11 mrad on the lit walk) is
  // inside the heading's gate already (kCameraHeadingFloor_rad, 3 mrad).
  const double sp_late = params_.odometry_fraction * params_.late_share * last_displacement_m_;
  last_displacement_m_ = d_B.norm();
  const double vp = sp * sp + sp_late * sp_late;
  P_ = F * P_ * F.transpose();
  P_.diagonal() += Eigen::Vector3d(vp, vp, sh * sh);
}

template <int M>
bool PoseFilter::update(const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, 3>& H,
                        const Eigen::Matrix<double, M, M>& R, int& rejected_on_end) {
  const Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + R;
  const Eigen::LDLT<Eigen::Matrix<double, M, M>> S_ldlt(S);
  const double gate2 = params_.gate_sigmas * params_.gate_sigmas;
  if (y.dot(S_ldlt.solve(y)) > gate2) {
    if (++rejected_on_end >= params_.reopen_after_rejections) {
      // The camera rejected for frames on end: the estimate has drifted from
      // the body (a yaw drift faster than heading_walk follows), not the
      // camera from it. Widen the estimate by its initial uncertainty and take
      // the measurement if it fits that.
      const double sp = params_.initial_position_sigma_m, sh = params_.initial_heading_sigma_rad;
      const Eigen::Matrix3d P_wide = P_ + Eigen::Matrix3d(Eigen::Vector3d(sp * sp, sp * sp, sh * sh).asDiagonal());
      const Eigen::LDLT<Eigen::Matrix<double, M, M>> wide_ldlt(H * P_wide * H.transpose() + R);
      if (y.dot(wide_ldlt.solve(y)) <= gate2) {
        P_ = P_wide;
        ++reopened_;
        return update<M>(y, H, R, rejected_on_end);
      }
    }
    ++rejected_;
    return false;
  }
  rejected_on_end = 0;
  const Eigen::Matrix<double, 3, M> K = S_ldlt.solve(H * P_).transpose();
  x_ += K * y;
  x_(2) = wrapAngle(x_(2));
  // Joseph form: stays symmetric positive semi-definite in floating point.
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() - K * H;
  P_ = A * P_ * A.transpose() + K * R * K.transpose();
  return true;
}

bool PoseFilter::updatePosition(const Eigen::Vector2d& z, double sigma_m) {
  Eigen::Matrix<double, 2, 3> H = Eigen::Matrix<double, 2, 3>::Zero();
  H(0, 0) = H(1, 1) = 1.0;
  const Eigen::Matrix2d R = sigma_m * sigma_m * Eigen::Matrix2d::Identity();
  return update<2>(z - x_.head<2>(), H, R, position_rejected_on_end_);
}

bool PoseFilter::updatePose(const Eigen::Vector2d& z, double z_heading, double sigma_m, double sigma_h) {
  // Gated apart: a heading the gate refuses (the heading disc half hidden, or
  // the estimate's heading drifted while the disc was out of sight) leaves the
  // robot disc's position usable. The noises are independent, so the two
  // updates in turn are the joint one when both are taken.
  if (!updatePosition(z, sigma_m)) return false;
  const Eigen::Matrix<double, 1, 3> H(0.0, 0.0, 1.0);
  return update<1>(Eigen::Matrix<double, 1, 1>(wrapAngle(z_heading - x_(2))), H,
                   Eigen::Matrix<double, 1, 1>(sigma_h * sigma_h), heading_rejected_on_end_);
}

}  // namespace quadtrack::loop
