#pragma once
// A robot: legs mounted at hips on a body. Frame B: the body, x forward, y
// left, z up, metres. Each leg's hip frame H is the DH frame 0 of its leg
// (leg.hpp, eq. 9), with its origin at p_BH and its orientation
//   R_BH = Rz(yaw) * M,  M = I (mounting z_up) or Rx(pi) (mounting z_down).
// z_down mounts the DH frame upside down (y and z flipped), which is how the
// paper's leg stands: eq. (9) at Table III's home puts the foot 5.8 cm *above*
// the DH origin, so a robot standing on its feet carries its legs with the DH
// z axis pointing at the floor.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/leg/leg.hpp"

namespace quadtrack {

enum class HipMounting { kZUp, kZDown };
inline constexpr std::array<fields::EnumName<HipMounting>, 2> kHipMountingNames{{
    {HipMounting::kZUp, "z_up"}, {HipMounting::kZDown, "z_down"}}};
constexpr const auto& enumNames(HipMounting) { return kHipMountingNames; }
const char* mountingName(HipMounting mounting);  // "z_up", "z_down"

/// The most hips a robot file may hold: more legs than any walking machine
/// has, and reach, stance and the MJCF cost time linear (stance: quadratic) in
/// their number (20 000 hips ran past two minutes).
constexpr double kMaxHips = 64;
/// A hip lies within this of the body origin, along each axis [m].
constexpr double kMaxHipOffset_m = 10.0;
/// Body mass bounds [kg]: MuJoCo refuses masses and inertias below its mjMINVAL
/// (1e-15); 1 g with the smallest body (1 mm) still has inertia 1e-10 kg m^2,
/// and above 10 t the servos' torques cannot lift it at all (MuJoCo's
/// accelerations overflow: "Nan, Inf or huge value in QACC").
constexpr double kMinBodyMass_kg = 1e-3;
constexpr double kMaxBodyMass_kg = 1e4;
/// Body box extents [m]: 1 mm to 100 m.
constexpr double kMinBodySize_m = 1e-3;
constexpr double kMaxBodySize_m = 100.0;

struct RobotLeg {
  std::string name;                                  // unique, e.g. "front_left"
  Eigen::Vector3d p_BH_m = Eigen::Vector3d::Zero();  // hip origin in the body frame [m]
  double yaw_rad = 0.0;                              // hip frame turned about body z [rad]
  LegParams leg;
  HipMounting mounting = HipMounting::kZUp;          // see the top of this file

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using H = RobotLeg;
    a(field("name", &H::name).doc("unique among the hips, e.g. front_left"));
    a(field("position", &H::p_BH_m).unit("m").in(-kMaxHipOffset_m, kMaxHipOffset_m)
          .noun("a coordinate").doc("hip origin in the body frame"));
    a(field("yaw", &H::yaw_rad).unit("rad").doc("hip frame turned about the body's z"));
    a(field("mounting", &H::mounting).optional()
          .doc("z_down: the DH frame 0 turned by pi about its x axis"));
    a(field(kLegSection, &H::leg).optional()
          .doc("this hip's own leg (else the top-level leg, shared)"));
  }
};

/// What the body is, for stance, stability and drawings (and the physics).
struct BodyParams {
  double mass_kg = 1.5;                                 // [kg]
  Eigen::Vector3d com_B_m = Eigen::Vector3d::Zero();    // centre of mass in B [m]
  Eigen::Vector3d size_m = Eigen::Vector3d(0.26, 0.26, 0.04);  // box x, y, z extents [m]
  /// Height of the hips above the floor when standing at home [m]. Not
  /// stated: the home defines it; when stated it must agree with the home.
  std::optional<double> standing_height_m;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using B = BodyParams;
    a(field("mass", &B::mass_kg).unit("kg").in(kMinBodyMass_kg, kMaxBodyMass_kg).noun("a mass")
          .doc("the body's mass (legs' masses are the physics section's)"));
    a(field("com", &B::com_B_m).unit("m").in(-kMaxHipOffset_m, kMaxHipOffset_m)
          .noun("a coordinate").doc("centre of mass in the body frame"));
    a(field("size", &B::size_m).unit("m").in(kMinBodySize_m, kMaxBodySize_m).noun("a size")
          .doc("box x, y, z extents"));
    a(field("standing_height", &B::standing_height_m).unit("m")
          .interval(0.0, kMaxHipOffset_m, true, false).noun("a height").optional()
          .doc("hips above the floor at home, checked against the home (default: the home's)"));
  }
};

