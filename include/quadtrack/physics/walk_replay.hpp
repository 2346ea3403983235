#pragma once
// A kinematic walk replayed under MuJoCo (docs/commands/physics.md, "quadtrack walk --physics
// mujoco"): the walk's joint commands (the backstepping controller's qdot, integrated to q) drive
// the servos; the simulation reports whether the robot fell, how much its feet slipped, how far its
// CoM left the kinematic path, and its support margin with the feet actually in contact.

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/physics/model.hpp"
#include "quadtrack/physics/simulation.hpp"

namespace quadtrack::physics {

/// The kinematic walk's commands, sampled every dt from t = 0.
struct JointPlan {
  double dt_s = 1e-3;
  std::vector<std::vector<Eigen::Vector3d>> q_rad;       // [sample][leg] joint readings
  std::vector<std::vector<Eigen::Vector3d>> qdot_rad_s;  // [sample][leg]
  std::vector<Eigen::Vector3d> com_W_m;  // [sample] the kinematic body's CoM
  std::vector<std::vector<bool>> stance; // [sample][leg] the gait's stance legs
  Eigen::Vector2d start_xy_W_m = Eigen::Vector2d::Zero();  // body origin at t = 0
  double yaw_rad = 0.0;  // the body's constant heading
};

/// Throws std::invalid_argument unless the plan has samples with one vector
/// per leg of the robot, a positive dt and finite values.
void validatePlan(const JointPlan& plan, std::size_t leg_count);

/// One control sample of a walk's commands.
struct JointCommand {
  std::vector<Eigen::Vector3d> q_rad, qdot_rad_s;  // per leg
  Eigen::Vector3d com_W_m = Eigen::Vector3d::Zero();  // the kinematic body's CoM
  std::vector<bool> stance;                        // per leg
};

/// Commands one control sample at a time (a walk too long to hold in memory
/// at 1 kHz): fills sample k (time k dt) and returns true, or returns false
/// after the last one. Called with k = 0, 1, 2, ... in order.
using JointSource = std::function<bool(std::size_t k, JointCommand& command)>;

/// The source that reads a JointPlan.
JointSource planSource(const JointPlan& plan);

struct PhysicsWalkOptions {
  double settle_s = 0.5;     // the robot stands at the plan's first sample this long first [s]
  double record_dt_s = 0.01; // the recorded samples' period [s]
};

/// The simulated robot at one recorded time (t = 0 when the walk starts).
struct PhysicsSample {
  double t_s = 0.0;
  Eigen::Vector3d com_body_W_m = Eigen::Vector3d::Zero();   // simulated body CoM
  Eigen::Vector3d com_plan_W_m = Eigen::Vector3d::Zero();   // kinematic body CoM
  Eigen::Vector3d com_robot_W_m = Eigen::Vector3d::Zero();  // whole robot
  double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
  std::vector<Eigen::Vector3d> foot_W_m;
  std::vector<bool> in_contact;
  std::vector<double> normal_force_N;
  double contact_margin_m = 0.0;  // stabilityMargin of the feet in contact (walk/stability.hpp)
  std::vector<double> qpos;       // MuJoCo's state, to render it (Simulation::positions)
};

/// One foot's stay on the floor: from touch-down to lift-off.
struct FootContact {
  std::size_t leg = 0;
  double t_begin_s = 0.0, t_end_s = 0.0;
  double slip_m = 0.0;  // largest horizontal distance from the touch-down point
};

/// The walk JSON's "physics".
struct PhysicsReport {
  bool fell = false;
  double fell_time_s = std::numeric_limits<double>::quiet_NaN();
  double max_roll_rad = 0.0, max_pitch_rad = 0.0;
  double max_foot_slip_m = 0.0, mean_foot_slip_m = 0.0;
  double path_deviation_m = 0.0;   // max horizontal |simulated - kinematic body CoM|
  double final_deviation_m = 0.0;  // the same at the end
  /// Smallest contactMargin over the samples; -inf when at some sample no
  /// foot touched the floor (the JSON writes null and says so).
  double min_contact_margin_m = 0.0;
  double min_margin_time_s = 0.0;
  /// NaN without a stance sample past kLoadTransfer_s (null in the JSON).
  double min_stance_normal_force_N = 0.0;
  double min_stance_normal_force_time_s = 0.0;
  std::optional<int> min_stance_normal_force_leg;  // index in the robot's legs; none without stance samples
  /// A foot the gait has in stance (past kLoadTransfer_s) that MuJoCo has off
  /// the floor: each run of such samples is one loss; their number, the
  /// longest and all of them together [s] (the force is 0 N then).
  int stance_contact_losses = 0;
  double longest_stance_contact_loss_s = 0.0;
  double stance_contact_loss_time_s = 0.0;
  /// The longest time from a stance's first loss to that foot's lift-off
  /// [s]: a loss only just before a lift-off is the foot the sway has already
  /// unloaded; infinity for a loss in a stance that ends with the walk.
  double stance_contact_loss_lead_s = 0.0;
  /// The servos as MuJoCo drives them: the largest |actuator torque| and
  /// |joint speed| over joints and samples, when and where (leg index, joint 0..2).
  double max_joint_torque_N_m = 0.0, max_joint_torque_time_s = 0.0;
  double max_joint_speed_rad_s = 0.0, max_joint_speed_time_s = 0.0;
  int max_joint_torque_leg = 0, max_joint_torque_joint = 0;
  int max_joint_speed_leg = 0, max_joint_speed_joint = 0;
  std::size_t contacts = 0;        // touch-downs counted
  double simulated_time_s = 0.0;   // walk time simulated (without settling)
  Eigen::Vector3d final_com_W_m = Eigen::Vector3d::Zero();  // simulated body CoM at the end
};

struct PhysicsWalkResult {
  PhysicsReport report;
  std::vector<PhysicsSample> samples;
  std::vector<FootContact> contacts;
};


/// The fall test (docs/commands/physics.md): the body below half its standing height, or
/// roll or pitch beyond 30 degrees.
bool hasFallen(const PhysicsRobot& robot, double body_z_m, double roll_rad, double pitch_rad);
constexpr double kFallTilt_rad = 30.0 * M_PI / 180.0;

/// The measures of a physics walk, fed one control sample at a time (the
/// state reached at plan time t and the commands the gait gives at t), so
/// that a closed loop stepping the simulation itself gets the same report.
class WalkMonitor {
 public:
  WalkMonitor(const PhysicsRobot& robot, const PhysicsWalkOptions& options = {});
  void observe(double t_s, const SimState& state, const JointCommand& command,
               const std::vector<double>& qpos);
  /// The report and samples (the last observed state recorded too).
  PhysicsWalkResult finish();

