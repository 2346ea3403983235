#pragma once
// The walk (docs/commands/walk.md) under MuJoCo: the walking robot's description as a
// rigid-body model, and its Walker's joint commands (eq. 18's qdot,
// integrated) as the servos' set points, one control sample at a time.

#include "quadtrack/physics/walk_replay.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::physics {

/// physicsRobot (physics/model.hpp) of a walking robot's description.
inline PhysicsRobot physicsRobot(const RobotDescription& description, const PhysicsParams& physics) {
  return physicsRobot(description.robot, physics);
}

/// The Walker's commands at every control sample as a JointSource (the
/// Walker stepped as the source is read; it must outlive the source).
JointSource walkerSource(Walker& walker);

/// The schedule walked under MuJoCo from its start (the body at the first
/// body point, heading 0: the walk keeps R_WB = I).
PhysicsWalkResult simulateWalkPhysics(const RobotDescription& description, const GaitSchedule& schedule,
                                      const PhysicsParams& physics, const WalkOptions& walk_options = {},
                                      const PhysicsWalkOptions& options = {});

}  // namespace quadtrack::physics
