#pragma once
// The paper's leg (Tables II/III) at four hips of a 0.2 m square, each hip
// frame turned by its yaw and rolled by pi about its x axis so that the feet
// stand below the hips (eq. (9) at home puts the foot 5.8 cm above the hip).

#include <Eigen/Geometry>
#include <string>

#include "quadtrack/physics/model.hpp"

namespace quadtrack::test {

inline physics::PhysicsRobot paperPhysicsRobot() {
  physics::PhysicsRobot robot;
  const char* names[4] = {"front_left", "front_right", "rear_left", "rear_right"};
  const double x[4] = {0.1, 0.1, -0.1, -0.1}, y[4] = {0.1, -0.1, 0.1, -0.1};
  const double yaw[4] = {M_PI / 4, -M_PI / 4, 3 * M_PI / 4, -3 * M_PI / 4};
  for (int i = 0; i < 4; ++i) {
    physics::PhysicsLeg leg;
    leg.name = names[i];
    leg.p_BH_m = Eigen::Vector3d(x[i], y[i], 0.0);
    leg.R_BH = (Eigen::AngleAxisd(yaw[i], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).matrix();
    robot.legs.push_back(leg);
  }
  robot.body.standing_height_m = physics::standingBodyHeight(
      robot, std::vector<Eigen::Vector3d>(4, robot.legs[0].leg.home_rad));
  return robot;
}

}  // namespace quadtrack::test
