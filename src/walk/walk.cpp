// The closed loop of the walk: Walker, checkReach, simulateWalk.

#include "quadtrack/walk/walk.hpp"

#include <algorithm>
#include <cmath>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/stop.hpp"
#include "quadtrack/leg/step_reach.hpp"
#include "quadtrack/walk/stability.hpp"
#include "src/walk/check_times.hpp"

namespace quadtrack {

namespace {

// A time that lies on the control grid up to round-off [s].
constexpr double kTimeEps_s = 1e-9;

// Foot target of one leg in its hip frame from the schedule's state (R_WB = I).
FootTarget hipTarget(const RobotLeg& leg, const Eigen::Matrix3d& R_HB, const GaitState& g, int i,
                     bool feed_forward) {
  const FootState& f = g.feet[i];
  FootTarget target;
  target.p_d_H = R_HB * (f.p_W - g.p_WB - leg.p_BH_m);
  if (feed_forward) target.pdot_d_H = R_HB * (f.v_W - g.v_WB);
  return target;
}

}  // namespace

const char* walkStatusName(WalkStatus status) {
  switch (status) {
    case WalkStatus::kCompleted:
      return "completed";
    case WalkStatus::kBeyondReach:
      return "beyond_reach";
    case WalkStatus::kBeyondServos:
      return "beyond_servos";
  }
  return "?";
}

Walker::Walker(const RobotDescription& description, const GaitSchedule& schedule,
               const WalkOptions& options)
    : description_(description), schedule_(schedule), options_(options) {
  validate(description_, options_.allow_unstable);
  description_.controller = walkController(description_);
  for (int i = 0; i < kWalkLegs; ++i) {
    q_[i] = standingJoints(description_, i);
    R_HB_[i] = hipRotation(description_.robot.legs[i]).transpose();
  }
  fillSample();
}

bool Walker::finished() const { return sample_.t_s >= schedule_.duration_s - kTimeEps_s; }

FootTarget Walker::footTarget(int leg, double t_s) const {
  // One foot and the body only: the controller asks several times per sample.
  const BodyState b = evaluateBody(schedule_, t_s);
  const FootState f = evaluateFoot(schedule_, leg, t_s);
  const RobotLeg& l = description_.robot.legs[leg];
  FootTarget target;
  target.p_d_H = R_HB_[leg] * (f.p_W - b.p_WB - l.p_BH_m);
  if (options_.feed_forward) target.pdot_d_H = R_HB_[leg] * (f.v_W - b.v_WB);
  return target;
}

Walker::Targets Walker::targets(double t_s) const {
  Targets t;
  t.gait = evaluate(schedule_, t_s);
  for (int i = 0; i < kWalkLegs; ++i)
    t.feet_H[i] = hipTarget(description_.robot.legs[i], R_HB_[i], t.gait, i, options_.feed_forward);
  return t;
}

ControlCommand Walker::command(int leg, double t_s, const Eigen::Vector3d& q_rad) const {
  const LegParams& params = description_.robot.legs[leg].leg;
  const LegKinematics k = legKinematics(params, q_rad);
  const FootTarget target = footTarget(leg, t_s);
  return controlLaw(description_.controller, k.J_HF_q, k.sigmaMin(), target.p_d_H - k.p_HF,
                    target.pdot_d_H);
}

void Walker::step() {
  if (finished()) return;
  const double t = sample_.t_s;
  const double dt = description_.controller.dt_s;
  ++step_index_;
  // The grid point k dt (not accumulated), the last one at the end.
  const double t_next = std::min(static_cast<double>(step_index_) * dt, schedule_.duration_s);
  ControllerParams params = description_.controller;
  params.dt_s = t_next - t;
  for (int i = 0; i < kWalkLegs; ++i) {
    const FootTrajectory trajectory = [this, i](double time) { return footTarget(i, time); };
    bool clamped = false;
    q_[i] = integrateStep(description_.robot.legs[i].leg, params, q_[i], t, trajectory, &clamped);
    clamped_[i] = clamped;
  }
  sample_.t_s = t_next;
  fillSample();
}

void Walker::fillSample() {
  const double t = sample_.t_s;
  const GaitState g = evaluate(schedule_, t);
  sample_.p_WB = g.p_WB;
  sample_.v_WB = g.v_WB;
  sample_.com_W = g.com_W;
  sample_.swing_leg = g.swing_leg;
  sample_.cycle = g.cycle;
  std::vector<Eigen::Vector2d> stance;
  stance.reserve(kWalkLegs);
  for (int i = 0; i < kWalkLegs; ++i) {
    const RobotLeg& leg = description_.robot.legs[i];
    LegSample& s = sample_.legs[i];
    const FootTarget target = hipTarget(leg, R_HB_[i], g, i, options_.feed_forward);
    const LegKinematics k = legKinematics(leg.leg, q_[i]);
    s.p_d_W = g.feet[i].p_W;
    s.pdot_d_W = g.feet[i].v_W;
    s.p_d_H = target.p_d_H;
    s.pdot_d_H = target.pdot_d_H;
    s.p_H = k.p_HF;
    s.p_W = g.p_WB + hipToBody(leg, k.p_HF);
    s.e_H = target.p_d_H - k.p_HF;
    s.q_rad = q_[i];
    s.qdot_rad_s =
        controlLaw(description_.controller, k.J_HF_q, k.sigmaMin(), s.e_H, target.pdot_d_H)
            .qdot_rad_s;
    s.stance = g.feet[i].stance;
    s.at_joint_limit = clamped_[i];
    if (s.stance) stance.push_back(s.p_W.head<2>());
  }
  sample_.margin_m = stabilityMargin(stance, g.com_W.head<2>(), false);
}

std::vector<double> checkTimes(const GaitSchedule& s, double interval_s) {
  requirePositive("reach_check_interval", interval_s);
  std::vector<double> times;
  const long n = static_cast<long>(std::ceil(s.duration_s / interval_s - kTimeEps_s));
  for (long k = 0; k <= n; ++k) times.push_back(std::min(k * interval_s, s.duration_s));
  for (const std::vector<Foothold>& fs : s.footholds) {
    for (const Foothold& f : fs) {
      times.push_back(f.t_land_s);
      if (std::isfinite(f.t_lift_s)) {
        times.push_back(f.t_lift_s);
        times.push_back(f.t_lift_s + 0.5 * s.swing_s);  // the apex
      }
    }
  }
  std::sort(times.begin(), times.end());
  return times;
}

std::optional<ReachViolation> checkReach(const RobotDescription& d, const GaitSchedule& s,
                                         double interval_s) {
  for (double t : checkTimes(s, interval_s)) {
    throwIfStopRequested();
    const GaitState g = evaluate(s, t);
    for (int i = 0; i < kWalkLegs; ++i) {
      const RobotLeg& leg = d.robot.legs[i];
      const Eigen::Vector3d p_H =
          hipRotation(leg).transpose() * (g.feet[i].p_W - g.p_WB - leg.p_BH_m);
      if (reachableOnHomeBranch(leg.leg, p_H)) continue;
      ReachViolation v;
      v.leg = i;
      v.leg_name = leg.name;
      v.t_s = t;
      v.p_H = p_H;
      const Eigen::Vector3d dp = p_H - footPosition(leg.leg, leg.leg.home_rad);
      v.r_m = dp.head<2>().norm();
      v.beta_H_rad = std::atan2(dp.x(), dp.y());
      v.r_max_m = marchReach(leg.leg, v.beta_H_rad, 0.0);
      v.swing = !g.feet[i].stance;
      return v;
    }
  }
  return std::nullopt;
}

WalkResult simulateWalk(const RobotDescription& d, const WalkPlan& plan,
                        const WalkOptions& options) {
  requirePositive("record_interval", options.record_interval_s);
  requirePositive("max_duration", options.max_duration_s);
  WalkResult r;
  r.schedule = planGait(d, plan, options.allow_unstable);
  const GaitSchedule& s = r.schedule;
  if (!(s.duration_s <= options.max_duration_s))
    throw ParamError("max_duration",
                     "a walk of at most " + formatNumber(options.max_duration_s) +
                         " s of simulated time",
                     "a plan of " + std::to_string(s.steps) + " crab steps in " +
                         std::to_string(s.cycles) + " gait cycles taking " +
                         formatNumber(s.duration_s) + " s");
  r.steps = s.steps;
  r.cycles = s.cycles;
  r.duration_s = s.duration_s;
  r.beyond_reach = checkReach(d, s, options.reach_check_interval_s);
  if (r.beyond_reach) {
    r.status = WalkStatus::kBeyondReach;
    r.stable = false;
    const GaitState start = evaluate(s, 0.0);
    r.final_distance_m = (start.com_W.head<2>() - plan.goal_W).norm();
    r.min_stability_margin_m = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  r.servo_demand = servoDemand(d, s, options.reach_check_interval_s);
  r.beyond_servos = checkServos(d, r.servo_demand);
  if (r.beyond_servos) {
    r.status = WalkStatus::kBeyondServos;
    r.stable = false;
    r.final_distance_m = (evaluate(s, 0.0).com_W.head<2>() - plan.goal_W).norm();
    r.min_stability_margin_m = std::numeric_limits<double>::quiet_NaN();
    return r;
  }

  Walker walker(d, s, options);
  const long every = std::max(
      1L, static_cast<long>(std::llround(options.record_interval_s / d.controller.dt_s)));
  const double min_margin = d.gait.min_margin_m;
  Eigen::Vector2d last_com = walker.sample().com_W.head<2>();
  const auto account = [&](const WalkSample& w) {
    if (w.margin_m < r.min_stability_margin_m) {
      r.min_stability_margin_m = w.margin_m;
      r.min_margin_time_s = w.t_s;
    }
    if (!r.first_unstable && w.margin_m < min_margin)
      r.first_unstable = UnstableEvent{w.t_s, w.swing_leg, w.margin_m};
    bool clamped = false;
    for (int i = 0; i < kWalkLegs; ++i) {
      const LegSample& l = w.legs[i];
      const double e = l.e_H.norm();
      r.max_tracking_error_per_leg_m[i] = std::max(r.max_tracking_error_per_leg_m[i], e);
      r.max_tracking_error_m = std::max(r.max_tracking_error_m, e);
      const double speed = l.qdot_rad_s.cwiseAbs().maxCoeff();
      if (speed > r.max_joint_speed_rad_s) {
        r.max_joint_speed_rad_s = speed;
        r.max_joint_speed_time_s = w.t_s;
      }
      clamped = clamped || l.at_joint_limit;
    }
    if (clamped) ++r.joint_limit_hits;
    r.body_path_length_m += (w.com_W.head<2>() - last_com).norm();
    last_com = w.com_W.head<2>();
    ++r.control_samples;
  };
  account(walker.sample());
  r.samples.reserve(static_cast<std::size_t>(s.duration_s / (every * d.controller.dt_s)) + 2);
  r.samples.push_back(walker.sample());
  long k = 0;
  while (!walker.finished()) {
    throwIfStopRequested();  // docs/python.md: Ctrl-C within a control tick
    walker.step();
    ++k;
    account(walker.sample());
    if (k % every == 0 || walker.finished()) r.samples.push_back(walker.sample());
  }
  r.stable = !r.first_unstable.has_value();
  r.final_distance_m = (walker.sample().com_W.head<2>() - plan.goal_W).norm();
  r.reached = r.final_distance_m <= plan.goal_tolerance_m;
  return r;
}

}  // namespace quadtrack
