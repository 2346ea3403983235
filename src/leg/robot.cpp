#include "quadtrack/leg/robot.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

namespace {

std::string hipKey(std::size_t i) {
  const fields::Path hips(fields::keyOf(&RobotParams::legs));
  return fields::Path(hips, i).str();
}

std::string hipKey(std::size_t i, const char* key) { return hipKey(i) + "." + key; }

std::string formatPoint(const Eigen::Vector3d& p) {
  return "(" + formatNumber(p.x()) + ", " + formatNumber(p.y()) + ", " + formatNumber(p.z()) + ")";
}

}  // namespace

const char* mountingName(HipMounting mounting) { return fields::nameOf(mounting); }

void validate(const RobotParams& robot) {
  fields::validate(robot, "");
  std::set<std::string> names;
  for (std::size_t i = 0; i < robot.legs.size(); ++i) {
    const RobotLeg& leg = robot.legs[i];
    const char* name = fields::keyOf(&RobotLeg::name);
    if (leg.name.empty()) throw ParamError(hipKey(i, name), "a non-empty name", "''");
    if (!names.insert(leg.name).second)
      throw ParamError(hipKey(i, name), "a name used by no other hip", "'" + leg.name + "' again");
    validate(leg.leg);
  }
}

RobotParams singleLegRobot(const LegParams& leg, const std::string& name) {
  RobotParams robot;
  robot.legs.push_back(RobotLeg{name, Eigen::Vector3d::Zero(), 0.0, leg, HipMounting::kZUp});
  return robot;
}

Eigen::Matrix3d hipRotation(const RobotLeg& leg) {
  Eigen::Matrix3d R = Eigen::AngleAxisd(leg.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (leg.mounting == HipMounting::kZDown) R = R * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return R;
}

double hipDirection(const RobotLeg& leg, double beta_B_rad) {
  // d_B = [sin beta, cos beta]; Rz(yaw)^T d_B = [sin(beta + yaw), cos(beta + yaw)];
  // Rx(pi) flips its y: [sin b', -cos b'] = [sin(pi - b'), cos(pi - b')].
  const double b = beta_B_rad + leg.yaw_rad;
  return leg.mounting == HipMounting::kZDown ? M_PI - b : b;
}

Eigen::Vector3d hipToBody(const RobotLeg& leg, const Eigen::Vector3d& p_H) {
  return leg.p_BH_m + hipRotation(leg) * p_H;
}

Eigen::Vector3d bodyToHip(const RobotLeg& leg, const Eigen::Vector3d& p_B) {
  return hipRotation(leg).transpose() * (p_B - leg.p_BH_m);
}

Eigen::Vector3d homeFootInBody(const RobotLeg& leg) {
  return hipToBody(leg, footPosition(leg.leg, leg.leg.home_rad));
}

double standingBodyHeight(const RobotParams& robot) {
  double sum = 0.0;
  for (const RobotLeg& leg : robot.legs) sum += homeFootInBody(leg).z();
  return -sum / static_cast<double>(robot.legs.size());
}

void validateStance(const RobotParams& robot) {
  validate(robot);
  const std::size_t n = robot.legs.size();
  std::vector<Eigen::Vector3d> feet;
  for (std::size_t i = 0; i < n; ++i) {
    const RobotLeg& leg = robot.legs[i];
    const Eigen::Vector3d foot = homeFootInBody(leg);
    const double depth = leg.p_BH_m.z() - foot.z();
    if (depth < kMinFootDepth_m) {
      throw ParamError(hipKey(i, fields::keyOf(&RobotLeg::mounting)),
                       "a mounting and leg.home that put the foot below the hip (at least " +
                           formatNumber(kMinFootDepth_m) + " m)",
                       std::string(mountingName(leg.mounting)) + ": the home foot " +
                           formatNumber(std::abs(depth)) + " m " + (depth < 0 ? "above" : "below") +
                           " the hip" +
                           (leg.mounting == HipMounting::kZUp ? " (try mounting: z_down)" : ""));
    }
    feet.push_back(foot);
  }
  for (std::size_t i = 1; i < n; ++i) {
    if (std::abs(feet[i].z() - feet[0].z()) > kFloorTolerance_m) {
      throw ParamError(hipKey(i, fields::keyOf(&RobotLeg::p_BH_m)),
                       "home feet on one floor plane (within " + formatNumber(kFloorTolerance_m) +
                           " m; " + robot.legs[0].name + "'s foot at z = " +
                           formatNumber(feet[0].z()) + " m in B)",
                       robot.legs[i].name + "'s foot at z = " + formatNumber(feet[i].z()) + " m");
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const double hips = (robot.legs[i].p_BH_m - robot.legs[j].p_BH_m).norm();
      const double foot = (feet[i] - feet[j]).norm();
      if (hips < kMinSeparation_m || foot < kMinSeparation_m) {
        const bool hip_overlap = hips < kMinSeparation_m;
        throw ParamError(
            hipKey(i, fields::keyOf(&RobotLeg::p_BH_m)),
            std::string(hip_overlap ? "hips" : "home feet") + " at least " +
                formatNumber(kMinSeparation_m) + " m apart",
            robot.legs[i].name + " and " + robot.legs[j].name + (hip_overlap ? " hips" : " feet") +
                " at " + formatPoint(hip_overlap ? robot.legs[i].p_BH_m : feet[i]) + " and " +
                formatPoint(hip_overlap ? robot.legs[j].p_BH_m : feet[j]) + ", " +
                formatNumber(hip_overlap ? hips : foot) + " m apart");
      }
    }
  }
  if (robot.body.standing_height_m) {
    const double stated = *robot.body.standing_height_m;
    for (std::size_t i = 0; i < n; ++i) {
      const double height = robot.legs[i].p_BH_m.z() - feet[0].z();
      if (std::abs(height - stated) > kFloorTolerance_m) {
        throw ParamError(fields::join(fields::keyOf(&RobotParams::body),
                                      fields::keyOf(&BodyParams::standing_height_m)),
                         "the hips' height above the home feet (" + robot.legs[i].name + ": " +
                             formatNumber(height) + " m)",
                         formatNumber(stated) + " m");
      }
    }
  }
}

}  // namespace quadtrack
