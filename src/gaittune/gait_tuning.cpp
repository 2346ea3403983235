#include "quadtrack/gaittune/gait_tuning.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <random>
#include <sstream>

#include "quadtrack/common/parallel.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/mpi/mpi.hpp"
#include "quadtrack/physics/walking_robot.hpp"
#include "quadtrack/plan/planner.hpp"

namespace quadtrack::gaittune {

namespace {

// The longest cycle searched [s]: a crab step a minute is already a crawl.
constexpr double kMaxCycleTime_s = 60.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// The kinematic walk's record interval: the tuner reads its summary only.
constexpr double kRecordInterval_s = 1.0;
// Normalised violation of a constraint that has no size (a fall, a target out
// of reach, a gait the robot file refuses).
constexpr double kHardViolation = 1.0;

std::string num(double v, int precision = 6) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

void requireRange(const char* key, const Range& r, double lo, double hi, const std::string& unit) {
  if (!(std::isfinite(r.min) && std::isfinite(r.max) && r.min >= lo && r.min < r.max && r.max <= hi))
    throw ParamError(key,
                     "MIN:MAX with " + formatNumber(lo) + " <= MIN < MAX <= " + formatNumber(hi) + unit,
                     formatNumber(r.min) + ":" + formatNumber(r.max));
}

// The payload of one world's outcome for MPI's gather (and back).
std::vector<double> pack(const GaitWorldOutcome& o) {
  return {double(o.valid),  double(o.beyond_reach), o.speed_m_s,   o.min_margin_m,
          o.speed_ratio,    o.torque_ratio,         double(o.physics), double(o.fell),
          double(o.stance_contact_losses), o.loss_lead_s, o.mean_slip_m, o.min_contact_margin_m,
          o.constraint, o.steady_slip_m};
}
GaitWorldOutcome unpack(const std::vector<double>& v) {
  GaitWorldOutcome o;
  o.valid = v.at(0) != 0.0;
  o.beyond_reach = v[1] != 0.0;
  o.speed_m_s = v[2];
  o.min_margin_m = v[3];
  o.speed_ratio = v[4];
  o.torque_ratio = v[5];
  o.physics = v[6] != 0.0;
  o.fell = v[7] != 0.0;
  o.stance_contact_losses = static_cast<int>(v[8]);
  o.loss_lead_s = v[9];
  o.mean_slip_m = v[10];
  o.min_contact_margin_m = v[11];
  o.constraint = v[12];
  o.steady_slip_m = v.at(13);
  return o;
}

// The mean slip per stance of the steady walk: each foot's stances but its
// first (standing while the body sets off) and its last (standing at the
// goal); NaN without such a stance.
double steadySlip(const std::vector<physics::FootContact>& contacts) {
  std::vector<std::vector<double>> per_leg;
  for (const physics::FootContact& c : contacts) {
    if (c.leg >= per_leg.size()) per_leg.resize(c.leg + 1);
    per_leg[c.leg].push_back(c.slip_m);  // in time order (touch-downs as they come)
  }
  double sum = 0.0;
  int n = 0;
  for (const std::vector<double>& slips : per_leg)
    for (std::size_t k = 1; k + 1 < slips.size(); ++k) {
      sum += slips[k];
      ++n;
    }
  return n > 0 ? sum / n : kNaN;
}

GaitWorldOutcome walkOne(const TuningWalk& tuning_walk, const RobotDescription& robot,
                         const physics::PhysicsParams& physics, const GaitTuningParams& p) {
  GaitWorldOutcome o;
  o.min_margin_m = kNaN;
  o.min_contact_margin_m = kNaN;
  try {
    validate(robot);
  } catch (const ParamError&) {
    o.valid = false;
    o.constraint = kHardViolation;
    return o;
  }
  const WalkPlan plan = walkPlanOf(tuning_walk, robot);
  WalkOptions options;
  options.record_interval_s = kRecordInterval_s;
  const WalkResult walk = simulateWalk(robot, plan, options);
  double length = 0.0;
  for (const CrabStep& s : plan.steps) length += s.r_m;
  o.speed_m_s = walk.schedule.duration_s > 0.0 ? length / walk.schedule.duration_s : 0.0;
  if (walk.status == WalkStatus::kBeyondReach) {
    o.beyond_reach = true;
    o.constraint = kHardViolation;
    return o;
  }
  o.speed_ratio = walk.servo_demand.speed.ratio;
  o.torque_ratio = walk.servo_demand.torque.ratio;
  // Against (1 - servo_margin) of the servos (the tuning walks' reserve).
  const double servo_share = 1.0 - p.servo_margin;
  double c = std::max(o.speed_ratio / servo_share - 1.0, o.torque_ratio / servo_share - 1.0);
  if (walk.status == WalkStatus::kCompleted) {
    o.min_margin_m = walk.min_stability_margin_m;
    const double m = robot.gait.min_margin_m;
    c = std::max(c, m > 0.0 ? (m - o.min_margin_m) / m : -o.min_margin_m);
  }
  // MuJoCo walks only what the kinematic checks let through: the physics
  // dominates the cost, and a refused gait needs no second opinion.
  if (c <= 0.0) {
    physics::PhysicsWalkOptions po;
    po.record_dt_s = kRecordInterval_s;
    const physics::PhysicsWalkResult result =
        physics::simulateWalkPhysics(robot, walk.schedule, physics, WalkOptions{}, po);
    const physics::PhysicsReport& r = result.report;
    o.physics = true;
    o.steady_slip_m = steadySlip(result.contacts);
    o.fell = r.fell;
    o.stance_contact_losses = r.stance_contact_losses;
    o.loss_lead_s = r.stance_contact_losses > 0 ? r.stance_contact_loss_lead_s : 0.0;
    o.mean_slip_m = r.mean_foot_slip_m;
    o.min_contact_margin_m = r.min_contact_margin_m;
    if (o.fell) c = std::max(c, kHardViolation);
    if (o.stance_contact_losses > 0)
      c = std::max(c, std::isfinite(o.loss_lead_s)
                          ? (o.loss_lead_s - p.unloading_window_s) / p.unloading_window_s
                          : kHardViolation);
    const double slip_m =
        p.steady_slip && std::isfinite(o.steady_slip_m) ? o.steady_slip_m : o.mean_slip_m;
    c = std::max(c, (slip_m - p.max_mean_slip_m) / p.max_mean_slip_m);
  }
  o.constraint = c;
  return o;
}

// The tuned values, in the order of the optimizer's point x; the step length
// last, when it is tuned (`step_m`: the start's).
std::vector<double> gaitPoint(const RobotDescription& robot, std::optional<double> step_m) {
  const GaitParams& g = robot.gait;
  std::vector<double> x{g.cycle_time_s, g.duty_factor, g.swing_height_m, walkBodyHeight(robot),
                        g.sway_slack_m, g.sway_spread};
  if (step_m) x.push_back(*step_m);
  return x;
}

// `worlds_r_m`: the worlds' common r, which a robot file without step_length
// walks (none: set the step length whenever x has one).
RobotDescription withGait(const RobotDescription& robot, const std::vector<double>& x,
                          std::optional<double> worlds_r_m = std::nullopt) {
  RobotDescription d = robot;
  d.gait.cycle_time_s = x[0];
  d.gait.duty_factor = x[1];
  d.gait.swing_height_m = x[2];
  // A robot file without body_height stands at home: the same height is the
  // same walk (its legs at their home readings, not their IK's round-off).
  if (robot.gait.body_height_m || x[3] != walkBodyHeight(robot)) d.gait.body_height_m = x[3];
  d.gait.sway_slack_m = x[4];
  d.gait.sway_spread = x[5];
  if (x.size() > 6 && (robot.gait.step_length_m || !worlds_r_m || x[6] != *worlds_r_m))
    d.gait.step_length_m = x[6];
  return d;
}

// The servo-limited shortest cycle of one shape on one walk, +inf where no
// cycle time would do (docs/commands/walk.md#servos).
double servoCycleOne(const TuningWalk& walk, const RobotDescription& robot, double servo_share) {
  try {
    validate(robot);
    const GaitSchedule schedule = planGait(robot, walkPlanOf(walk, robot));
    const double interval_s = WalkOptions{}.reach_check_interval_s;
    if (checkReach(robot, schedule, interval_s)) return kInf;
    const ServoDemand demand = servoDemand(robot, schedule, interval_s);
    return demand.torque.ratio > servo_share ? kInf : demand.min_cycle_time_s / servo_share;
  } catch (const ParamError&) {
    return kInf;  // a gait the robot file's rules refuse
  }
}

// The cycle search's settings (cycleSearch's comment in the header says why each).
constexpr int kMaxProbedShapes = 5;
constexpr int kEvaluationsPerShape = 3;
constexpr double kCycleTarget = -0.05;     // normalised violation aimed at
constexpr double kCycleTolerance = 0.01;   // bracket width relative to its feasible end
constexpr double kSafeguard = 0.2;         // a regula falsi point stays this share of the bracket inside it
constexpr double kMoveStep = 0.15;         // first coordinate move, of the value's range
constexpr double kMinMoveStep = 0.02;
constexpr double kMoveGain = 0.03;         // a move is walked this much faster than the best

template <typename Archive>
void describeGait(Archive& a, const GaitParams& g, double standing_height_m, std::optional<double> worlds_r_m) {
  using outputs::field;
  const std::optional<double> step = g.step_length_m ? g.step_length_m : worlds_r_m;
  a(field("cycle_time", g.cycle_time_s).positive().unit("s"));
  a(field("duty_factor", g.duty_factor).above(0.75).below(1));
  a(field("swing_height", g.swing_height_m).positive().unit("m"));
  a(field("body_height", g.body_height_m.value_or(standing_height_m))
        .positive()
        .unit("m")
        .doc("the body origin above the floor while walking"));
  a(field("sway_slack", g.sway_slack_m).nonNegative().unit("m").doc("the sway's amplitude: it aims this far beyond gait.min_margin"));
  a(field("sway_spread", g.sway_spread).in(0, 1).doc("the sway's timing (docs/commands/walk.md#the-gait)"));
  a(field("step_length", step)
        .positive()
        .unit("m")
        .doc("the crab step length the paths are cut into: gait.step_length, or the worlds' r when the "
             "gait states none; null: the worlds' r differ and the gait states none (each world walks "
             "its own)"));
}

template <typename Archive>
void describeStats(Archive& a, const GaitSetStats& s, const GaitTuningParams& p) {
  using outputs::field;
  const bool walked = s.physics_walks > 0;
  a(field("worlds", s.worlds).nonNegative());
  a(field("speed", s.speed_m_s).finiteOrNull().unit("m/s").doc("along the path, mean over the worlds"));
  a(field("feasible", s.feasible()));
  a(outputs::object("constraints", [&](auto& c) {
     c(field("min_stability_margin", s.min_margin_m).finiteOrNull().unit("m").doc("kinematic, against gait.min_margin"));
     c(field("joint_speed_ratio", s.speed_ratio).nonNegative().doc("planned peak joint speed / servos.max_speed"));
     c(field("joint_torque_ratio", s.torque_ratio).nonNegative().doc("quasi-static peak torque / servos.max_torque"));
     c(field("beyond_reach", s.beyond_reach).nonNegative());
     c(field("refused", s.invalid).nonNegative().doc("worlds whose gait the robot file would refuse"));
     c(field("physics_walks", s.physics_walks).nonNegative());
     c(field("falls", s.falls).nonNegative());
     c(field("stance_contact_losses", s.stance_contact_losses).nonNegative());
     c(field("stance_contact_loss_lead", s.loss_lead_s).finiteOrNull().unit("s").doc("null: a loss in a stance the walk ends in"));
     c(field("unloading_window", p.unloading_window_s).positive().unit("s"));
     c(field("mean_slip", s.mean_slip_m).nullUnless(walked).unit("m").doc("mean over the worlds of the mean slip per stance"));
     c(field("worst_mean_slip", s.max_mean_slip_m).nullUnless(walked).unit("m"));
     c(field("steady_mean_slip", s.steady_slip_m)
           .finiteOrNull()
           .unit("m")
           .doc("mean over the worlds of the mean slip of the steady stances (each foot's first and last "
                "left out); null when no world has one"));
     c(field("worst_steady_mean_slip", s.max_steady_slip_m).finiteOrNull().unit("m"));
     c(field("max_mean_slip", p.max_mean_slip_m).positive().unit("m").doc("the bound"));
     c(field("min_contact_margin", s.min_contact_margin_m).finiteOrNull().unit("m").doc("under MuJoCo"));
     c(field("largest_violation", s.constraint).doc("<= 0: every constraint held"));
   }).doc("The constraints' values over the worlds: the worst world's, counts summed."));
}

}  // namespace

void validate(const GaitTuningParams& p) {
  using P = GaitTuningParams;
  fields::validate(p, "");
  requireRange(fields::keyOf(&P::cycle_time_s), p.cycle_time_s, 0.05, kMaxCycleTime_s, " s");
  if (!(p.duty_factor.min > 0.75 && p.duty_factor.min < p.duty_factor.max && p.duty_factor.max < 1.0))
    throw ParamError(fields::keyOf(&P::duty_factor),
                     "MIN:MAX with 0.75 < MIN < MAX < 1 (sway needs a four-foot phase)",
                     formatNumber(p.duty_factor.min) + ":" + formatNumber(p.duty_factor.max));
  requireRange(fields::keyOf(&P::swing_height_m), p.swing_height_m, 1e-4, 1.0, " m");
  requireRange(fields::keyOf(&P::body_height_m), p.body_height_m, 1e-4, kMaxHipOffset_m, " m");
  requireRange(fields::keyOf(&P::sway_slack_m), p.sway_slack_m, 0.0, kMaxSwingHeight_m, " m");
  requireRange(fields::keyOf(&P::sway_spread), p.sway_spread, 0.0, 1.0, "");
  if (p.step_length_m)
    requireRange(fields::keyOf(&P::step_length_m), *p.step_length_m, 1e-4, kMaxStepLength_m, " m");
}

WalkPlan walkPlanOf(const TuningWalk& walk, const RobotDescription& robot) {
  std::vector<CrabStep> steps = discretizePath(walk.path_W, walkStepLength(robot, walk.step_r_m));
  if (static_cast<int>(steps.size()) > walk.max_steps) steps.resize(static_cast<std::size_t>(walk.max_steps));
  const Eigen::Vector2d goal = steps.empty() ? Eigen::Vector2d::Zero() : steps.back().end_W;
  return WalkPlan{steps, goal, walk.goal_tolerance_m};
}

std::vector<GaitWorldOutcome> walkWorlds(const std::vector<TuningWalk>& plans,
                                         const RobotDescription& robot,
                                         const physics::PhysicsParams& physics,
                                         const GaitTuningParams& params, int jobs) {
  // Each MPI rank walks its own worlds (round-robin) in `jobs` threads; the
  // outcomes are gathered in world order, bit for bit.
  const int n = static_cast<int>(plans.size());
  std::vector<std::vector<double>> mine(plans.size());
  parallelFor(n, jobs, [&](int i) {
    if (!mpi::owns(i)) return;
    mine[static_cast<std::size_t>(i)] =
        pack(walkOne(plans[static_cast<std::size_t>(i)], robot, physics, params));
  });
  const std::vector<std::vector<double>> all = mpi::allGather(n, mine);
  std::vector<GaitWorldOutcome> out;
  out.reserve(all.size());
  for (const std::vector<double>& v : all) out.push_back(unpack(v));
  return out;
}

GaitSetStats summarize(const std::vector<GaitWorldOutcome>& outcomes) {
  GaitSetStats s;
  s.worlds = static_cast<int>(outcomes.size());
  if (outcomes.empty()) {
    s.speed_m_s = s.min_margin_m = s.mean_slip_m = s.max_mean_slip_m = s.min_contact_margin_m = kNaN;
    s.steady_slip_m = s.max_steady_slip_m = kNaN;
    return s;
  }
  s.min_margin_m = s.min_contact_margin_m = kInf;
  s.constraint = -kInf;
  double slip_sum = 0.0, steady_sum = 0.0;
  int steady_walks = 0;
  for (const GaitWorldOutcome& o : outcomes) {
    s.speed_m_s += o.speed_m_s / static_cast<double>(outcomes.size());
    s.min_margin_m = std::isnan(o.min_margin_m) ? kNaN : std::min(s.min_margin_m, o.min_margin_m);
    s.speed_ratio = std::max(s.speed_ratio, o.speed_ratio);
    s.torque_ratio = std::max(s.torque_ratio, o.torque_ratio);
    s.beyond_reach += o.beyond_reach;
    s.invalid += !o.valid;
    s.constraint = std::max(s.constraint, o.constraint);
    if (!o.physics) continue;
    ++s.physics_walks;
    s.falls += o.fell;
    s.stance_contact_losses += o.stance_contact_losses;
    s.loss_lead_s = std::max(s.loss_lead_s, o.loss_lead_s);
    slip_sum += o.mean_slip_m;
    s.max_mean_slip_m = std::max(s.max_mean_slip_m, o.mean_slip_m);
    if (std::isfinite(o.steady_slip_m)) {
      steady_sum += o.steady_slip_m;
      ++steady_walks;
      s.max_steady_slip_m = std::max(s.max_steady_slip_m, o.steady_slip_m);
    }
    s.min_contact_margin_m = std::min(s.min_contact_margin_m, o.min_contact_margin_m);
  }
  // A world some gait could not walk leaves the set's margins unknown.
  if (s.physics_walks < s.worlds) s.min_contact_margin_m = kNaN;
  s.mean_slip_m = s.physics_walks > 0 ? slip_sum / s.physics_walks : kNaN;
  if (s.physics_walks == 0) s.max_mean_slip_m = kNaN;
  s.steady_slip_m = steady_walks > 0 ? steady_sum / steady_walks : kNaN;
  if (steady_walks == 0) s.max_steady_slip_m = kNaN;
  return s;
}

std::vector<double> servoCycles(const std::vector<std::vector<double>>& shapes,
                                const std::vector<TuningWalk>& plans, const RobotDescription& robot,
                                int jobs, double servo_margin) {
  // Every (shape, walk) pair is dealt like walkWorlds' walks and gathered in order.
  const int walks = static_cast<int>(plans.size());
  const int n = static_cast<int>(shapes.size()) * walks;
  std::vector<std::vector<double>> mine(static_cast<std::size_t>(n));
  parallelFor(n, jobs, [&](int k) {
    if (!mpi::owns(k)) return;
    const auto& shape = shapes[static_cast<std::size_t>(k / walks)];
    mine[static_cast<std::size_t>(k)] = {
        servoCycleOne(plans[static_cast<std::size_t>(k % walks)], withGait(robot, shape),
                      1.0 - servo_margin)};
  });
  const std::vector<std::vector<double>> all = mpi::allGather(n, mine);
  std::vector<double> cycles(shapes.size(), walks > 0 ? 0.0 : kInf);
  for (int k = 0; k < n; ++k) {
    double& c = cycles[static_cast<std::size_t>(k / walks)];
    c = std::max(c, all[static_cast<std::size_t>(k)].at(0));
  }
  return cycles;
}

std::vector<std::vector<double>> shapeDesign(const std::vector<double>& x,
                                             const std::vector<double>& lower,
                                             const std::vector<double>& upper, int count,
                                             std::uint64_t seed) {
  constexpr int kBases[] = {2, 3, 5, 7, 11, 13};
  constexpr std::size_t kMaxShape = sizeof kBases / sizeof kBases[0];
  const std::size_t shape_size = x.size() - 1;
  if (x.size() < kMaxShape || x.size() > kMaxShape + 1 || lower.size() != x.size() ||
      upper.size() != x.size())
    throw std::invalid_argument("shapeDesign: the tuner's six or seven values");
  // The shift is drawn from the seed's own stream (portable: the generator's
  // bits, not a distribution's), so the design is the same on every rank;
  // the step length's comes last, so the other five are those of six values.
  std::mt19937_64 draw(seed ^ 0x6379636c65ULL);
  double shift[kMaxShape];
  for (std::size_t d = 0; d < shape_size; ++d) shift[d] = static_cast<double>(draw() >> 11) * 0x1.0p-53;
  std::vector<std::vector<double>> shapes{x};
  for (int i = 1; i < count; ++i) {
    std::vector<double> p = x;
    for (std::size_t d = 0; d < shape_size; ++d) {
      double f = 1.0, r = 0.0;
      for (int k = i; k > 0; k /= kBases[d]) {
        f /= kBases[d];
        r += f * (k % kBases[d]);
      }
      const double u = r + shift[d] - std::floor(r + shift[d]);
      p[d + 1] = lower[d + 1] + u * (upper[d + 1] - lower[d + 1]);
    }
    shapes.push_back(p);
  }
  return shapes;
}

std::string cycleSearch(const std::vector<std::vector<double>>& shapes,
                        const std::vector<double>& servo_cycle_s, const std::vector<double>& lower,
                        const std::vector<double>& upper, double start_cycle_s, int budget,
                        const tune::StageEvaluator& evaluate, const ServoCycleOf& servo_cycle) {
  // With the step length L tuned the speed is L / T: every cycle below is
  // one at shapes[0]'s step length L0, T L0 / L (exactly T without it).
  const bool stride = !shapes.empty() && shapes[0].size() > 6;
  const double step0_m = stride ? shapes[0][6] : 1.0;
  const auto scale = [&](const std::vector<double>& x) { return stride ? x[6] / step0_m : 1.0; };
  // The fastest each shape may go: its servos' cycle, or the bound.
  std::vector<int> order;
  std::vector<double> fastest(shapes.size(), kInf);
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const double t = std::max(lower[0], servo_cycle_s[i]);
    fastest[i] = t / scale(shapes[i]);
    if (t <= upper[0]) order.push_back(static_cast<int>(i));
  }
  std::ostringstream words;
  words << shapes.size() << " shapes screened, " << order.size()
        << " within reach and torque at a cycle time within the bounds";
  if (stride) words << " (cycles at a step length of " << num(step0_m, 4) << " m: T " << num(step0_m, 4) << " / L)";
  if (order.empty()) return words.str();
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return fastest[std::size_t(a)] < fastest[std::size_t(b)]; });
  // The probe cycle: where the fastest shape's servo limit and the start's
  // cycle meet halfway. The shapes probed there are one from the middle of
  // each of `probed` equal strata (by servo cycle) of those its servos allow:
  // slip grows with 1/T but falls with a longer stance, which lengthens the
  // servo-limited cycle, so the fastest shape for the servos is the one the
  // slip stops soonest, and the last one is barely within them.
  const double fastest0 = fastest[std::size_t(order[0])];
  const double probe_cycle = std::min(upper[0], std::max(fastest0, std::sqrt(fastest0 * start_cycle_s)));
  std::vector<int> eligible;
  for (int i : order)
    if (fastest[std::size_t(i)] <= probe_cycle) eligible.push_back(i);
  const int e = static_cast<int>(eligible.size());
  const int probed = std::min(std::clamp(budget / kEvaluationsPerShape, 1, kMaxProbedShapes), e);
  std::vector<int> chosen;
  for (int k = 0; k < probed; ++k)
    chosen.push_back(eligible[std::size_t((2 * k + 1) * e / (2 * probed))]);
  words << ", servo-limited cycles from " << num(fastest0, 4) << " s; " << probed << " of the " << e
        << " within the servos at " << num(probe_cycle, 4) << " s probed there";

  bool spent = false;
  const auto at = [&](std::vector<double> x, double cycle) -> std::optional<double> {
    x[0] = std::clamp(cycle * scale(x), lower[0], upper[0]);
    const std::optional<tune::Evaluation> v = evaluate(x);
    if (!v) spent = true;
    return v ? std::optional<double>(v->constraint) : std::nullopt;
  };
  struct Probe {
    int shape;
    double c;
  };
  std::vector<Probe> probes;
  for (int shape : chosen) {
    const std::optional<double> c = at(shapes[std::size_t(shape)], probe_cycle);
    if (!c) return words.str() + "; budget spent";
    probes.push_back({shape, *c});
  }
  std::stable_sort(probes.begin(), probes.end(), [](const Probe& a, const Probe& b) { return a.c < b.c; });

  // One shape's cycle between a feasible tf (c <= 0) and an infeasible ti < tf,
  // narrowed to kCycleTolerance: its fastest feasible cycle found (NaN: none).
  const auto narrow = [&](const std::vector<double>& x, double tf, double cf, double ti, double ci) {
    // The margin and torque do not change with T: below the slip's share,
    // c(1/T) is flat, and a step that did not halve the bracket is followed by
    // a bisection.
    bool bisect = false;
    while (!spent && (tf - ti) / tf > kCycleTolerance) {
      const double uf = 1.0 / tf, ui = 1.0 / ti, du = ui - uf;
      double u = uf + 0.5 * du;
      if (!bisect) u = std::clamp(uf + (kCycleTarget - cf) * du / (ci - cf), uf + kSafeguard * du,
                                  ui - kSafeguard * du);
      const std::optional<double> c = at(x, 1.0 / u);
      if (!c) break;
      if (*c <= 0.0) tf = 1.0 / u, cf = *c;
      else ti = 1.0 / u, ci = *c;
      bisect = !bisect && 1.0 / ti - 1.0 / tf > 0.5 * du;
    }
    return tf;
  };
  // A shape known feasible at tf (with cf): down to its servo limit `fast`, then narrowed.
  const auto downFrom = [&](const std::vector<double>& x, double tf, double cf, double fast) {
    if (fast >= tf * (1.0 - kCycleTolerance)) return tf;
    const std::optional<double> c = at(x, fast);
    if (!c) return tf;
    return *c <= 0.0 ? fast : narrow(x, tf, cf, fast, *c);
  };

  // The best probe's cycle, searched whole: down from the probe, or up to the start's cycle.
  std::vector<double> best_x;
  double best_cycle = kInf;
  int searched = 0;
  for (const Probe& pr : probes) {
    const std::vector<double>& x = shapes[std::size_t(pr.shape)];
    const double fast = fastest[std::size_t(pr.shape)];
    double found = kNaN;
    if (best_x.empty()) {
      if (pr.c <= 0.0) {
        found = downFrom(x, probe_cycle, pr.c, fast);
      } else {
        const double slow = probe_cycle < start_cycle_s ? start_cycle_s : upper[0] / scale(x);
        const std::optional<double> c = slow > probe_cycle ? at(x, slow) : std::nullopt;
        if (c && *c <= 0.0) found = narrow(x, slow, *c, probe_cycle, pr.c);
      }
    } else if (fast < best_cycle * (1.0 - kCycleTolerance)) {
      // The others only where they beat the best found: one walk at its cycle.
      const double t = best_cycle * (1.0 - kCycleTolerance);
      const std::optional<double> c = at(x, t);
      if (c && *c <= 0.0) found = downFrom(x, t, *c, fast);
    }
    ++searched;
    if (found < best_cycle) best_cycle = found, best_x = x, best_x[0] = found;
    if (spent) break;
  }
  // Then coordinate moves of the best shape, each walked at a cycle kMoveGain
  // faster than the best's (a move that does not walk faster is no use), and
  // searched down where it holds; the step halves after a round without gain.
  int moves = 0, gains = 0;
  for (double step = kMoveStep; !best_x.empty() && !spent && step >= kMinMoveStep; step /= 2.0) {
    bool gained = false;
    for (std::size_t d = 1; d < best_x.size() && !spent; ++d)
      for (const double sign : {-1.0, 1.0}) {
        if (spent) break;
        std::vector<double> x = best_x;
        x[d] = std::clamp(x[d] + sign * step * (upper[d] - lower[d]), lower[d], upper[d]);
        if (x[d] == best_x[d]) continue;
        const double fast = std::max(lower[0], servo_cycle(x)) / scale(x);
        const double t = std::max(fast, best_cycle * (1.0 - kMoveGain));
        if (!(t < best_cycle * (1.0 - kCycleTolerance))) continue;
        ++moves;
        const std::optional<double> c = at(x, t);
        if (!c || *c > 0.0) continue;
        const double found = downFrom(x, t, *c, fast);
        ++gains;
        gained = true;
        best_cycle = found;
        best_x = x;
        best_x[0] = found;
      }
    if (gained) step *= 2.0;  // the same step again around the new best
  }
  if (best_x.empty()) return words.str() + (spent ? "; budget spent" : "") + "; none feasible";
  words << "; " << searched << " searched, fastest feasible cycle " << num(best_cycle, 4) << " s; "
        << moves << (moves == 1 ? " move, " : " moves, ") << gains << " faster";
  if (spent) words << "; budget spent";
  return words.str();
}

