#pragma once
// Robust circle through edge points: the algebraic (Kasa) fit as a start, then
// Gauss-Newton on the geometric distances with Huber, then Tukey, weights, and
// restarts that leave parts of the rim out, so that a notch (a highlight at
// the rim, a shadowed side) does not bend it.
// Works in any unit: pixels, or floor metres for edges mapped to the floor.

#include <Eigen/Core>
#include <vector>

namespace quadtrack::vision {

struct CircleFit {
  bool ok = false;  // false for fewer than 3 points or points on a line
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
  double rms = 0.0;    // of the inliers' distances to the circle
  int inliers = 0;     // points with a non-zero final (Tukey) weight
  double scale = 0.0;  // robust spread of the distances (1.4826 MAD, >= min_scale)
};

struct CircleFitParams {
  double min_scale = 0.05;  // floor on the robust scale, in the points' unit (sub-pixel edges)
  int huber_iterations = 4;
  int tukey_iterations = 8;
  // When the robust fit leaves the points spread (rms > 10 min_scale), restart
  // it from circles through all but 3 of 8 sectors (least median distance),
  // which frees it from a notch in the rim. Costs 56 algebraic fits.
  bool restarts = true;
};

/// The least-squares solution of x^2 + y^2 + D x + E y + F = 0 (Kasa).
CircleFit algebraicCircleFit(const std::vector<Eigen::Vector2d>& points);

CircleFit fitCircle(const std::vector<Eigen::Vector2d>& points, const CircleFitParams& params);

/// A ball lying on the floor (z = 0), seen from the camera centre p_W_camera
/// (z > 0): its silhouette's edges, mapped to the floor, are where the rays
/// from the camera tangent to the ball meet the floor. Fits the ball (contact
/// point `center`, `radius`) to those rays: each ray's distance to the ball's
/// centre (x, y, r) minus r, by the same robust Gauss-Newton as fitCircle,
/// from the circle through the floor points. The residuals are metres
/// perpendicular to the rays (rms, scale).
CircleFit fitBallOnFloor(const std::vector<Eigen::Vector2d>& floor_points,
                         const Eigen::Vector3d& p_W_camera, const CircleFitParams& params);

/// Distance of a point to the circle (cx, cy, R), |p - c| - R, and (when asked)
/// its gradient with respect to (cx, cy, R), analytic; what fitCircle's
/// Gauss-Newton steps use.
inline double circleResidual(const Eigen::Vector2d& point, const Eigen::Vector3d& circle,
                             Eigen::Vector3d* gradient = nullptr) {
  const Eigen::Vector2d d = point - circle.head<2>();
  const double rho = d.norm();
  if (gradient) {
    // At the centre itself the direction is undefined; any unit vector will do.
    const Eigen::Vector2d u = rho > 0.0 ? Eigen::Vector2d(d / rho) : Eigen::Vector2d::UnitX();
    *gradient << -u.x(), -u.y(), -1.0;
  }
  return rho - circle.z();
}

}  // namespace quadtrack::vision
