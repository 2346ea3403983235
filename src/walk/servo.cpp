#include "quadtrack/walk/servo.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/stop.hpp"
#include "quadtrack/leg/step_reach.hpp"
#include "quadtrack/walk/walk.hpp"
#include "src/walk/check_times.hpp"

namespace quadtrack {

namespace {

// Four significant digits: a message to read.
std::string brief(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

void raise(ServoPeak& peak, double value, double limit, double t, int leg, int joint) {
  const double ratio = value / limit;
  if (ratio > peak.ratio) peak = ServoPeak{value, ratio, t, leg, joint};
}

}  // namespace

std::vector<double> stanceForces(const std::vector<Eigen::Vector2d>& feet, const Eigen::Vector2d& com,
                                 double weight_N) {
  const std::size_t n = feet.size();
  if (n != 3 && n != 4) throw std::invalid_argument("stanceForces: 3 or 4 feet expected");
  // Rows: sum f = W; sum f (x - cx) = 0; sum f (y - cy) = 0.
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 4> A(3, static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index c = static_cast<Eigen::Index>(i);
    A(0, c) = 1.0;
    A(1, c) = feet[i].x() - com.x();
    A(2, c) = feet[i].y() - com.y();
  }
  const Eigen::Vector3d b(weight_N, 0.0, 0.0);
  const Eigen::Matrix3d AAt = A * A.transpose();
  const Eigen::Vector3d y = AAt.ldlt().solve(b);
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1> f = A.transpose() * y;
  return std::vector<double>(f.data(), f.data() + n);
}

ServoDemand servoDemand(const RobotDescription& d, const GaitSchedule& s, double interval_s) {
  const std::vector<double> times = checkTimes(s, interval_s);
  const ServoParams& servo = d.robot.servos;
  const double weight_N = d.robot.body.mass_kg * kGravity_m_s2;
  ServoDemand demand;
  std::vector<Eigen::Vector2d> stance;
  std::vector<int> stance_legs;
  for (double t : times) {
    throwIfStopRequested();
    const GaitState g = evaluate(s, t);
    std::array<Eigen::Vector3d, kWalkLegs> q{};
    stance.clear();
    stance_legs.clear();
    for (int i = 0; i < kWalkLegs; ++i) {
      const RobotLeg& leg = d.robot.legs[i];
      const Eigen::Matrix3d R_HB = hipRotation(leg).transpose();
      const Eigen::Vector3d p_H = R_HB * (g.feet[i].p_W - g.p_WB - leg.p_BH_m);
      const Eigen::Vector3d v_H = R_HB * (g.feet[i].v_W - g.v_WB);
      const std::optional<Eigen::Vector3d> qi = homeBranchIk(leg.leg, p_H);
      if (!qi)
        throw ParamError(kGaitSection, "foot targets within reach (checkReach before servoDemand)",
                         leg.name + " out of reach at t = " + formatNumber(t) + " s");
      q[i] = *qi;
      const Eigen::Vector3d qdot = legKinematics(leg.leg, q[i]).J_HF_q.inverse() * v_H;
      for (int k = 0; k < 3; ++k) raise(demand.speed, std::abs(qdot(k)), servo.max_speed_rad_s(k), t, i, k);
      if (g.feet[i].stance) {
        stance.push_back(g.feet[i].p_W.head<2>());
        stance_legs.push_back(i);
      }
    }
    if (stance.size() >= 3) {
      const std::vector<double> f = stanceForces(stance, g.com_W.head<2>(), weight_N);
      for (std::size_t j = 0; j < f.size(); ++j) {
        const int i = stance_legs[j];
        const RobotLeg& leg = d.robot.legs[i];
        // The floor pushes the foot up with f: the joints hold it with J^T of that force.
        const Eigen::Vector3d f_H = hipRotation(leg).transpose() * Eigen::Vector3d(0.0, 0.0, f[j]);
        const Eigen::Vector3d tau = legKinematics(leg.leg, q[i]).J_HF_q.transpose() * f_H;
        for (int k = 0; k < 3; ++k) raise(demand.torque, std::abs(tau(k)), servo.max_torque_N_m(k), t, i, k);
      }
    }
    ++demand.samples;
  }
  demand.min_cycle_time_s = d.gait.cycle_time_s * demand.speed.ratio;
  return demand;
}

std::optional<ServoViolation> checkServos(const RobotDescription& d, const ServoDemand& demand) {
  const auto where = [&](const ServoPeak& p, const char* unit) {
    return brief(p.value) + " " + unit + " at joint " + std::to_string(p.joint + 1) + " of " +
           d.robot.legs[static_cast<std::size_t>(p.leg)].name + ", t = " + brief(p.t_s) + " s";
  };
  if (demand.speed.ratio > 1.0)
    return ServoViolation{"gait.cycle_time",
                          "a cycle time >= " + brief(std::ceil(demand.min_cycle_time_s * 1e3) / 1e3) +
                              " s (the planned joint speed within servos.max_speed " +
                              brief(d.robot.servos.max_speed_rad_s(demand.speed.joint)) + " rad/s)",
                          brief(d.gait.cycle_time_s) + " s: " + where(demand.speed, "rad/s")};
  if (demand.torque.ratio > 1.0)
    return ServoViolation{"servos.max_torque",
                          "servos that hold the robot standing on three feet (the quasi-static load " +
                              where(demand.torque, "N m") + ")",
                          brief(d.robot.servos.max_torque_N_m(demand.torque.joint)) + " N m"};
  return std::nullopt;
}

ControllerParams walkController(const RobotDescription& d) {
  ControllerParams c = d.controller;
  c.max_joint_speed_rad_s = d.robot.servos.max_speed_rad_s.minCoeff();
  return c;
}

}  // namespace quadtrack
