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
  const double sh = params_.heading_walk_rad;
  P_ = F * P_ * F.transpose();
  P_.diagonal() += Eigen::Vector3d(sp * sp, sp * sp, sh * sh);
}

template <int M>
bool PoseFilter::update(const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, 3>& H,
                        const Eigen::Matrix<double, M, M>& R) {
  const Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + R;
  const Eigen::LDLT<Eigen::Matrix<double, M, M>> S_ldlt(S);
  if (y.dot(S_ldlt.solve(y)) > params_.gate_sigmas * params_.gate_sigmas) {
    ++rejected_;
    return false;
  }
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
  return update<2>(z - x_.head<2>(), H, R);
}

bool PoseFilter::updatePose(const Eigen::Vector2d& z, double z_heading, double sigma_m, double sigma_h) {
  const Eigen::Vector3d y(z.x() - x_(0), z.y() - x_(1), wrapAngle(z_heading - x_(2)));
  const Eigen::Matrix3d R = Eigen::Vector3d(sigma_m * sigma_m, sigma_m * sigma_m, sigma_h * sigma_h).asDiagonal();
  return update<3>(y, Eigen::Matrix3d::Identity(), R);
}

}  // namespace quadtrack::loop
