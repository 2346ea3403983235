#pragma once
// The swing foot's curve: from lift-off p0 to touch-down p1 in time T, at
// phase s = t / T in [0, 1]:
//   horizontal  p0 + (p1 - p0) (10 s^3 - 15 s^4 + 6 s^5)   (quintic: zero velocity
//               and acceleration at both ends)
//   vertical    z0 + (z1 - z0) (same quintic) + h 64 s^3 (1 - s)^3
//               (the bump is h at s = 1/2, with zero velocity at both ends).
// The curve is C^2 inside and joins the stance (at rest) with zero velocity, so
// the foot's target is C^1 over the whole walk.

#include <Eigen/Core>

namespace quadtrack {

struct SwingPoint {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  // [m/s]
};

/// The point at time t of a swing of duration T (t clamped to [0, T]); `up` is
/// the floor normal of W (z).
SwingPoint swingPoint(const Eigen::Vector3d& p0_W, const Eigen::Vector3d& p1_W, double height_m,
                      double duration_s, double t_s);

/// The quintic 10 s^3 - 15 s^4 + 6 s^5 and its derivative in s.
double smoothStep(double s);
double smoothStepDerivative(double s);

}  // namespace quadtrack