std::string gaitTuningJob(const std::vector<tune::TuningWorld>& worlds,
                          const RobotDescription& robot, const physics::PhysicsParams& physics,
                          const GaitTuningParams& p) {
  using io::exactNumber;
  std::ostringstream job;
  job << "tune gait\n";
  for (const tune::TuningWorld& w : worlds) job << "world " << w.name << "\n" << io::toYaml(w.scenario);
  const auto vec = [&](const Eigen::Vector3d& v) {
    return exactNumber(v.x()) + " " + exactNumber(v.y()) + " " + exactNumber(v.z());
  };
  for (const RobotLeg& leg : robot.robot.legs)
    job << "hip " << leg.name << " " << vec(leg.p_BH_m) << " " << exactNumber(leg.yaw_rad) << " "
        << mountingName(leg.mounting) << " a " << vec(leg.leg.a_m) << " offset "
        << vec(leg.leg.theta_offset_rad) << " min " << vec(leg.leg.q_min_rad) << " max "
        << vec(leg.leg.q_max_rad) << " home " << vec(leg.leg.home_rad) << "\n";
  const GaitParams& g = robot.gait;
  job << "body " << exactNumber(robot.robot.body.mass_kg) << " " << vec(robot.robot.body.com_B_m)
      << " " << vec(robot.robot.body.size_m) << "\nservos " << vec(robot.robot.servos.max_speed_rad_s)
      << " " << vec(robot.robot.servos.max_torque_N_m) << "\ngait";
  for (const std::string& name : g.order) job << " " << name;
  job << " " << exactNumber(g.duty_factor) << " " << exactNumber(g.swing_height_m) << " "
      << exactNumber(g.cycle_time_s) << " " << g.sway << " " << exactNumber(g.min_margin_m) << " "
      << exactNumber(walkBodyHeight(robot)) << " " << g.body_height_m.has_value() << " "
      << exactNumber(g.sway_slack_m) << " " << exactNumber(g.sway_spread)
      // written only when stated: earlier checkpoints keep their fingerprint
      << (g.step_length_m ? " step " + exactNumber(*g.step_length_m) : std::string())
      << (g.gentle_start ? " gentle start" : "")
      << "\ncontroller " << vec(robot.controller.K.diagonal()) << " "
      << exactNumber(robot.controller.dt_s) << "\nphysics " << vec(physics.link_mass_kg) << " "
      << exactNumber(physics.link_radius_m) << " " << exactNumber(physics.foot_radius_m) << " "
      << exactNumber(physics.foot_mass_kg) << " " << exactNumber(physics.friction) << " "
      << exactNumber(physics.kp_N_m_rad) << " " << exactNumber(physics.kv_N_m_s_rad) << " "
      << exactNumber(physics.armature_kg_m2) << " " << exactNumber(physics.timestep_s) << " "
      << physics.noslip_iterations
      // written only when not MuJoCo's default: earlier checkpoints keep their fingerprint
      << (physics.friction_cone == physics::FrictionCone::kElliptic ? " cone elliptic" : "")
      << "\nbounds " << exactNumber(p.cycle_time_s.min) << ":"
      << exactNumber(p.cycle_time_s.max) << " " << exactNumber(p.duty_factor.min) << ":"
      << exactNumber(p.duty_factor.max) << " " << exactNumber(p.swing_height_m.min) << ":"
      << exactNumber(p.swing_height_m.max) << " " << exactNumber(p.body_height_m.min) << ":"
      << exactNumber(p.body_height_m.max) << " " << exactNumber(p.sway_slack_m.min) << ":"
      << exactNumber(p.sway_slack_m.max) << " " << exactNumber(p.sway_spread.min) << ":"
      << exactNumber(p.sway_spread.max) << "\nsteps " << p.walk_steps << "\nevaluations "
      << p.max_evaluations << "\nslip " << exactNumber(p.max_mean_slip_m) << "\nwindow "
      << exactNumber(p.unloading_window_s) << "\nholdout " << exactNumber(p.holdout_fraction)
      << "\ncopies " << p.perturbed_copies << " " << exactNumber(p.perturbation_m) << "\nalgorithm "
      << p.algorithm.name() << "\nseed " << p.seed << "\n";
  // Only the cycle search reads it: other algorithms' checkpoints stay as they were.
  if (p.algorithm.global == kCycleSearch) job << "screen " << p.screen_shapes << "\n";
  if (p.step_length_m)
    job << "step length " << exactNumber(p.step_length_m->min) << ":" << exactNumber(p.step_length_m->max) << "\n";
  if (p.servo_margin > 0.0) job << "servo margin " << exactNumber(p.servo_margin) << "\n";
  if (p.steady_slip) job << "steady slip\n";
  return job.str();
}

