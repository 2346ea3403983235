#pragma once
// The paper's leg (Tables II/III) at four hips of a 0.2 m square, each hip
// frame turned by its yaw and rolled by pi about its x axis so that the feet
// stand below the hips (eq. (9) at home puts the foot 5.8 cm above the hip).

#include <Eigen/Geometry>
#include <string>

#include "quadtrack/physics/model.hpp"

namespace quadtrack::test {

inline physics::PhysicsRobot paperPhysicsRobot() {
  physics::PhysicsRobot robot;
  const char* names[4] = {"front_left", "front_right", "rear_left", "rear_right"};
  const double x[4] = {0.1, 0.1, -0.1, -0.1}, y[4] = {0.1, -0.1, 0.1, -0.1};
  const double yaw[4] = {M_PI / 4, -M_PI / 4, 3 * M_PI / 4, -3 * M_PI / 4};
  for (int i = 0; i < 4; ++i) {
    physics::PhysicsLeg leg;
    leg.name = names[i];
    leg.p_BH_m = Eigen::Vector3d(x[i], y[i], 0.0);
    leg.R_BH = (Eigen::AngleAxisd(yaw[i], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).matrix();
    robot.legs.push_back(leg);
  }
  robot.body.standing_height_m = physics::standingBodyHeight(
      robot, std::vector<Eigen::Vector3d>(4, robot.legs[0].leg.home_rad)) - robot.physics.foot_radius_m;
  return robot;
}

}  // namespace quadtrack::test

#include <algorithm>
#include <stdexcept>

#include "quadtrack/physics/walk_replay.hpp"

namespace quadtrack::test {

/// A plain wave gait straight along the body's +x axis (the test's own walk,
/// independent of the walk component), sampled at dt: the cycle has four
/// slots, one per leg in the order rear_left, front_left, rear_right,
/// front_right; in each the body first sways sideways (all four feet down,
/// kShift of the slot) away from the leg about to lift, then that leg swings
/// on a sine arch while the body keeps moving at constant speed. Stance feet
/// stay fixed in W, joints come from the leg's IK, and each foot lands where
/// it is at home at the middle of its stance. Duty factor 1 - 0.25 (1 - kShift).
inline physics::JointPlan straightWaveGait(const physics::PhysicsRobot& robot, double distance_m,
                                           double cycle_s = 4.0, double stride_m = 0.03,
                                           double swing_height_m = 0.02, double sway_m = 0.025,
                                           double dt_s = 1e-3) {
  constexpr double kShift = 0.4;
  const std::size_t legs = robot.legs.size();
  const double v = stride_m / cycle_s;
  const double slot = 0.25 * cycle_s;
  const double swing = (1 - kShift) * slot;
  const int cycles = static_cast<int>(std::ceil(distance_m / stride_m)) + 1;
  const double duration = cycles * cycle_s;
  const int order[4] = {2, 0, 3, 1};  // rear_left, front_left, rear_right, front_right
  const double side[4] = {-1, -1, +1, +1};  // body sway during each slot's swing
  std::vector<double> lift_in_cycle(legs);
  for (int k = 0; k < 4; ++k) lift_in_cycle[static_cast<std::size_t>(order[k])] = k * slot + kShift * slot;
  auto smooth = [](double s) { s = std::clamp(s, 0.0, 1.0); return s * s * (3 - 2 * s); };
  auto body_x = [&](double t) { return std::min(v * t, distance_m); };
  auto body_y = [&](double t) {
    const int k = static_cast<int>(std::floor(t / slot));
    const double here = sway_m * side[k % 4], before = k == 0 ? 0.0 : sway_m * side[(k + 3) % 4];
    return before + (here - before) * smooth((t - k * slot) / (kShift * slot));
  };
  std::vector<Eigen::Vector3d> home_B(legs);
  for (std::size_t i = 0; i < legs; ++i) home_B[i] = physics::footInBody(robot.legs[i], robot.legs[i].leg.home_rad);
  const double z0 = physics::standingBodyHeight(robot, std::vector<Eigen::Vector3d>(legs, robot.legs[0].leg.home_rad));

  auto foot_W = [&](std::size_t i, double t) -> Eigen::Vector3d {
    const Eigen::Vector3d home_W = home_B[i] + Eigen::Vector3d(0, 0, z0);
    auto landing = [&](double t_td) {  // home under the body's path at mid-stance
      return Eigen::Vector3d(home_W + Eigen::Vector3d(body_x(t_td + 0.5 * (cycle_s - swing)), 0, 0));
    };
    Eigen::Vector3d lift = home_W;
    double t_lift = lift_in_cycle[i];
    while (t_lift + swing <= t) {
      lift = landing(t_lift + swing);
      t_lift += cycle_s;
    }
    if (t < t_lift) return lift;
    const Eigen::Vector3d to = landing(t_lift + swing);
    const double s = (t - t_lift) / swing;
    Eigen::Vector3d at = lift + smooth(s) * (to - lift);
    at.z() += swing_height_m * std::sin(M_PI * s) * std::sin(M_PI * s);
    return at;
  };
  physics::JointPlan plan;
  plan.dt_s = dt_s;
  const std::size_t n = static_cast<std::size_t>(std::ceil(duration / dt_s)) + 1;
  std::vector<Eigen::Vector3d> q(legs);
  for (std::size_t i = 0; i < legs; ++i) q[i] = robot.legs[i].leg.home_rad;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    const Eigen::Vector3d p_WB(body_x(t), body_y(std::min(t, duration - 1e-9)), z0);
    std::vector<Eigen::Vector3d> qk(legs);
    std::vector<bool> stance(legs);
    for (std::size_t i = 0; i < legs; ++i) {
      const physics::PhysicsLeg& leg = robot.legs[i];
      const Eigen::Vector3d p_H = leg.R_BH.transpose() * (foot_W(i, t) - p_WB - leg.p_BH_m);
      const std::vector<IkSolution> ik = inverseKinematics(leg.leg, p_H, &q[i]);
      if (ik.empty() || !ik.front().within_limits) throw std::runtime_error("test gait: foot out of reach");
      qk[i] = ik.front().q_rad;
      const double in_cycle = std::fmod(t, cycle_s) - lift_in_cycle[i];
      stance[i] = !(in_cycle >= 0 && in_cycle < swing);
    }
    std::vector<Eigen::Vector3d> qdot(legs, Eigen::Vector3d::Zero());
    if (k > 0)
      for (std::size_t i = 0; i < legs; ++i) qdot[i] = (qk[i] - q[i]) / dt_s;
    q = qk;
    plan.q_rad.push_back(qk);
    plan.qdot_rad_s.push_back(qdot);
    plan.com_W_m.push_back(p_WB + robot.body.com_B_m);
    plan.stance.push_back(stance);
  }
  return plan;
}

}  // namespace quadtrack::test
