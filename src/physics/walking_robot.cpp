#include "quadtrack/physics/walking_robot.hpp"

#include <cmath>

namespace quadtrack::physics {

JointSource walkerSource(Walker& walker) {
  return [&walker](std::size_t k, JointCommand& command) {
    if (k > 0) {
      if (walker.finished()) return false;
      walker.step();
    }
    const WalkSample& s = walker.sample();
    const std::size_t legs = s.legs.size();
    command.q_rad.resize(legs);
    command.qdot_rad_s.resize(legs);
    command.stance.resize(legs);
    for (std::size_t i = 0; i < legs; ++i) {
      command.q_rad[i] = s.legs[i].q_rad;
      command.qdot_rad_s[i] = s.legs[i].qdot_rad_s;
      command.stance[i] = s.legs[i].stance;
    }
    command.com_W_m = s.com_W;
    return true;
  };
}

PhysicsWalkResult simulateWalkPhysics(const RobotDescription& description, const GaitSchedule& schedule,
                                      const PhysicsParams& physics, const WalkOptions& walk_options,
                                      const PhysicsWalkOptions& options) {
  const PhysicsRobot robot = physicsRobot(description, physics);
  Walker walker(description, schedule, walk_options);
  const Eigen::Vector2d start = walker.sample().p_WB.head<2>();
  return simulateWalk(robot, walkerSource(walker), description.controller.dt_s, start, 0.0, options);
}

}  // namespace quadtrack::physics
