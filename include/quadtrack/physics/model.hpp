#pragma once
// The robot as a rigid-body model for MuJoCo (docs/commands/physics.md): what the kinematic
// robot description does not say (link masses, foot spheres, friction,
// actuator gains) and the MJCF generated from both. Frames: W the world
// (z up, the floor at z = 0), B the body, H each leg's hip frame, all metres;
// masses kg, gains N m/rad and N m s/rad.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "quadtrack/leg/leg.hpp"
#include "quadtrack/leg/robot.hpp"

namespace quadtrack::physics {

/// The `physics` section of the robot file.
struct PhysicsParams {
  Eigen::Vector3d link_mass_kg = Eigen::Vector3d(0.02, 0.04, 0.05);  // links 1..3 (motors inside)
  double link_radius_m = 0.0025;  // capsule radius of every link [m], <= foot_radius
  /// Foot sphere [m]. Small: a sphere on a link that turns in stance rolls, and its
  /// centre (the kinematic foot point) moves by radius x turn (docs/commands/physics.md).
  double foot_radius_m = 0.003;
  double foot_mass_kg = 0.005;    // foot sphere [kg]
  double friction = 1.0;          // sliding friction coefficient of foot and floor
  double kp_N_m_rad = 20.0;       // position gain of each joint servo [N m/rad]
  double kv_N_m_s_rad = 0.3;      // velocity gain (on qdot_cmd - qdot) [N m s/rad]
  // The servos' torque and speed limits are the robot's (RobotParams::servos).
  double armature_kg_m2 = 1e-3;   // reflected rotor inertia of each joint [kg m^2]
  double timestep_s = 1e-3;       // MuJoCo step [s]
  /// MuJoCo's noslip solver passes: without them its soft friction lets a
  /// loaded stance foot creep (docs/commands/physics.md), in [0, 100].
  int noslip_iterations = 3;
};
constexpr int kMaxNoslipIterations = 100;

/// Throws ParamError ("physics.kp", "physics.link_masses", ...) for values
/// that are not finite and positive (friction, gains, masses, radii, timestep),
/// ("physics.link_radius") links thicker than the foot (they would touch the
/// floor first), noslip_iterations outside [0, 100].
void validate(const PhysicsParams& params);

/// One leg of the rigid-body robot: its hip frame's pose in B and its DH leg.
struct PhysicsLeg {
  std::string name;
  Eigen::Vector3d p_BH_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_BH = Eigen::Matrix3d::Identity();  // hip frame axes in B (mounting included)
  LegParams leg;
};

/// The body: a box with its mass at com_B (inertia of a uniform box of that
/// size about the centre of mass).
struct PhysicsBody {
  double mass_kg = 1.0;
  Eigen::Vector3d com_B_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d(0.26, 0.26, 0.04);  // full extents x, y, z
  /// The body origin above the floor when the foot points (eq. 9, the foot
  /// spheres' centres) stand on it at home [m]; the spheres lift it by their radius.
  double standing_height_m = 0.0576;
};

struct PhysicsRobot {
  PhysicsBody body;
  std::vector<PhysicsLeg> legs;
  PhysicsParams physics;
  /// Joint k of every leg: its servo gives at most max_torque(k) (forcerange)
  /// and its velocity set point is limited to max_speed(k) (Simulation::command).
  ServoParams servos;
};

/// Throws ParamError for an invalid body, leg or physics section.
void validate(const PhysicsRobot& robot);

/// Principal moments of a uniform box of that mass and full extents [kg m^2].
Eigen::Vector3d boxInertia(double mass_kg, const Eigen::Vector3d& size_m);

/// The MJCF (MuJoCo 2.2 XML) of the robot on a floor plane. Names: body
/// "torso" (free joint "root"), per leg `name` the bodies `<name>_link1..3`,
/// hinge joints `<name>_q1..3` (limited, range = joint limits; qpos is the
/// joint reading q, the DH offset is built into the link frames), geoms
/// `<name>_link1..3` (capsules) and `<name>_foot` (sphere), actuators
/// `<name>_q1..3_servo` (tau = kp (q_cmd - q) + kv (qdot_cmd - qdot), one
/// general actuator forcelimited to +-max_torque of its joint);
/// geom "floor". `floor_size_m` is the half extent of the floor plane.
std::string mjcfModel(const PhysicsRobot& robot, double floor_size_m = 20.0);

/// Body origin height above the floor at which the lowest foot sphere at the
/// joint readings `q` (one per leg) just touches it [m].
double standingBodyHeight(const PhysicsRobot& robot, const std::vector<Eigen::Vector3d>& q_rad);

/// Foot centre of a leg in B at joint readings q.
Eigen::Vector3d footInBody(const PhysicsLeg& leg, const Eigen::Vector3d& q_rad);

/// Total mass: body, links and feet [kg].
double totalMass(const PhysicsRobot& robot);

}  // namespace quadtrack::physics
