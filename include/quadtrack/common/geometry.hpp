#pragma once
// Plane geometry that several layers need (the walk's support margin, the
// navigation planner's clearance, the pose filter's and reach's headings):
// written once here.

#include <Eigen/Core>

namespace quadtrack {

/// Distance from p to the segment [a, b] (to a when b = a).
double segmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p);

/// An angle wrapped into (-pi, pi] [rad].
double wrapAngle(double angle_rad);

}  // namespace quadtrack
