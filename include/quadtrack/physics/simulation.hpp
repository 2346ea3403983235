#pragma once
// The robot under MuJoCo: a model loaded from the generated MJCF, stepped
// with joint commands (position and velocity servos), read back as body pose,
// joint angles, foot positions and foot contacts. MuJoCo stays inside
// src/physics/ (this header needs Eigen only).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "quadtrack/physics/model.hpp"

namespace quadtrack::physics {

/// The simulated state, all in W.
struct SimState {
  double t_s = 0.0;
  Eigen::Vector3d p_WB_m = Eigen::Vector3d::Zero();  // body origin
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d com_body_W_m = Eigen::Vector3d::Zero();   // the body's own centre of mass
  Eigen::Vector3d com_robot_W_m = Eigen::Vector3d::Zero();  // body, links and feet
  std::vector<Eigen::Vector3d> q_rad;      // per leg, joint readings
  std::vector<Eigen::Vector3d> qdot_rad_s; // per leg
  std::vector<Eigen::Vector3d> foot_W_m;   // per leg, foot sphere centre
  std::vector<bool> in_contact;            // per leg, foot touches the floor
  std::vector<double> normal_force_N;      // per leg, floor's normal force on the foot
  std::vector<Eigen::Vector3d> tau_N_m;    // per leg, servo torque applied

  /// Roll and pitch of the body relative to a body turned by `yaw0` about
  /// W's z axis only [rad].
  double roll_rad() const;
  double pitch_rad() const;
  double yaw_rad() const;
};

/// MuJoCo's warnings and errors go to stderr, never to stdout (the commands'
/// report): a warning is shown a few times, an error ends the process with
/// exit 1 after one line. Called by every user of MuJoCo here before it
/// loads a model; once is enough.
void routeMujocoMessages();

class Simulation {
 public:
  /// Validates the robot, generates its MJCF and loads it. Throws ParamError
  /// for an invalid robot, std::runtime_error if MuJoCo refuses the model.
  explicit Simulation(const PhysicsRobot& robot);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Places the body at (x, y) with heading yaw, the legs at q (per leg), at
  /// the height where the lowest foot touches the floor, at rest, t = 0, and
  /// holds the servos at q.
  void reset(const Eigen::Vector2d& xy_W_m, double yaw_rad, const std::vector<Eigen::Vector3d>& q_rad);

  /// Servo set points (per leg, joint readings and speeds) held until changed.
  void command(const std::vector<Eigen::Vector3d>& q_rad, const std::vector<Eigen::Vector3d>& qdot_rad_s);

  /// Advances by whole MuJoCo steps until t >= t_end (at least one step).
  void advanceTo(double t_end_s);

  SimState state() const;
  /// MuJoCo's generalized positions (body position, quaternion w x y z, the
  /// joints in model order), and setting them (at rest, forward kinematics
  /// recomputed) to show a recorded state.
  std::vector<double> positions() const;
  void setPositions(const std::vector<double>& qpos);
  double time() const;
  double timestep() const;
  const PhysicsRobot& robot() const { return robot_; }
  const std::string& mjcf() const { return mjcf_; }

  /// The loaded model's values (for tests against the description): mass of a
  /// named body, range of a named joint, friction of a named geom.
  double bodyMass(const std::string& body) const;
  Eigen::Vector3d bodyInertia(const std::string& body) const;
  Eigen::Vector2d jointRange(const std::string& joint) const;
  bool jointLimited(const std::string& joint) const;
  double geomFriction(const std::string& geom) const;
  int actuatorCount() const;

  /// MuJoCo's own raw handles (mjModel*, mjData*) for the renderer in src/physics/.
  const void* model() const;
  const void* data() const;
  void* mutableData();

 private:
  struct Impl;
  PhysicsRobot robot_;
  std::string mjcf_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadtrack::physics
