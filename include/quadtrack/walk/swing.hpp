#pragma once
// The swing foot's curve: from lift-off p0 to touch-down p1 in time T, at
// phase s = t / T in [0, 1]:
//   horizontal  p0 + (p1 - p0) q((s - a) / (1 - 2a)), q(u) = 10 u^3 - 15 u^4 + 6 u^5
//               on [0, 1] (0 before, 1 after: zero velocity and acceleration at
//               both ends of the move), a = kSwingClearPhase
//   vertical    z0 + (z1 - z0) q(s) + h 64 s^3 (1 - s)^3
//               (the bump is h at s = 1/2, with zero velocity at both ends).
// The foot rises 64 a^3 (1 - a)^3 h (0.133 h) straight up before it moves
// across and comes down the same height straight at the end: a foot that meets
// the floor early (a body sagging under its load on compliant servos and a soft
// floor) does not scuff along it, nor drag at lift-off
// (docs/commands/walk.md#the-gait). The curve is C^2 (q has zero velocity and
// acceleration at its ends) and joins the stance (at rest) with zero velocity,
// so the foot's target is C^1 over the whole walk.

#include <Eigen/Core>

namespace quadtrack {

/// The phase the swing foot moves only vertically, after lift-off and before
/// touch-down: under MuJoCo it takes the default gait's horizontal touch-down
/// speed from 29 to 3 mm/s (docs/commands/physics.md).
constexpr double kSwingClearPhase = 0.15;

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
