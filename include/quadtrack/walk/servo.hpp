#pragma once
// What a gait schedule asks of the servos (docs/commands/walk.md#servos),
// before any leg moves.
//
// Speed. Each foot target (hip frame) and its velocity give the joints'
// planned rates qdot = J(q)^-1 pdot_d_H at q = IK(p_d_H) on the home branch:
// the feed-forward part of eq. (18), what the controller commands with e = 0.
// The schedule scales with the cycle time T (every phase is a fraction of T,
// the footholds do not depend on it), so the planned rates scale as 1/T and
// the shortest cycle time within the servos is T * max_ij(|qdot_ij| / max_speed_j).
//
// Torque (quasi-static). The body's weight m g at its CoM shared by the stance
// feet as vertical forces that balance it (three feet: the unique solution;
// four: the least-squares one), each held by tau = J_H^T R_HW f on its leg;
// inertia and the links' own weight are left out (the physics reports the
// torques MuJoCo's actuators give). Fewer than three stance feet hold no
// static load: such samples are not counted (and the walk is unstable there).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/control/controller.hpp"

namespace quadtrack {

struct RobotDescription;  // walk.hpp
struct GaitSchedule;

constexpr double kGravity_m_s2 = 9.81;

/// The largest planned demand of one kind: its value, when, on which leg and joint.
struct ServoPeak {
  double value = 0.0;  // [rad/s] or [N m]
  double ratio = 0.0;  // value / the servo's limit for that joint
  double t_s = 0.0;
  int leg = 0;
  int joint = 0;       // 0..2 (joint 1..3)
};

struct ServoDemand {
  ServoPeak speed;   // planned |qdot_i|
  ServoPeak torque;  // quasi-static |tau_i|
  long samples = 0;  // the times checked
  /// The shortest cycle time whose planned speeds fit the servos: cycle_time * speed.ratio [s].
  double min_cycle_time_s = 0.0;
};

/// The schedule's demand at every `interval_s` and at every lift-off, apex
/// and touch-down (the times checkReach looks at). Needs a schedule within
/// reach (checkReach first): a target off the home branch throws ParamError.
ServoDemand servoDemand(const RobotDescription& description, const GaitSchedule& schedule,
                        double interval_s);

/// A gait the servos cannot walk: the key to change, and why.
struct ServoViolation {
  std::string key;       // "gait.cycle_time" (speed) or "servos.max_torque" (torque)
  std::string expected;  // what would fit
  std::string found;     // the planned peak: value, leg, joint, time
};

/// None when the demand is within the servos (ratios <= 1), else the first of
/// speed (key gait.cycle_time, with the shortest cycle time that fits) and torque.
std::optional<ServoViolation> checkServos(const RobotDescription& description,
                                          const ServoDemand& demand);

/// The controller a walking robot's legs run: the description's with the rate
/// limit max_joint_speed = the slowest joint's servo max_speed (one number: the
/// robot file has no controller.max_joint_speed).
ControllerParams walkController(const RobotDescription& description);

/// Vertical forces [N] of the stance feet (floor points, their count 3 or 4)
/// that hold weight_N at com_W: the unique solution for three, the
/// least-squares one for four. Throws std::invalid_argument for another count.
std::vector<double> stanceForces(const std::vector<Eigen::Vector2d>& feet_W,
                             const Eigen::Vector2d& com_W, double weight_N);

}  // namespace quadtrack