/// Each joint's servo, the same three (joints 1..3) in every leg: the robot
/// file's `servos` section. Defaults: a standard-size hobby servo (TowerPro
/// MG996R at 4.8 V: 0.17 s/60 deg no-load, stall torque 9.4 kgf cm;
/// docs/commands/walk.md#servos). The walk plans within them, the tracking
/// controller's rate limit is max_speed and MuJoCo's actuators are limited by both.
constexpr double kHobbyServoSpeed_rad_s = (M_PI / 3.0) / 0.17;  // 6.16 rad/s
constexpr double kHobbyServoTorque_N_m = 9.4 * 9.80665e-2;     // 0.922 N m
/// Servo bounds: beyond any hobby or industrial joint drive.
constexpr double kMaxServoSpeed_rad_s = 1e3;
constexpr double kMaxServoTorque_N_m = 1e4;
struct ServoParams {
  Eigen::Vector3d max_speed_rad_s = Eigen::Vector3d::Constant(kHobbyServoSpeed_rad_s);
  Eigen::Vector3d max_torque_N_m = Eigen::Vector3d::Constant(kHobbyServoTorque_N_m);

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using V = ServoParams;
    a(field("max_speed", &V::max_speed_rad_s).unit("rad/s")
          .interval(0.0, kMaxServoSpeed_rad_s, true, false).noun("a speed").broadcast().optional()
          .doc("no-load speed, a number for all three joints or one per joint"));
    a(field("max_torque", &V::max_torque_N_m).unit("N m")
          .interval(0.0, kMaxServoTorque_N_m, true, false).noun("a torque").broadcast().optional()
          .doc("stall torque, a number for all three joints or one per joint"));
  }
};

struct RobotParams {
  std::vector<RobotLeg> legs;
  BodyParams body;
  ServoParams servos;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using R = RobotParams;
    a(field("hips", &R::legs).in(1, kMaxHips).noun("a hip count")
          .doc("the legs, each at its hip"));
    a(field("body", &R::body).optional().doc("the body (walk: required)"));
    a(field("servos", &R::servos).optional()
          .doc("each joint's servo, joints 1..3 of every leg (docs/commands/walk.md#servos); "
               "defaults: a standard-size hobby servo (TowerPro MG996R at 4.8 V)"));
  }
};

/// Throws ParamError (keys "hips", "hips[i].name", "hips[i].position",
/// "hips[i].yaw", "body.mass", "body.com", "body.size", "body.standing_height",
/// "servos.max_speed[k]", "servos.max_torque[k]",
/// and the leg's own keys "leg.a[0]", ...) for no legs, an empty or repeated
/// name, non-finite numbers, a non-positive mass or size, or an invalid leg.
/// Standing geometry (feet below the hips, on one plane) is checked by
/// validateStance, which only a walking robot needs.
void validate(const RobotParams& robot);

/// One leg at the body origin with yaw 0 (the hip frame is the body frame).
RobotParams singleLegRobot(const LegParams& leg, const std::string& name = "leg");

/// R_BH of the top of this file.
Eigen::Matrix3d hipRotation(const RobotLeg& leg);

/// A crab-step direction beta (from +y towards +x, eq. 11) of the body, in a
/// hip frame: the same horizontal displacement seen from H. beta + yaw for
/// z_up; pi - (beta + yaw) for z_down (its y axis is flipped).
double hipDirection(const RobotLeg& leg, double beta_B_rad);

/// A point of a leg's hip frame in the body frame, and back.
Eigen::Vector3d hipToBody(const RobotLeg& leg, const Eigen::Vector3d& p_H);
Eigen::Vector3d bodyToHip(const RobotLeg& leg, const Eigen::Vector3d& p_B);

/// Foot of leg i at its home joint readings, in the body frame [m].
Eigen::Vector3d homeFootInBody(const RobotLeg& leg);

/// Throws ParamError unless the robot can stand at home: every home foot at
/// least kMinFootDepth_m below its hip ("hips[i].mounting"/"leg.home"), all
/// home feet on one horizontal plane within kFloorTolerance_m, no two hips
/// or feet closer than kMinSeparation_m ("hips[i].position"), and, when
/// stated, body.standing_height equal to the hips' height above that plane
/// within kFloorTolerance_m.
void validateStance(const RobotParams& robot);
constexpr double kMinFootDepth_m = 1e-3;
constexpr double kFloorTolerance_m = 1e-6;
constexpr double kMinSeparation_m = 1e-3;

/// Height of the body origin above the floor when every foot stands at home
/// (the floor is the plane of the home feet) [m].
double standingBodyHeight(const RobotParams& robot);

}  // namespace quadtrack
