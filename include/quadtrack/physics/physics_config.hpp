#pragma once
// The robot file's `physics` section (optional; absent keys keep the
// PhysicsParams defaults): its keys, units, ranges and defaults are
// PhysicsParams::Describe's (physics/model.hpp); the servos' torque and speed
// limits are the top-level `servos` section's, read with the robot.

#include <string>

#include "quadtrack/physics/model.hpp"

namespace quadtrack::physics {

/// Throws io::InputError naming the file, line and key for an unknown key or
/// a value that is not a finite positive number (gains <= 0 included).
PhysicsParams loadPhysicsParams(const std::string& robot_path);
PhysicsParams parsePhysicsParams(const std::string& yaml_text, const std::string& source);

}  // namespace quadtrack::physics