GaitTuningResult tuneGait(const std::vector<tune::TuningWorld>& worlds,
                          const RobotDescription& robot, const physics::PhysicsParams& physics,
                          const GaitTuningParams& p, tune::EvaluationJournal* journal,
                          const tune::ProgressCallback& progress) {
  validate(p);
  validate(robot);
  physics::validate(physics);
  if (worlds.empty()) throw ParamError("worlds", "at least one world", "none");
  const GaitParams& g = robot.gait;
  // Each tuned value's bounds must hold the robot file's value (the start).
  using P = GaitTuningParams;
  const auto requireInside = [&](Range P::*bounds, double value, const std::string& unit) {
    const Range& r = p.*bounds;
    if (!(value >= r.min && value <= r.max))
      throw ParamError(fields::keyOf(bounds),
                       std::string("bounds that hold the robot's gait.") + fields::keyOf(bounds) +
                           " " + formatNumber(value) + unit,
                       formatNumber(r.min) + ":" + formatNumber(r.max));
  };
  // The worlds' r: what a robot file without step_length walks, and the
  // tuned step length's start.
  std::optional<double> worlds_r_m = worlds.front().scenario.step_r_m;
  for (const tune::TuningWorld& w : worlds)
    if (w.scenario.step_r_m != *worlds_r_m) worlds_r_m.reset();
  std::optional<double> start_step_m;
  if (p.step_length_m) {
    start_step_m = g.step_length_m ? g.step_length_m : worlds_r_m;
    if (!start_step_m)
      throw ParamError(fields::keyOf(&P::step_length_m),
                       "worlds of one r, or a robot file with gait.step_length (the tuned step "
                       "length's start)",
                       "worlds whose r differ and no gait.step_length");
  }
  const std::vector<double> start = gaitPoint(robot, start_step_m);
  requireInside(&P::cycle_time_s, start[0], " s");
  requireInside(&P::duty_factor, start[1], "");
  requireInside(&P::swing_height_m, start[2], " m");
  requireInside(&P::body_height_m, start[3], " m");
  requireInside(&P::sway_slack_m, start[4], " m");
  requireInside(&P::sway_spread, start[5], "");
  if (p.step_length_m) {
    const Range& r = *p.step_length_m;
    if (!(start[6] >= r.min && start[6] <= r.max))
      throw ParamError(fields::keyOf(&P::step_length_m),
                       std::string("bounds that hold the start's step length ") + formatNumber(start[6]) +
                           " m (" + (g.step_length_m ? "gait.step_length" : "the worlds' r") + ")",
                       formatNumber(r.min) + ":" + formatNumber(r.max));
  }
  if (!g.sway)
    throw ParamError("gait.sway", "sway: true (tune gait tunes the statically stable crab gait with sway)",
                     "sway: false");

  // Every world planned once with its own planner; the first walk_steps crab
  // steps are what each candidate gait walks.
  const tune::WorldSplit split =
      tune::splitWorlds(static_cast<int>(worlds.size()), p.holdout_fraction, p.seed);
  // The planner's path is kept whole: each gait cuts it at its own step length.
  const auto walkPlan = [&](const Scenario& world, const std::string& name) {
    const PlanResult plan = quadtrack::plan(makeField(world), world.planner, world.start_W);
    if (discretizePath(plan.path_W, world.step_r_m).empty())
      throw io::InputError(name, kStartKey, "a world whose plan has at least one crab step", "none");
    return TuningWalk{plan.path_W, world.step_r_m, world.planner.goal_tolerance_m, p.walk_steps};
  };
  std::vector<TuningWalk> training, holdout;
  for (int i : split.training) {
    const tune::TuningWorld& w = worlds[static_cast<std::size_t>(i)];
    training.push_back(walkPlan(w.scenario, w.name));
    for (int k = 0; k < (p.perturbation_m > 0.0 ? p.perturbed_copies : 0); ++k)
      training.push_back(walkPlan(tune::perturbedWorld(w.scenario, p.perturbation_m, 0.0, p.seed, i, k),
                                  w.name + " (perturbed copy " + std::to_string(k + 1) + ")"));
  }
  for (int i : split.holdout) {
    const tune::TuningWorld& w = worlds[static_cast<std::size_t>(i)];
    holdout.push_back(walkPlan(w.scenario, w.name));
  }
  if (mpi::size() > static_cast<int>(training.size()))
    throw ParamError("mpirun -np",
                     "at most " + std::to_string(training.size()) + " ranks (one tuning walk each at least)",
                     std::to_string(mpi::size()) + " ranks");

  tune::OptimizationProblem problem;
  problem.lower = {p.cycle_time_s.min, p.duty_factor.min,   p.swing_height_m.min,
                   p.body_height_m.min, p.sway_slack_m.min, p.sway_spread.min};
  problem.upper = {p.cycle_time_s.max, p.duty_factor.max,   p.swing_height_m.max,
                   p.body_height_m.max, p.sway_slack_m.max, p.sway_spread.max};
  if (p.step_length_m) {
    problem.lower.push_back(p.step_length_m->min);
    problem.upper.push_back(p.step_length_m->max);
  }
  problem.start = start;
  problem.kind = tune::ProblemKind::kConstrained;
  problem.spec = p.algorithm;
  problem.max_evaluations = p.max_evaluations;
  problem.seed = p.seed;
  problem.own_global = tune::OwnStage{
      kCycleSearch, [&](const std::vector<double>& x, int budget, const tune::StageEvaluator& evaluate) {
        const std::vector<std::vector<double>> shapes =
            shapeDesign(x, problem.lower, problem.upper, p.screen_shapes, p.seed);
        return cycleSearch(shapes, servoCycles(shapes, training, robot, p.jobs, p.servo_margin),
                           problem.lower, problem.upper, x[0], budget, evaluate,
                           [&](const std::vector<double>& shape) {
                             return servoCycles({shape}, training, robot, p.jobs, p.servo_margin).at(0);
                           });
      }};
  int computed = 0;
  double compute_s = 0.0;
  problem.evaluate = [&](const std::vector<double>& x) {
    const auto t0 = std::chrono::steady_clock::now();
    const GaitSetStats s = summarize(walkWorlds(training, withGait(robot, x, worlds_r_m), physics, p, p.jobs));
    compute_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++computed;
    // Minimised: minus the mean speed [m/s]; c <= 0 when every constraint holds.
    return tune::Evaluation{-s.speed_m_s, s.constraint};
  };
  const tune::OptimizationResult opt = tune::minimize(problem, journal, progress);

  GaitTuningResult r;
  r.evaluations = opt.evaluations;
  r.replayed = opt.replayed;
  r.stages = opt.stages;
  r.ranks = mpi::size();
  r.jobs = p.jobs;
  for (int i : split.training) r.training.push_back(worlds[static_cast<std::size_t>(i)].name);
  for (int i : split.holdout) r.holdout.push_back(worlds[static_cast<std::size_t>(i)].name);
  r.start = g;
  r.standing_height_m = walkBodyHeight(robot);
  r.worlds_step_r_m = worlds_r_m;
  // The reports are against the servos themselves, not the tuning walks' reserve.
  GaitTuningParams report_params = p;
  report_params.servo_margin = 0.0;
  const auto statsOn = [&](const std::vector<TuningWalk>& set, const GaitParams& gait) {
    RobotDescription d = robot;
    d.gait = gait;
    return summarize(walkWorlds(set, d, physics, report_params, p.jobs));
  };
  r.training_start = statsOn(training, g);
  r.tuned = withGait(robot, opt.x, worlds_r_m).gait;
  r.training_tuned = statsOn(training, r.tuned);
  // A start that is feasible and no slower wins: the tuner found nothing better.
  if (!(opt.feasible && r.training_tuned.feasible() &&
        (!r.training_start.feasible() || r.training_tuned.speed_m_s > r.training_start.speed_m_s))) {
    r.kept_start = true;
    r.warnings.push_back(
        "the tuner found no gait that holds every constraint and walks faster than the robot "
        "file's within its budget: the robot file's gait is kept");
    r.tuned = g;
    r.training_tuned = r.training_start;
  }
  r.holdout_start = statsOn(holdout, g);
  r.holdout_tuned = statsOn(holdout, r.tuned);
  if (holdout.empty())
    r.warnings.push_back("no world held out (one world, or --holdout 0): the held-out columns are empty");
  else if (!r.holdout_tuned.feasible())
    r.warnings.push_back("the tuned gait breaks a constraint on a held-out world (largest violation " +
                         num(r.holdout_tuned.constraint, 3) + ")");
  r.compute_s = compute_s;
  r.evaluations_per_s = computed > 0 && compute_s > 0.0 ? computed / compute_s : kNaN;
  return r;
}

