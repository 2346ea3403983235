#include "quadtrack/physics/model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/text.hpp"
#include "quadtrack/io/config.hpp"

namespace quadtrack::physics {
namespace {

std::string num(double value) { return formatSignificant(value, 12); }

std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string quat(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

Eigen::Matrix3d rotZ(double angle) { return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).matrix(); }
Eigen::Matrix3d rotX(double angle) { return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).matrix(); }

// The DH frames of section III as MuJoCo bodies: link i's frame is DH frame
// i-1 turned by theta_offset_i, its hinge the frame's z axis, so that qpos is
// the joint reading and theta = q + offset (leg.hpp).
struct LinkFrame {
  Eigen::Vector3d pos;
  Eigen::Matrix3d R;
};

std::vector<LinkFrame> linkFrames(const PhysicsLeg& leg) {
  const Eigen::Vector3d& a = leg.leg.a_m;
  const Eigen::Vector3d& off = leg.leg.theta_offset_rad;
  return {{leg.p_BH_m, leg.R_BH * rotZ(off(0))},
          {Eigen::Vector3d(a(0), 0, 0), rotX(-M_PI / 2) * rotZ(off(1))},
          {Eigen::Vector3d(a(1), 0, 0), rotZ(off(2))}};
}

}  // namespace

void validate(const PhysicsParams& p) {
  using P = PhysicsParams;
  fields::validate(p, io::kPhysicsSection);
  if (p.link_radius_m > p.foot_radius_m)
    throw ParamError(fields::join(io::kPhysicsSection, fields::keyOf(&P::link_radius_m)),
                     "a link radius <= " +
                         fields::join(io::kPhysicsSection, fields::keyOf(&P::foot_radius_m)) +
                         " = " + formatNumber(p.foot_radius_m) +
                         " m (a thicker link would touch the floor before its foot)",
                     formatNumber(p.link_radius_m) + " m");
}

void validate(const PhysicsRobot& robot) {
  // The body and servos as the robot file describes them (leg/robot.hpp), so
  // that their ranges (MuJoCo's among them) are the file's.
  BodyParams body;
  body.mass_kg = robot.body.mass_kg;
  body.com_B_m = robot.body.com_B_m;
  body.size_m = robot.body.size_m;
  body.standing_height_m = robot.body.standing_height_m;
  fields::validate(body, fields::keyOf(&RobotParams::body));
  fields::validate(robot.servos, fields::keyOf(&RobotParams::servos));
  const fields::Path hips(fields::keyOf(&RobotParams::legs));
  if (robot.legs.empty() || robot.legs.size() > kMaxHips)
    throw ParamError(hips.str(), "1 to " + formatNumber(kMaxHips) + " hips",
                     std::to_string(robot.legs.size()));
  std::set<std::string> names;
  for (std::size_t i = 0; i < robot.legs.size(); ++i) {
    const PhysicsLeg& leg = robot.legs[i];
    const fields::Path hip(hips, i);
    if (leg.name.empty() || !names.insert(leg.name).second)
      throw ParamError(fields::Path(hip, fields::keyOf(&RobotLeg::name)).str(),
                       "a unique non-empty name", "'" + leg.name + "'");
    // MJCF is XML 1.0, which cannot hold a control character even escaped
    // (docs/formats.md#names); markup characters are escaped (mjcfModel).
    if (const auto bad = io::controlCharacterOffset(leg.name))
      throw ParamError(fields::Path(hip, fields::keyOf(&RobotLeg::name)).str(),
                       "a name without control characters", io::byteAt(leg.name, *bad));
    if (!(leg.R_BH.transpose() * leg.R_BH).isIdentity(1e-9) || leg.R_BH.determinant() < 0)
      throw ParamError(fields::Path(hip, fields::keyOf(&RobotLeg::mounting)).str(), "a rotation",
                       "a matrix that is not one");
    validate(leg.leg);
  }
  validate(robot.physics);
}

Eigen::Vector3d boxInertia(double m, const Eigen::Vector3d& s) {
  return m / 12.0 * Eigen::Vector3d(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
                                    s.x() * s.x() + s.y() * s.y());
}

Eigen::Vector3d footInBody(const PhysicsLeg& leg, const Eigen::Vector3d& q_rad) {
  return leg.p_BH_m + leg.R_BH * footPosition(leg.leg, q_rad);
}

double standingBodyHeight(const PhysicsRobot& robot, const std::vector<Eigen::Vector3d>& q_rad) {
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < robot.legs.size(); ++i)
    lowest = std::min(lowest, footInBody(robot.legs[i], q_rad.at(i)).z());
  return robot.physics.foot_radius_m - lowest;
}

double totalMass(const PhysicsRobot& robot) {
  const PhysicsParams& p = robot.physics;
  return robot.body.mass_kg + static_cast<double>(robot.legs.size()) * (p.link_mass_kg.sum() + p.foot_mass_kg);
}

PhysicsRobot physicsRobot(const RobotParams& robot, const PhysicsParams& physics) {
  PhysicsRobot out;
  out.physics = physics;
  out.body.mass_kg = robot.body.mass_kg;
  out.body.com_B_m = robot.body.com_B_m;
  out.body.size_m = robot.body.size_m;
  out.servos = robot.servos;
  for (const RobotLeg& leg : robot.legs)
    out.legs.push_back(PhysicsLeg{leg.name, leg.p_BH_m, hipRotation(leg), leg.leg});
  out.body.standing_height_m = quadtrack::standingBodyHeight(robot);
  validate(out);
  return out;
}

