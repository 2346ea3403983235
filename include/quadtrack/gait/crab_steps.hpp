#pragma once
// Path discretization into crab-gait steps, section IV.A.

#include <Eigen/Core>
#include <vector>

#include "quadtrack/common/bounds.hpp"

namespace quadtrack {

/// One crab step of the body: displacement r [sin beta, cos beta] in the floor
/// frame W, the paper's p_r of eq. (11) (beta measured from +y towards +x).
struct CrabStep {
  double r_m = 0.0;       // step length [m]
  double beta_rad = 0.0;  // direction [rad], atan2(dx, dy), in (-pi, pi]
  Eigen::Vector2d start_W = Eigen::Vector2d::Zero();  // body position before the step [m]
  Eigen::Vector2d end_W = Eigen::Vector2d::Zero();    // body position after the step [m]
};


/// The most steps one discretization may produce (a 1 km path at 0.1 mm).
constexpr double kMaxCrabSteps = 1e7;

/// Eq. (11)'s p_r = [r sin beta, r cos beta, 0]: a crab step of length r in
/// direction beta (from +y towards +x).
Eigen::Vector3d crabStepOffset(double r_m, double beta_rad);

/// Eq. (11): p_d = p_e0 + p_r. The one place the equation is written: the
/// single-leg step (controller), the path's steps, verify's reach segments and
/// the walk's footholds all call it.
Eigen::Vector3d crabStepTarget(const Eigen::Vector3d& p_e0, double r_m, double beta_rad);

/// Step displacement of eq. (11) in the floor plane: the first two components of p_r.
Eigen::Vector2d stepDisplacement(double r_m, double beta_rad);

/// Resamples the polyline `path_W` at arc lengths r, 2r, ... and its end; each
/// step joins consecutive samples. A step's length is r except where the path
/// bends inside it (the chord is then shorter) and for the last step, which is
/// the remainder (never dropped; one shorter than 1e-12 m is merged away).
/// Steps chain exactly: step k ends where step k+1 starts, the first starts at
/// path_W.front() and the last ends at path_W.back(). Throws ParamError for
/// r <= 0, a non-finite point or more than kMaxCrabSteps steps. An empty or
/// zero-length path gives no steps.
std::vector<CrabStep> discretizePath(const std::vector<Eigen::Vector2d>& path_W, double r_m);

}  // namespace quadtrack