// --- the report ------------------------------------------------------------------

std::string gaitBestReport(const tune::Evaluation& best, bool feasible) {
  return num(-best.objective, 4) + " m/s" + (feasible ? "" : " (a constraint broken)");
}

std::string GaitTuningSummary::briefReport() const {
  const GaitTuningResult& r = result;
  std::ostringstream s;
  s << "tune gait: " << r.evaluations << " evaluations with " << params.algorithm.name() << " (";
  for (std::size_t i = 0; i < r.stages.size(); ++i) s << (i ? "; " : "") << r.stages[i];
  if (r.stages.empty()) s << "no stage run";
  s << "); robot " << robot_source << "; " << params.walk_steps << " crab steps of "
    << r.training.size() + r.holdout.size() << " worlds walked, under MuJoCo too";
  return s.str();
}

std::string GaitTuningSummary::fullReport() const {
  const GaitTuningResult& r = result;
  std::ostringstream os;
  os << briefReport() << "\n";
  const auto gait = [](const GaitParams& g) {
    return "cycle " + num(g.cycle_time_s, 4) + " s, duty factor " + num(g.duty_factor, 4) +
           ", swing height " + num(g.swing_height_m, 4) + " m";
  };
  // The step length only where it is tuned or stated: the report of a run
  // without it stays as it was.
  const bool show_step = params.step_length_m || r.start.step_length_m || r.tuned.step_length_m;
  const auto body = [&](const GaitParams& g) {
    std::string step;
    if (show_step) {
      const std::optional<double> l = g.step_length_m ? g.step_length_m : r.worlds_step_r_m;
      step = ", step length " + (l ? num(*l, 4) + " m" : std::string("each world's r"));
    }
    return "         body height " + num(g.body_height_m.value_or(r.standing_height_m), 4) +
           " m, sway slack " + num(g.sway_slack_m, 4) + " m, sway spread " + num(g.sway_spread, 4) +
           step + "\n";
  };
  os << "  start: " << gait(r.start) << "\n" << body(r.start) << "  tuned: " << gait(r.tuned)
     << (r.kept_start ? " (kept)" : "") << "\n" << body(r.tuned);
  const GaitSetStats* cols[4] = {&r.training_start, &r.training_tuned, &r.holdout_start,
                                 &r.holdout_tuned};
  const auto cell = [](double v, int precision) {
    return std::isfinite(v) ? num(v, precision) : std::string("-");
  };
  const auto row = [&](const std::string& label,
                       const std::function<std::string(const GaitSetStats&)>& f) {
    os << "  " << std::left << std::setw(26) << label << std::right;
    for (int c = 0; c < 4; ++c) os << std::setw(c == 2 ? 13 : 10) << f(*cols[c]);
    os << "\n";
  };
  os << "  " << std::left << std::setw(26) << "" << std::right << std::setw(20)
      << ("tuning (" + std::to_string(r.training_start.worlds) + ")") << std::setw(23)
      << ("held out (" + std::to_string(r.holdout_start.worlds) + ")") << "\n";
  row("", [&](const GaitSetStats& s) { return &s == cols[0] || &s == cols[2] ? "start" : "tuned"; });
  row("speed [m/s]", [&](const GaitSetStats& s) { return cell(s.speed_m_s, 4); });
  row("min margin [m]", [&](const GaitSetStats& s) { return cell(s.min_margin_m, 3); });
  row("joint speed / servo", [&](const GaitSetStats& s) { return cell(s.speed_ratio, 3); });
  row("joint torque / servo", [&](const GaitSetStats& s) { return cell(s.torque_ratio, 3); });
  row("beyond reach", [&](const GaitSetStats& s) { return std::to_string(s.beyond_reach); });
  row("falls (MuJoCo)", [&](const GaitSetStats& s) { return std::to_string(s.falls); });
  row("stance contact losses", [&](const GaitSetStats& s) { return std::to_string(s.stance_contact_losses); });
  row("mean slip [mm]", [&](const GaitSetStats& s) { return cell(s.mean_slip_m * 1e3, 3); });
  // Only when it is the constraint: the report of a run without it stays as it was.
  if (params.steady_slip)
    row("steady slip [mm]", [&](const GaitSetStats& s) { return cell(s.steady_slip_m * 1e3, 3); });
  row("contact margin min [m]", [&](const GaitSetStats& s) { return cell(s.min_contact_margin_m, 3); });
  row("constraints held", [&](const GaitSetStats& s) { return s.feasible() ? "yes" : "no"; });
  const double speedup = r.holdout_start.worlds > 0
                             ? r.holdout_tuned.speed_m_s / r.holdout_start.speed_m_s
                             : r.training_tuned.speed_m_s / r.training_start.speed_m_s;
  os << "  speed-up " << num(speedup, 4) << "x " << (r.holdout_start.worlds > 0 ? "held out" : "on the tuning worlds")
      << "; " << (r.evaluations - r.replayed) << " evaluations computed";
  if (std::isfinite(r.evaluations_per_s))
    os << " at " << num(r.evaluations_per_s, 3) << " per second";
  os << " on " << r.ranks << (r.ranks == 1 ? " rank" : " ranks") << " x " << r.jobs
      << (r.jobs == 1 ? " thread" : " threads") << "\n";
  if (out) os << "wrote " << *out << "\n";
  return os.str();
}

