#include "quadtrack/walk/default_robot.hpp"

#include "quadtrack/paper/paper.hpp"

namespace quadtrack {

RobotDescription defaultRobot() {
  RobotDescription d;
  const LegParams leg = paper::leg();
  constexpr double kHalfSide_m = 0.10;
  const struct {
    const char* name;
    double x, y, yaw;
  } hips[kWalkLegs] = {{"front_left", kHalfSide_m, kHalfSide_m, M_PI / 4},
                       {"front_right", kHalfSide_m, -kHalfSide_m, -M_PI / 4},
                       {"rear_left", -kHalfSide_m, kHalfSide_m, 3 * M_PI / 4},
                       {"rear_right", -kHalfSide_m, -kHalfSide_m, -3 * M_PI / 4}};
  for (const auto& h : hips)
    d.robot.legs.push_back(
        RobotLeg{h.name, Eigen::Vector3d(h.x, h.y, 0.0), h.yaw, leg, HipMounting::kZDown});
  d.robot.body = BodyParams{};
  d.robot.body.standing_height_m = standingBodyHeight(d.robot);
  d.gait = GaitParams{};
  d.controller = paper::controller();
  return d;
}

}  // namespace quadtrack
