#pragma once
// The robot file's `physics` section (optional; absent keys keep the
// PhysicsParams defaults; the servos' torque and speed limits are the
// top-level `servos` section's, read with the robot):
//   physics:
//     link_masses: [0.02, 0.04, 0.05]  # links 1..3 [kg]
//     link_radius: 0.006               # capsules [m]
//     foot_radius: 0.008               # foot spheres [m]
//     foot_mass: 0.005                 # [kg]
//     friction: 1.0                    # foot on floor
//     kp: 20.0                         # servo position gain [N m/rad]
//     kv: 0.3                          # servo velocity gain [N m s/rad]
//     armature: 0.001                  # rotor inertia at the joint [kg m^2]
//     timestep: 0.001                  # MuJoCo step [s]

#include <string>

#include "quadtrack/physics/model.hpp"

namespace quadtrack::physics {

/// Throws io::InputError naming the file, line and key for an unknown key or
/// a value that is not a finite positive number (gains <= 0 included).
PhysicsParams loadPhysicsParams(const std::string& robot_path);
PhysicsParams parsePhysicsParams(const std::string& yaml_text, const std::string& source);

}  // namespace quadtrack::physics
