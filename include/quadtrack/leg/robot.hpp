#pragma once
// A robot: legs mounted at hips on the body. Frame B: the body, x forward,
// z up, metres. Each leg's hip frame H has its origin at p_BH and is turned
// by `yaw` about B's z axis; the leg's own kinematics (leg.hpp) are in H.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "quadtrack/leg/leg.hpp"

namespace quadtrack {

struct RobotLeg {
  std::string name;                                  // unique, e.g. "front_left"
  Eigen::Vector3d p_BH_m = Eigen::Vector3d::Zero();  // hip origin in the body frame [m]
  double yaw_rad = 0.0;                              // hip frame turned about body z [rad]
  LegParams leg;
};

struct RobotParams {
  std::vector<RobotLeg> legs;
};

/// Throws ParamError (keys "hips", "hips[i].name", "hips[i].position",
/// "hips[i].yaw", and the leg's own keys "leg.a[0]", ...) for no
/// legs, an empty or repeated name, non-finite numbers or an invalid leg.
void validate(const RobotParams& robot);

/// One leg at the body origin with yaw 0 (the hip frame is the body frame).
RobotParams singleLegRobot(const LegParams& leg, const std::string& name = "leg");

/// A crab-step direction beta (from +y towards +x, eq. 11) of the body, in a
/// hip frame: the same displacement seen from a frame turned by yaw.
double hipDirection(const RobotLeg& leg, double beta_B_rad);

/// A point of a leg's hip frame in the body frame.
Eigen::Vector3d hipToBody(const RobotLeg& leg, const Eigen::Vector3d& p_H);

}  // namespace quadtrack
