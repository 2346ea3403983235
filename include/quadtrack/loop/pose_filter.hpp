#pragma once
// The closed loop's pose estimate (docs/commands/physics.md): an extended Kalman filter on
// the body's floor pose x = [x, y, psi] in W. Prediction: the gait's odometry,
// the body displacement d_B the kinematic walk commands in the body's own
// frame, x+ = [p + R(psi) d_B, psi]. Measurement: the ceiling camera's floor
// position of the robot's marker (and its heading when the marker shows one).
// Heading without a heading marker is observable through motion: a walk in
// the body's +x axis that the camera sees going elsewhere turns psi.

#include <Eigen/Core>

namespace quadtrack::loop {

struct PoseFilterParams {
  /// Odometry noise per prediction: fraction of the displacement (slip)
  /// plus a floor [m].
  double odometry_fraction = 0.3;
  double odometry_floor_m = 1e-4;
  /// Heading random walk per prediction [rad] (the body yawing on slipping feet).
  double heading_walk_rad = 2e-4;
  /// And per metre of the displacement [rad/m]: the body yaws as it walks, so
  /// the yaw between two frames grows with their spacing, not their count (the
  /// lit arena's walk in docs/commands/serve.md: 0.21 rad over 1.8 m of
  /// odometry, about 1 mrad a frame at 5 frames/s, where heading_walk alone
  /// left the estimate's lag at the 5-sigma gate).
  double heading_slip_rad_per_m = 0.2;
  /// The part of the last prediction's displacement the body may make only in
  /// this one: a robot that got its commands late holds its posture (its
  /// watchdog) and then takes them up at once, a frame late. Each prediction
  /// adds the position noise (odometry_fraction) of this share of the
  /// displacement before it; 1: all of it, a whole frame held
  /// (docs/commands/serve.md "A frame's commands made a frame late").
  double late_share = 1.0;
  double initial_position_sigma_m = 0.005;
  double initial_heading_sigma_rad = 0.02;
  /// Measurements farther than this many standard deviations (Mahalanobis)
  /// are outliers (a wrong detection), not used.
  double gate_sigmas = 5.0;
  /// After this many measurements rejected on end, the estimate is widened
  /// by its initial uncertainty (initial_*_sigma) and the gate tried again.
  int reopen_after_rejections = 10;
};

class PoseFilter {
 public:
  using Pose = Eigen::Vector3d;  // x [m], y [m], psi [rad]

  PoseFilter(const Pose& initial, const PoseFilterParams& params = {});

  /// Odometry: the body moved by d_B in its own frame (its noise: that of d_B
  /// and of late_share of the displacement predicted before).
  void predict(const Eigen::Vector2d& d_B_m);
  /// A camera position of the body [m] with its standard deviation. Returns
  /// false (and leaves the estimate) for an outlier.
  bool updatePosition(const Eigen::Vector2d& z_W_m, double sigma_m);
  /// Position and heading [rad] from a pose marker, gated apart: false when
  /// either is an outlier (the position taken all the same when only the
  /// heading was; neither when the position was).
  bool updatePose(const Eigen::Vector2d& z_W_m, double z_heading_rad, double sigma_m,
                  double sigma_heading_rad);

  const Pose& pose() const { return x_; }
  const Eigen::Matrix3d& covariance() const { return P_; }
  int rejected() const { return rejected_; }
  /// How often the gate was reopened (reopen_after_rejections).
  int reopened() const { return reopened_; }

  /// The prediction's map and its Jacobian d x+/d x (for the tests).
  static Pose motion(const Pose& x, const Eigen::Vector2d& d_B_m);
  static Eigen::Matrix3d motionJacobian(const Pose& x, const Eigen::Vector2d& d_B_m);

 private:
  template <int M>
  bool update(const Eigen::Matrix<double, M, 1>& innovation, const Eigen::Matrix<double, M, 3>& H,
              const Eigen::Matrix<double, M, M>& R, int& rejected_on_end);

  PoseFilterParams params_;
  Pose x_;
  Eigen::Matrix3d P_;
  int rejected_ = 0;
  // Each measurement's rejections on end (reopen_after_rejections).
  int position_rejected_on_end_ = 0;
  int heading_rejected_on_end_ = 0;
  int reopened_ = 0;
  // The last prediction's displacement [m] (late_share).
  double last_displacement_m_ = 0.0;
};


}  // namespace quadtrack::loop