namespace {

template <typename Archive>
void describeGaitTuning(Archive& a, const GaitTuningSummary& summary) {
  using outputs::field;
  using outputs::object;
  const GaitTuningResult& r = summary.result;
  const GaitTuningParams& params = summary.params;
  const bool held = r.holdout_start.worlds > 0;
  // A gait measured where measured_on says, and the gait itself.
  const auto side = [&](const GaitParams& g, const GaitSetStats& held_out, const GaitSetStats& tuning) {
    const GaitSetStats* st = held ? &held_out : &tuning;
    return [&r, &params, st, gait = &g](auto& o) {
      describeStats(o, *st, params);
      o(outputs::object("gait", [&](auto& j) { describeGait(j, *gait, r.standing_height_m, r.worlds_step_r_m); }));
    };
  };
  const auto stats = [&params](const GaitSetStats& st) {
    return [&params, &st](auto& o) { describeStats(o, st, params); };
  };
  const auto range = [](const Range& g) { return std::array<double, 2>{g.min, g.max}; };
  a(object("start", side(r.start, r.holdout_start, r.training_start)).doc("the robot file's gait"));
  a(object("tuned", side(r.tuned, r.holdout_tuned, r.training_tuned)).doc("the tuned gait"));
  a(field("measured_on", std::string(held ? "held_out" : "tuning")).choices({"held_out", "tuning"}));
  a(object("training", [&](auto& t) {
     t(object("start", stats(r.training_start)));
     t(object("tuned", stats(r.training_tuned)));
   }).doc("both gaits on the tuning worlds"));
  const GaitSetStats& before = held ? r.holdout_start : r.training_start;
  const GaitSetStats& after = held ? r.holdout_tuned : r.training_tuned;
  a(field("speedup", after.speed_m_s / before.speed_m_s)
        .finiteOrNull()
        .doc("tuned speed / start speed where measured_on says"));
  a(field("kept_start", r.kept_start));
  a(field("evaluations", r.evaluations).nonNegative());
  a(field("replayed", r.replayed).nonNegative());
  a(field("evaluations_per_second", r.evaluations_per_s)
        .finiteOrNull()
        .doc("computed (not replayed) evaluations per wall second; null when all were replayed"));
  a(field("ranks", r.ranks).in(1, 1e9));
  a(field("jobs", r.jobs).in(1, 1e9));
  a(field("algorithm", params.algorithm.name()));
  a(field("stages", r.stages).doc("each stage's outcome: \"CYCLE_SEARCH: ...\" in words, NLopt's \"NAME: RESULT\""));
  a(field("walk_steps", params.walk_steps).in(1, 1e9));
  a(field("screen_shapes", params.screen_shapes)
        .in(1, 1e9)
        .doc("gait shapes CYCLE_SEARCH screens (--screen-shapes; used only when it is the global stage)"));
  a(field("servo_margin", params.servo_margin)
        .nonNegative()
        .below(0.5)
        .doc("share of the servos' speed and torque the tuning walks kept in reserve (--servo-margin); "
             "the constraints reported are against the servos themselves"));
  a(field("steady_slip", params.steady_slip).doc("the slip constraint was over the steady stances (--steady-slip)"));
  a(object("bounds", [&](auto& b) {
     b(field("cycle_time", range(params.cycle_time_s)).unit("s"));
     b(field("duty_factor", range(params.duty_factor)));
     b(field("swing_height", range(params.swing_height_m)).unit("m"));
     b(field("body_height", range(params.body_height_m)).unit("m"));
     b(field("sway_slack", range(params.sway_slack_m)).unit("m"));
     b(field("sway_spread", range(params.sway_spread)));
     const std::optional<std::array<double, 2>> step =
         params.step_length_m ? std::optional(range(*params.step_length_m)) : std::nullopt;
     b(field("step_length", step).unit("m").doc("null: the step length is not tuned (no --step-length)"));
   }).doc("[min, max] of each tuned value"));
  a(object("worlds", [&](auto& w) {
    w(field("tuning", r.training));
    w(field("held_out", r.holdout));
  }).doc("world names"));
  a(field("robot", summary.robot_source));
  a(field("out", summary.out).doc("the tuned robot file written; null: none (no --out)"));
  a(field("warnings", r.warnings));
}

}  // namespace

