#pragma once
// The robot as a rigid-body model for MuJoCo (docs/commands/physics.md): what the kinematic
// robot description does not say (link masses, foot spheres, friction,
// actuator gains) and the MJCF generated from both. Frames: W the world
// (z up, the floor at z = 0), B the body, H each leg's hip frame, all metres;
// masses kg, gains N m/rad and N m s/rad.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/leg/robot.hpp"

namespace quadtrack::physics {

/// Bounds of the physics section, inside what MuJoCo accepts: its mjMINVAL
/// (1e-15) is far below the smallest mass and radius (a 10 mg link of radius
/// 0.1 mm still has inertia 4e-14 kg m^2), and its accelerations stay finite.
constexpr double kMinPartMass_kg = 1e-5;
constexpr double kMaxPartMass_kg = 1e3;
constexpr double kMinPartRadius_m = 1e-4;
constexpr double kMaxPartRadius_m = 1.0;
constexpr int kMaxNoslipIterations = 100;

/// MuJoCo's friction cone. Its default, the pyramid, approximates the
/// circle |f_t| <= mu f_n by a square in the floor's fixed axes: along a
/// diagonal a foot holds 1/sqrt(2) of the friction it holds along an axis,
/// so the slip depends on which way the body faces in the world (a body that
/// yaws on a long walk slips more and more: docs/commands/physics.md,
/// "The friction cone"). The elliptic cone is the isotropic circle.
enum class FrictionCone { kPyramidal, kElliptic };
inline constexpr std::array<fields::EnumName<FrictionCone>, 2> kFrictionConeNames{{
    {FrictionCone::kPyramidal, "pyramidal"}, {FrictionCone::kElliptic, "elliptic"}}};
constexpr const auto& enumNames(FrictionCone) { return kFrictionConeNames; }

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
  /// loaded stance foot creep (docs/commands/physics.md).
  int noslip_iterations = 3;
  FrictionCone friction_cone = FrictionCone::kPyramidal;
  double floor_size_m = 20.0;     // half extent of the floor plane [m]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = PhysicsParams;
    a(field("link_masses", &P::link_mass_kg).unit("kg").in(kMinPartMass_kg, kMaxPartMass_kg)
          .noun("a mass").optional().doc("links 1..3 (motors inside)"));
    a(field("link_radius", &P::link_radius_m).unit("m").in(kMinPartRadius_m, kMaxPartRadius_m)
          .noun("a radius").optional().doc("capsule radius of every link, <= foot_radius"));
    a(field("foot_radius", &P::foot_radius_m).unit("m").in(kMinPartRadius_m, kMaxPartRadius_m)
          .noun("a radius").optional().doc("foot sphere"));
    a(field("foot_mass", &P::foot_mass_kg).unit("kg").in(kMinPartMass_kg, kMaxPartMass_kg)
          .noun("a mass").optional().doc("foot sphere"));
    a(field("friction", &P::friction).interval(0.0, 10.0, true, false).noun("a coefficient")
          .optional().doc("sliding friction of the feet on the floor"));
    a(field("kp", &P::kp_N_m_rad).unit("N m/rad").interval(0.0, 1e6, true, false).noun("a gain")
          .optional().doc("position gain of each joint servo"));
    a(field("kv", &P::kv_N_m_s_rad).unit("N m s/rad").interval(0.0, 1e5, true, false)
          .noun("a gain").optional().doc("velocity gain of each joint servo"));
    a(field("armature", &P::armature_kg_m2).unit("kg m^2").interval(0.0, 10.0, true, false)
          .noun("an inertia").optional().doc("reflected rotor inertia of each joint"));
    a(field("timestep", &P::timestep_s).unit("s").in(1e-5, 0.01).noun("a MuJoCo step")
          .optional().doc("MuJoCo's step"));
    a(field("noslip_iterations", &P::noslip_iterations).in(0, kMaxNoslipIterations).optional()
          .doc("MuJoCo's noslip solver passes (a loaded stance foot creeps without them)"));
    a(field("friction_cone", &P::friction_cone).optional()
          .doc("MuJoCo's friction cone: pyramidal (its default, weaker along the floor's diagonals) or elliptic (the same in every direction)"));
    a(field("floor_size", &P::floor_size_m).unit("m").in(1.0, kMaxCoordinate_m).noun("a size")
          .optional().doc("half extent of the floor plane: a walk beyond it falls off"));
  }
};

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
/// geom "floor", of half extent robot.physics.floor_size_m.
std::string mjcfModel(const PhysicsRobot& robot);

/// The rigid-body robot of a walking robot: its hips (R_BH = hipRotation,
/// mounting included), legs and body; `physics` adds what the walk does not
/// need. Throws ParamError for an invalid result.
PhysicsRobot physicsRobot(const RobotParams& robot, const PhysicsParams& physics);

/// Body origin height above the floor at which the lowest foot sphere at the
/// joint readings `q` (one per leg) just touches it [m].
double standingBodyHeight(const PhysicsRobot& robot, const std::vector<Eigen::Vector3d>& q_rad);

/// Foot centre of a leg in B at joint readings q.
Eigen::Vector3d footInBody(const PhysicsLeg& leg, const Eigen::Vector3d& q_rad);

/// Total mass: body, links and feet [kg].
double totalMass(const PhysicsRobot& robot);

}  // namespace quadtrack::physics