std::string mjcfModel(const PhysicsRobot& robot) {
  const double floor_size_m = robot.physics.floor_size_m;
  validate(robot);
  const PhysicsParams& p = robot.physics;
  const PhysicsBody& body = robot.body;
  std::ostringstream x;
  x << "<mujoco model=\"quadtrack\">\n"
    << "  <!-- Generated by quadtrack from the robot file (quadtrack export mjcf). -->\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"auto\"/>\n"
    << "  <option timestep=\"" << num(p.timestep_s) << "\" gravity=\"0 0 -9.81\" noslip_iterations=\""
    << p.noslip_iterations << "\""
    << (p.friction_cone == FrictionCone::kElliptic ? " cone=\"elliptic\"" : "") << "/>\n"
    << "  <visual><global offwidth=\"1280\" offheight=\"960\"/></visual>\n"
    << "  <default>\n"
    << "    <joint armature=\"" << num(p.armature_kg_m2) << "\" limited=\"true\"/>\n"
    << "    <geom contype=\"2\" conaffinity=\"1\" condim=\"3\" friction=\"" << num(p.friction)
    << " 0.005 0.0001\"/>\n"
    << "  </default>\n"
    << "  <asset>\n"
    << "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" width=\"256\" height=\"256\""
       " rgb1=\".85 .85 .85\" rgb2=\".75 .75 .75\"/>\n"
    << "    <material name=\"grid\" texture=\"grid\" texrepeat=\"" << num(floor_size_m) << " "
    << num(floor_size_m) << "\"/>\n"
    << "  </asset>\n"
    << "  <worldbody>\n"
    << "    <light directional=\"true\" pos=\"0 0 5\" dir=\"0 0 -1\"/>\n"
    << "    <geom name=\"floor\" type=\"plane\" size=\"" << num(floor_size_m) << " "
    << num(floor_size_m) << " 0.1\" material=\"grid\" contype=\"1\" conaffinity=\"1\"/>\n"
    << "    <body name=\"torso\" pos=\"0 0 " << num(body.standing_height_m + p.foot_radius_m) << "\">\n"
    << "      <freejoint name=\"root\"/>\n"
    << "      <inertial pos=\"" << vec(body.com_B_m) << "\" mass=\"" << num(body.mass_kg)
    << "\" diaginertia=\"" << vec(boxInertia(body.mass_kg, body.size_m)) << "\"/>\n"
    << "      <geom name=\"torso\" type=\"box\" size=\"" << vec(body.size_m / 2) << "\" mass=\"0\""
       " rgba=\".2 .4 .8 1\"/>\n";
  const double r = p.link_radius_m;
  for (const PhysicsLeg& leg : robot.legs) {
    const std::vector<LinkFrame> frames = linkFrames(leg);
    std::string indent = "      ";
    for (int k = 0; k < 3; ++k) {
      const std::string link = io::xmlAttribute(leg.name + "_link" + std::to_string(k + 1));
      const std::string joint = io::xmlAttribute(leg.name + "_q" + std::to_string(k + 1));
      x << indent << "<body name=\"" << link << "\" pos=\"" << vec(frames[k].pos) << "\" quat=\""
        << quat(frames[k].R) << "\">\n"
        << indent << "  <joint name=\"" << joint << "\" type=\"hinge\" axis=\"0 0 1\" range=\""
        << num(leg.leg.q_min_rad(k)) << " " << num(leg.leg.q_max_rad(k)) << "\"/>\n"
        // The last link's capsule stops a foot radius short of the foot's centre,
        // so that under a loaded (soft, slightly sunk) foot it cannot touch the floor.
        << indent << "  <geom name=\"" << link << "\" type=\"capsule\" fromto=\"0 0 0 "
        << num(k == 2 ? leg.leg.a_m(k) - p.foot_radius_m : leg.leg.a_m(k)) << " 0 0\" size=\""
        << num(r) << "\" mass=\""
        << num(p.link_mass_kg(k)) << "\" rgba=\".9 .6 .2 1\"/>\n";
      if (k == 2)
        x << indent << "  <geom name=\"" << io::xmlAttribute(leg.name + "_foot") << "\" type=\"sphere\" pos=\""
          << num(leg.leg.a_m(2)) << " 0 0\" size=\"" << num(p.foot_radius_m) << "\" mass=\""
          << num(p.foot_mass_kg) << "\" rgba=\".1 .1 .1 1\"/>\n";
      indent += "  ";
    }
    for (int k = 2; k >= 0; --k) {
      indent.resize(indent.size() - 2);
      x << indent << "</body>\n";
    }
  }
  x << "    </body>\n"
    << "  </worldbody>\n"
    << "  <actuator>\n";
  // One servo per joint: tau = kp (q_cmd - q) + kv (qdot_cmd - qdot) as a
  // general actuator, ctrl = q_cmd + (kv/kp) qdot_cmd (Simulation::command),
  // gain kp, bias -kp q - kv qdot, so that forcerange limits the joint's whole
  // torque to the servo's max_torque (a position and a velocity actuator would
  // each be limited, their sum not).
  for (const PhysicsLeg& leg : robot.legs)
    for (int k = 0; k < 3; ++k) {
      const std::string joint = io::xmlAttribute(leg.name + "_q" + std::to_string(k + 1));
      const double tau = robot.servos.max_torque_N_m(k);
      x << "    <general name=\"" << joint << "_servo\" joint=\"" << joint
        << "\" gaintype=\"fixed\" gainprm=\"" << num(p.kp_N_m_rad) << "\" biastype=\"affine\" biasprm=\"0 "
        << num(-p.kp_N_m_rad) << " " << num(-p.kv_N_m_s_rad) << "\" forcelimited=\"true\" forcerange=\""
        << num(-tau) << " " << num(tau) << "\"/>\n";
    }
  x << "  </actuator>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace quadtrack::physics