nlohmann::json GaitTuningSummary::toJson() const {
  return io::outputJson([&](auto& a) { describeGaitTuning(a, *this); });
}

io::OutputFormat GaitTuningSummary::outputFormat() {
  return {"tune-gait", "quadtrack tune gait --json",
          "The walking robot's gait (cycle time, duty factor, swing height, body height, the sway's "
          "amplitude and timing) tuned for speed under the walk's constraints and MuJoCo "
          "(docs/commands/tune.md#gait-tuning). start and tuned are measured on the held-out worlds "
          "(measured_on: held_out), or on the tuning worlds when none is held out.",
          [] {
            const GaitTuningSummary summary;
            return io::OutputSchema::described([&](io::OutputSchema& a) { describeGaitTuning(a, summary); });
          }};
}

std::string tunedRobotYaml(const std::string& robot_yaml, const std::string& source,
                           const GaitParams& gait) {
  // The file's own text but for the tuned keys: its other sections
  // (physics, link) belong to other layers, which this one does not write.
  const char* section = fields::keyOf(&RobotDescription::gait);
  YAML::Node root;
  try {
    root = YAML::Load(robot_yaml);
  } catch (const YAML::Exception& e) {
    throw io::InputError(source, section, "a robot file", e.what());
  }
  if (!root.IsMap() || !root[section] || !root[section].IsMap())
    throw io::InputError(source, section, "a robot file with a gait section", "none");
  YAML::Node g = root[section];
  using G = GaitParams;
  const auto set = [&](auto G::*member, double value) {
    g[fields::keyOf(member)] = io::exactNumber(value);
  };
  set(&G::duty_factor, gait.duty_factor);
  set(&G::swing_height_m, gait.swing_height_m);
  set(&G::cycle_time_s, gait.cycle_time_s);
  if (gait.body_height_m) set(&G::body_height_m, *gait.body_height_m);
  set(&G::sway_slack_m, gait.sway_slack_m);
  set(&G::sway_spread, gait.sway_spread);
  if (gait.step_length_m) set(&G::step_length_m, *gait.step_length_m);
  YAML::Emitter e;
  e << root;
  return std::string("# Written by quadtrack tune gait from ") + source +
         ": its gait tuned (docs/commands/tune.md#gait-tuning).\n" + e.c_str() + "\n";
}

}  // namespace quadtrack::gaittune
