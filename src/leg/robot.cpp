#include "quadtrack/leg/robot.hpp"

#include <cmath>
#include <set>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

void validate(const RobotParams& robot) {
  if (robot.legs.empty()) throw ParamError("hips", "at least one hip", "none");
  std::set<std::string> names;
  for (std::size_t i = 0; i < robot.legs.size(); ++i) {
    const RobotLeg& leg = robot.legs[i];
    const std::string key = "hips[" + std::to_string(i) + "]";
    if (leg.name.empty()) throw ParamError(key + ".name", "a non-empty name", "''");
    if (!names.insert(leg.name).second)
      throw ParamError(key + ".name", "a name used by no other hip", "'" + leg.name + "' again");
    for (int k = 0; k < 3; ++k)
      requireFinite(key + ".position[" + std::to_string(k) + "]", leg.p_BH_m(k));
    requireFinite(key + ".yaw", leg.yaw_rad);
    validate(leg.leg);
  }
}

RobotParams singleLegRobot(const LegParams& leg, const std::string& name) {
  RobotParams robot;
  robot.legs.push_back(RobotLeg{name, Eigen::Vector3d::Zero(), 0.0, leg});
  return robot;
}

double hipDirection(const RobotLeg& leg, double beta_B_rad) {
  // d_B = [sin beta, cos beta]; d_H = Rz(yaw)^T d_B = [sin(beta + yaw), cos(beta + yaw)].
  return beta_B_rad + leg.yaw_rad;
}

Eigen::Vector3d hipToBody(const RobotLeg& leg, const Eigen::Vector3d& p_H) {
  const double c = std::cos(leg.yaw_rad), s = std::sin(leg.yaw_rad);
  return leg.p_BH_m +
         Eigen::Vector3d(c * p_H.x() - s * p_H.y(), s * p_H.x() + c * p_H.y(), p_H.z());
}

}  // namespace quadtrack