 private:
  PhysicsRobot robot_;
  PhysicsWalkOptions options_;
  PhysicsWalkResult result_;
  std::vector<double> stance_since_, last_contact_, loss_s_, first_loss_;
  // loss_s_: the open loss's length; first_loss_: the stance's first loss time; -1 without
  std::vector<int> open_;
  std::vector<Eigen::Vector2d> touchdown_, feet_;
  double next_record_ = 0.0, t_first_ = -1.0, t_last_ = 0.0;
  PhysicsSample last_;
};

/// Replays the plan. Stance normal force: the smallest force of a foot the
/// gait has in stance, over the samples where it has been in stance for at
/// least kLoadTransfer_s (the time the foot takes to take its load); a
/// sample's time step counts towards a contact loss (PhysicsReport).
PhysicsWalkResult simulateWalk(const PhysicsRobot& robot, const JointPlan& plan,
                               const PhysicsWalkOptions& options = {});
/// The same from a source of commands every dt, the body starting at (x, y)
/// with heading yaw.
PhysicsWalkResult simulateWalk(const PhysicsRobot& robot, const JointSource& source, double dt_s,
                               const Eigen::Vector2d& start_xy_W_m, double yaw_rad,
                               const PhysicsWalkOptions& options = {});
constexpr double kLoadTransfer_s = 0.05;

}  // namespace quadtrack::physics
