#include "quadtrack/physics/walk_replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "quadtrack/common/stop.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/walk/stability.hpp"

namespace quadtrack::physics {
namespace {

// Contact gaps shorter than this (a foot bouncing at touch-down) do not end a stay.
constexpr double kContactGap_s = 0.02;

}  // namespace

bool hasFallen(const PhysicsRobot& robot, double body_z_m, double roll_rad, double pitch_rad) {
  return body_z_m < 0.5 * robot.body.standing_height_m || std::abs(roll_rad) > kFallTilt_rad ||
         std::abs(pitch_rad) > kFallTilt_rad;
}

void validatePlan(const JointPlan& plan, std::size_t leg_count) {
  if (!(plan.dt_s > 0) || !std::isfinite(plan.dt_s))
    throw std::invalid_argument("joint plan: dt must be positive");
  const std::size_t n = plan.q_rad.size();
  if (n == 0) throw std::invalid_argument("joint plan: no samples");
  if (plan.qdot_rad_s.size() != n || plan.com_W_m.size() != n || plan.stance.size() != n)
    throw std::invalid_argument("joint plan: q, qdot, CoM and stance differ in length");
  for (std::size_t k = 0; k < n; ++k) {
    if (plan.q_rad[k].size() != leg_count || plan.qdot_rad_s[k].size() != leg_count ||
        plan.stance[k].size() != leg_count)
      throw std::invalid_argument("joint plan: sample " + std::to_string(k) + " has the wrong leg count");
    for (std::size_t i = 0; i < leg_count; ++i)
      if (!plan.q_rad[k][i].allFinite() || !plan.qdot_rad_s[k][i].allFinite())
        throw std::invalid_argument("joint plan: sample " + std::to_string(k) + " is not finite");
  }
}

JointSource planSource(const JointPlan& plan) {
  return [&plan](std::size_t k, JointCommand& command) {
    if (k >= plan.q_rad.size()) return false;
    command.q_rad = plan.q_rad[k];
    command.qdot_rad_s = plan.qdot_rad_s[k];
    command.com_W_m = plan.com_W_m[k];
    command.stance = plan.stance[k];
    return true;
  };
}

PhysicsWalkResult simulateWalk(const PhysicsRobot& robot, const JointPlan& plan,
                               const PhysicsWalkOptions& options) {
  validatePlan(plan, robot.legs.size());
  return simulateWalk(robot, planSource(plan), plan.dt_s, plan.start_xy_W_m, plan.yaw_rad, options);
}

WalkMonitor::WalkMonitor(const PhysicsRobot& robot, const PhysicsWalkOptions& options)
    : robot_(robot), options_(options) {
  const std::size_t legs = robot.legs.size();
  stance_since_.assign(legs, -1.0);  // plan time the gait put the leg in stance
  last_contact_.assign(legs, -1.0);  // time of the foot's last contact
  loss_s_.assign(legs, -1.0);
  first_loss_.assign(legs, -1.0);
  open_.assign(legs, -1);            // index in result_.contacts of the open stay
  touchdown_.assign(legs, Eigen::Vector2d::Zero());
  feet_.reserve(legs);
  result_.report.min_contact_margin_m = std::numeric_limits<double>::infinity();
  result_.report.min_stance_normal_force_N = std::numeric_limits<double>::infinity();
}

void WalkMonitor::observe(double t, const SimState& s, const JointCommand& cmd,
                          const std::vector<double>& qpos) {
  PhysicsReport& r = result_.report;
  const std::size_t legs = robot_.legs.size();
  const double step = t_first_ < 0 ? 0.0 : t - t_last_;  // this sample's share of time
  if (t_first_ < 0) t_first_ = t;
  t_last_ = t;
  const Eigen::Vector2d com_xy = s.com_robot_W_m.head<2>();
  feet_.clear();
  for (std::size_t i = 0; i < legs; ++i) {
    const Eigen::Vector2d foot = s.foot_W_m[i].head<2>();
    if (s.in_contact[i]) {
      feet_.push_back(foot);
      if (open_[i] < 0 || t - last_contact_[i] > kContactGap_s) {
        result_.contacts.push_back(FootContact{i, t, t, 0.0});
        open_[i] = static_cast<int>(result_.contacts.size() - 1);
        touchdown_[i] = foot;
      }
      FootContact& stay = result_.contacts[static_cast<std::size_t>(open_[i])];
      stay.t_end_s = t;
      stay.slip_m = std::max(stay.slip_m, (foot - touchdown_[i]).norm());
      last_contact_[i] = t;
    }
    bool lost = false;
    if (cmd.stance[i]) {
      if (stance_since_[i] < 0) stance_since_[i] = t;
      if (t - stance_since_[i] >= kLoadTransfer_s) {
        if (s.normal_force_N[i] < r.min_stance_normal_force_N) {
          r.min_stance_normal_force_N = s.normal_force_N[i];
          r.min_stance_normal_force_time_s = t;
          r.min_stance_normal_force_leg = static_cast<int>(i);
        }
        lost = !s.in_contact[i];
      }
    } else {
      // Lift-off: how long before it did this stance first lose its contact.
      if (first_loss_[i] >= 0)
        r.stance_contact_loss_lead_s = std::max(r.stance_contact_loss_lead_s, t - first_loss_[i]);
      stance_since_[i] = first_loss_[i] = -1.0;
    }
    if (lost) {
      if (loss_s_[i] < 0) loss_s_[i] = 0.0, ++r.stance_contact_losses;
      if (first_loss_[i] < 0) first_loss_[i] = t;
      loss_s_[i] += step;
      r.stance_contact_loss_time_s += step;
      r.longest_stance_contact_loss_s = std::max(r.longest_stance_contact_loss_s, loss_s_[i]);
    } else {
      loss_s_[i] = -1.0;
    }
  }
  const double margin = stabilityMargin(feet_, com_xy, false);
  if (margin < r.min_contact_margin_m) {
    r.min_contact_margin_m = margin;
    r.min_margin_time_s = t;
  }
  // A state without joint readings (a monitor fed by hand) has no servo measures.
  const bool joints = s.tau_N_m.size() == legs && s.qdot_rad_s.size() == legs;
  for (std::size_t i = 0; joints && i < legs; ++i)
    for (int k = 0; k < 3; ++k) {
      const double tau = std::abs(s.tau_N_m[i](k)), speed = std::abs(s.qdot_rad_s[i](k));
      if (tau > r.max_joint_torque_N_m) {
        r.max_joint_torque_N_m = tau;
        r.max_joint_torque_time_s = t;
        r.max_joint_torque_leg = static_cast<int>(i);
        r.max_joint_torque_joint = k;
      }
      if (speed > r.max_joint_speed_rad_s) {
        r.max_joint_speed_rad_s = speed;
        r.max_joint_speed_time_s = t;
        r.max_joint_speed_leg = static_cast<int>(i);
        r.max_joint_speed_joint = k;
      }
    }
  const double roll = s.roll_rad(), pitch = s.pitch_rad();
  r.max_roll_rad = std::max(r.max_roll_rad, std::abs(roll));
  r.max_pitch_rad = std::max(r.max_pitch_rad, std::abs(pitch));
  const double deviation = (s.com_body_W_m.head<2>() - cmd.com_W_m.head<2>()).norm();
  r.path_deviation_m = std::max(r.path_deviation_m, deviation);
  r.final_deviation_m = deviation;
  r.final_com_W_m = s.com_body_W_m;
  if (!r.fell && hasFallen(robot_, s.p_WB_m.z(), roll, pitch)) {
    r.fell = true;
    r.fell_time_s = t;
  }
  last_ = PhysicsSample{t, s.com_body_W_m, cmd.com_W_m, s.com_robot_W_m, roll, pitch, s.yaw_rad(),
                        s.foot_W_m, s.in_contact, s.normal_force_N, margin, qpos};
  if (t >= next_record_ - 1e-12) {
    result_.samples.push_back(last_);
    next_record_ = t + options_.record_dt_s;
  }
}

PhysicsWalkResult WalkMonitor::finish() {
  PhysicsReport& r = result_.report;
  r.simulated_time_s = t_first_ < 0 ? 0.0 : t_last_ - t_first_;
  if (!result_.samples.empty() && result_.samples.back().t_s < last_.t_s) result_.samples.push_back(last_);
  r.contacts = result_.contacts.size();
  double slip_sum = 0.0;
  for (const FootContact& stay : result_.contacts) {
    r.max_foot_slip_m = std::max(r.max_foot_slip_m, stay.slip_m);
    slip_sum += stay.slip_m;
  }
  r.mean_foot_slip_m =
      result_.contacts.empty() ? 0.0 : slip_sum / static_cast<double>(result_.contacts.size());
  if (!std::isfinite(r.min_stance_normal_force_N))
    r.min_stance_normal_force_N = std::numeric_limits<double>::quiet_NaN();
  // A loss in a stance the walk ended in (no lift-off after it): no lead.
  for (double first : first_loss_)
    if (first >= 0) r.stance_contact_loss_lead_s = std::numeric_limits<double>::infinity();
  return std::move(result_);
}

PhysicsWalkResult simulateWalk(const PhysicsRobot& robot, const JointSource& source, double dt_s,
                               const Eigen::Vector2d& start_xy_W_m, double yaw_rad,
                               const PhysicsWalkOptions& options) {
  if (!(dt_s > 0) || !std::isfinite(dt_s)) throw std::invalid_argument("physics walk: dt must be positive");
  Simulation sim(robot);
  const std::size_t legs = robot.legs.size();
  JointCommand cmd;
  if (!source(0, cmd)) throw std::invalid_argument("physics walk: no commands");
  auto check = [&](std::size_t k) {
    if (cmd.q_rad.size() != legs || cmd.qdot_rad_s.size() != legs || cmd.stance.size() != legs)
      throw std::invalid_argument("physics walk: sample " + std::to_string(k) + " has the wrong leg count");
  };
  check(0);
  sim.reset(start_xy_W_m, yaw_rad, cmd.q_rad);
  sim.advanceTo(options.settle_s);
  const double t0 = sim.time();
  WalkMonitor monitor(robot, options);
  for (std::size_t k = 0;; ++k) {
    throwIfStopRequested();  // docs/python.md: Ctrl-C within a control tick
    const double t = static_cast<double>(k) * dt_s;
    if (k > 0) {
      if (!source(k, cmd)) break;
      check(k);
      sim.advanceTo(t0 + t);
    }
    monitor.observe(t, sim.state(), cmd, sim.positions());
    sim.command(cmd.q_rad, cmd.qdot_rad_s);
  }
  return monitor.finish();
}

}  // namespace quadtrack::physics
