#pragma once
// The whole robot walks (docs/commands/walk.md): a four-leg crab (wave) gait of section IV.B
// along the planned path, the body's orientation constant (R_WB = I: the body
// axes are the floor frame W's, x east, y north, z up; beta is measured from +y
// towards +x as in eq. 11), statically stable, every leg tracked by the
// backstepping controller qdot = J^+ (pdot_d + K e) of eq. (18) with the
// feed-forward pdot_d.
//
// Timing. One gait cycle of length T per crab step of the path (length r,
// direction beta). The cycle has four slots of T/4; in slot j leg order[j]
// swings during the last T_sw = (1 - duty) T of the slot, the first
// T_shift = T/4 - T_sw has all four feet down. duty < 3/4 overlaps the swings
// (two feet up: no support polygon, statically unstable).
//
// Body. It walks at gait.body_height above the floor (default: standing at
// home), the stance feet that far below it. Without sway the CoM moves along
// the crab steps at r per cycle (continuous wave gait). With sway (a
// discontinuous gait, the paper's reference [4]) and sway_spread = 0 the CoM
// moves only in the four-foot phases: in the shift phase of slot j it goes,
// on a quintic (rest to rest), to the point of the next support triangle
// closest to its place on the path that keeps a margin of min_margin +
// sway_slack, and stands still while the leg swings. With sway_spread = 1 it
// goes, rest to rest, from the middle of one four-foot phase to the middle of
// the next, each time to the point closest to its place on the path of the
// two support triangles (shrunk by that margin) that the phase joins: the
// segment lies in the triangle of the leg that swings on it (a convex set),
// so the margin holds, and the shift has a whole slot instead of the
// four-foot phase (where the two triangles do not meet, it falls back to
// the first way for that phase). Between 0 and 1 the CoM is the blend of the
// two, inside the same convex sets at every time.
//
// Footholds. A leg lands where its foot will be at home under the body's path
// position at mid-stance (half a duty cycle after touch-down); successive
// footholds of a leg are eq. (11), p_d = p_e0 + p_r, with p_r the body's crab
// step between the two mid-stance times. A stance foot stays where it landed.
// After the last crab step a final cycle brings every foot home under the
// goal (a leg already there does not lift) and, with sway, the body back to
// the path's end.
//
// The library is the whole walk: planGait (the kinematic schedule), checkReach
// (every foot target inside its leg's joint limits on its home IK branch),
// Walker (one control sample at a time, for a physics engine), simulateWalk
// (all of it, recorded).

#include <Eigen/Core>
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/walk/servo.hpp"

namespace quadtrack {

/// The crab gait needs four legs.
constexpr int kWalkLegs = 4;

/// The longest gait cycle a robot file may ask for [s]: a crab step a minute
/// is already a crawl, and the walk's samples grow with it (1e9 s ran out of memory).
constexpr double kMaxCycleTime_s = 60.0;
/// The highest swing apex and the largest margin a robot file may ask for [m].
constexpr double kMaxSwingHeight_m = 1.0;
/// The longest crab step a robot file may ask for [m]: far beyond any leg's
/// reach here, which checkReach then names; the file's bound only keeps
/// the number sane.
constexpr double kMaxStepLength_m = 1.0;

/// The default of gait.sway_slack [m].
constexpr double kSwaySlack_m = 0.002;

struct GaitParams {
  /// Leg names in swing order; empty = auto (chooseLegOrder).
  std::vector<std::string> order;
  /// Fraction of a cycle each foot is down. 0.86 rather than 0.85:
  /// the longer four-foot shift halves the default robot's foot slip under
  /// MuJoCo (docs/commands/physics.md) and lowers its peak joint speed.
  double duty_factor = 0.86;
  double swing_height_m = 0.02;  // apex of the swing above the floor [m]
  /// One cycle: every leg swings once [s]. The default robot's planned
  /// joint speed peaks at 0.81 of its servos' max_speed at 2.2 s (they allow
  /// 1.79 s on the paper path: room for the tracking term K e).
  double cycle_time_s = 2.2;
  bool sway = true;            // shift the CoM into the next support triangle
  double min_margin_m = 0.02;  // required static stability margin [m]
  /// The body origin's height above the floor while walking [m]; not stated:
  /// its height standing at home (standingBodyHeight). The stance feet stand
  /// that far below the body, under their home feet, on the home IK branch.
  std::optional<double> body_height_m;
  /// The sway's amplitude: it aims the CoM this far beyond min_margin inside
  /// the next support triangle, so that tracking errors and round-off do not
  /// take the margin below it [m].
  double sway_slack_m = kSwaySlack_m;
  /// The sway's timing, in [0, 1]: 0 shifts the CoM only while all four feet
  /// are down and holds it while a leg swings; 1 moves it on all along, from
  /// corner to corner of successive support triangles (docs/commands/walk.md#the-gait,
  /// "Sway"); between, the two blended.
  double sway_spread = 0.0;
  /// The crab step length r the walk cuts the planned path into (IV.A) [m];
  /// not stated: the scenario's `steps.r`. The path is the planner's either
  /// way; a longer step moves every foothold further from home, which the
  /// reach check (checkReach) and the servos' timing (docs/commands/walk.md#servos)
  /// then hold to the leg (docs/commands/walk.md#the-gait, "Step length").
  std::optional<double> step_length_m;
  /// From the standing start the body waits duty_factor / 2 of a cycle
  /// before it sets off, so that no leg's first swing is longer than a crab
  /// step (without it the last leg of the first cycle swings 1 + duty / 2
  /// steps, which sets the walk's peak joint speed: docs/commands/walk.md#the-gait,
  /// "Gentle start"). The walk takes that much longer.
  bool gentle_start = false;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using G = GaitParams;
    a(field("order", &G::order).emptyAs("auto")
          .doc("swing order of the four hip names, or auto (chosen for the path)"));
    a(field("duty_factor", &G::duty_factor).interval(0.0, 1.0, true, true).noun("a fraction")
          .doc("fraction of a cycle each foot is down (>= 0.75 unless --allow-unstable)"));
    a(field("swing_height", &G::swing_height_m).unit("m")
          .interval(0.0, kMaxSwingHeight_m, true, false).noun("a height")
          .doc("apex of the swing above the floor"));
    a(field("cycle_time", &G::cycle_time_s).unit("s")
          .interval(0.0, kMaxCycleTime_s, true, false).noun("a cycle time")
          .doc("one crab step: every leg swings once (within the servos, docs/commands/walk.md#servos)"));
    a(field("sway", &G::sway).doc("shift the centre of mass into the next support triangle"));
    a(field("min_margin", &G::min_margin_m).unit("m").in(0.0, kMaxSwingHeight_m)
          .noun("a margin").doc("required static stability margin"));
    a(field("body_height", &G::body_height_m).unit("m")
          .interval(0.0, kMaxHipOffset_m, true, false).noun("a height").optional()
          .doc("body origin above the floor while walking, within every leg's reach (default: "
               "standing at home)"));
    a(field("sway_slack", &G::sway_slack_m).unit("m").in(0.0, kMaxSwingHeight_m).noun("a margin")
          .optional().doc("sway amplitude: the CoM aimed this far beyond min_margin inside the "
                          "support triangle"));
    a(field("sway_spread", &G::sway_spread).in(0.0, 1.0).noun("a fraction").optional()
          .doc("sway timing: 0 shifts only while four feet are down, 1 all along through the "
               "triangles' corners (docs/commands/walk.md#the-gait)"));
    a(field("step_length", &G::step_length_m).unit("m")
          .interval(0.0, kMaxStepLength_m, true, false).noun("a length").optional()
          .doc("crab step length the planned path is cut into, within every leg's reach "
               "(default: the scenario's r)"));
    a(field("gentle_start", &G::gentle_start).optional()
          .doc("the body waits duty_factor / 2 of a cycle at the start: no first swing longer than a "
               "crab step"));
  }
};

/// The robot file's gait section: the prefix of GaitParams' keys.
inline constexpr const char kGaitSection[] = "gait";

/// A walking robot: what `quadtrack walk --robot R.yaml` reads.
struct RobotDescription {
  RobotParams robot;  // robot.servos: the joints' speed and torque limits
  GaitParams gait;
  /// One for every leg; duration is not used, and max_joint_speed is the
  /// servos' (walkController): leave it unset (+inf).
  ControllerParams controller;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using D = RobotDescription;
    a(fields::flatten(&D::robot));
    a(field(kGaitSection, &D::gait).optional().doc("the crab gait (walk: required)"));
    a(field(kControllerSection, &D::controller).optional()
          .without(fields::keyOf(&ControllerParams::duration_s))
          .doc("as the leg file's controller, without duration: one for every leg (walk: required)"));
  }
};

/// A foothold that moves less than this does not need a swing [m].
constexpr double kNoSwing_m = 1e-9;

/// Throws ParamError ("gait.order", "gait.duty_factor", "gait.swing_height",
/// "gait.cycle_time", "gait.min_margin", "hips") for a robot without exactly
/// four legs, an order that is not a permutation of the hip names, a duty
/// factor outside (0, 1) or below 3/4 unless `allow_unstable` (a statically
/// unstable crab gait), ("controller.max_joint_speed") a controller rate
/// limit set other than to the servos' (walkController), sway with duty = 3/4 (no four-foot phase to shift
/// in), a non-positive swing height or cycle time, a negative min margin;
/// then validate(robot), validateStance(robot) and validate(controller)
/// (duration aside); and ("gait.swing_height") a swing apex above home that
/// some leg cannot reach; ("gait.body_height") a body height at which some
/// leg cannot stand on its home IK branch.
void validate(const RobotDescription& description, bool allow_unstable = false);

/// The body origin's height above the floor while walking: gait.body_height,
/// or its height standing at home (standingBodyHeight) when not stated [m].
double walkBodyHeight(const RobotDescription& description);
/// The crab step length the walk cuts a planned path into: gait.step_length,
/// or the scenario's r (`scenario_r_m`, IV.A) when the robot file states none [m].
double walkStepLength(const RobotDescription& description, double scenario_r_m);
/// Leg `leg`'s standing foot in B at that height: its home foot moved along z.
Eigen::Vector3d standingFootInBody(const RobotDescription& description, int leg);
/// The leg's joints there: its home readings when gait.body_height is not
/// stated, else the IK solution on the home branch (ParamError
/// "gait.body_height" when there is none within the joint limits).
Eigen::Vector3d standingJoints(const RobotDescription& description, int leg);

/// What to walk: the crab steps of a planned path (discretizePath) and the goal.
struct WalkPlan {
  std::vector<CrabStep> steps;
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  double goal_tolerance_m = 0.02;  // `reached` when the CoM ends this close [m]
};

/// `steps` crab steps of `r_m` in direction `beta_rad` (eq. 11) from the
/// origin, the goal at the last one: the trial walk of chooseLegOrder.
WalkPlan straightWalkPlan(int steps, double r_m, double beta_rad);

/// One foothold of one leg.
struct Foothold {
  int leg = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // on the floor (z = 0) [m]
  double t_land_s = 0.0;  // touch-down (0 for the start)
  double t_lift_s = std::numeric_limits<double>::infinity();  // next lift-off (inf: never)
  double r_m = 0.0;       // eq. (11): |p_r| from the previous foothold
  double beta_rad = 0.0;  // its direction in W
};

/// A piece of the CoM's floor path: from c0 at t0 to c1 at t1, linear or on
/// the quintic smoothStep (rest to rest).
struct BodySegment {
  double t0_s = 0.0, t1_s = 0.0;
  Eigen::Vector2d c0_W = Eigen::Vector2d::Zero(), c1_W = Eigen::Vector2d::Zero();
  bool smooth = false;
};

/// A leg order from a cycle on: with `order: auto` the order is re-chosen
/// where the path turns (docs/commands/walk.md#the-gait, "Turns").
struct OrderChange {
  int cycle = 0;                         // the first cycle walked in this order
  std::array<int, kWalkLegs> order{};    // leg indices in swing order
  double beta_rad = 0.0;                 // the crab direction it was chosen for
};

/// A turn: the direction of the next kTurnWindowSteps crab steps (their chord)
/// differs from the one the current stretch began with by more than this. 30
/// degrees finds the paper path's sharp turn near (3.5, 3.6) and not the
/// gradual bends around it; the order is then re-chosen only where a better
/// one exists (a larger margin, or a CoM that travels 0.5 % less).
constexpr double kTurnThreshold_rad = 0.5235987755982988;  // pi/6
/// The crab steps over which a direction is taken, and the fewest between turns.
constexpr int kTurnWindowSteps = 4;

/// The kinematic walk, fixed before any leg moves.
struct GaitSchedule {
  std::array<int, kWalkLegs> order{};  // leg indices in swing order (the first cycle's)
  bool order_chosen = false;           // auto: chosen by chooseLegOrder
  /// auto: each later order and the cycle it starts (empty: one order all along).
  std::vector<OrderChange> order_changes;
  GaitParams gait;                     // as given (order as names, filled in when auto)
  double swing_s = 0.0;                // T_sw
  double shift_s = 0.0;                // T_shift
  double duration_s = 0.0;
  int cycles = 0;                      // including the final one
  int steps = 0;                       // crab steps of the plan
  double lead_s = 0.0;                 // before cycle 0 (duty < 3/4: the first swing's start)
  double body_height_m = 0.0;          // body origin above the floor (gait.body_height)
  Eigen::Vector3d com_B_m = Eigen::Vector3d::Zero();
  /// CoM floor path, consecutive in time; with 0 < sway_spread < 1 the CoM is
  /// (1 - sway_spread) body + sway_spread body_spread.
  std::vector<BodySegment> body;
  std::vector<BodySegment> body_spread;  // the sway_spread = 1 path (empty when unused)
  std::array<std::vector<Foothold>, kWalkLegs> footholds;  // per leg, in time
  /// The standing feet in B (standingFootInBody): under the home feet,
  /// body_height below the body.
  std::array<Eigen::Vector3d, kWalkLegs> home_B{};
};

/// The state the schedule asks for at one time.
struct FootState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  // [m/s]
  bool stance = true;
  int foothold = 0;  // index into schedule.footholds[leg]: the last one landed on
};
struct GaitState {
  double t_s = 0.0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  // body origin [m]
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d com_W = Eigen::Vector3d::Zero();
  std::array<FootState, kWalkLegs> feet{};
  std::optional<int> swing_leg;  // the leg in the air (the first if two); none with four feet down
  int cycle = 0;
};

/// The schedule of the walk. Throws ParamError for an invalid description
/// (validate) or plan (a non-finite step). An empty plan gives a schedule of
/// duration 0 (the robot stands).
GaitSchedule planGait(const RobotDescription& description, const WalkPlan& plan,
                      bool allow_unstable = false);

/// The schedule at time t (clamped to [0, duration]).
GaitState evaluate(const GaitSchedule& schedule, double t_s);

/// Parts of evaluate(): the body alone, one foot alone.
struct BodyState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_W = Eigen::Vector3d::Zero();
};
BodyState evaluateBody(const GaitSchedule& schedule, double t_s);
FootState evaluateFoot(const GaitSchedule& schedule, int leg, double t_s);

/// The crab directions of a plan's straight stretches: the first at step 0,
/// then one at every turn (kTurnThreshold_rad), each the chord of its stretch
/// (a plan without turns: its start to its end). {first step, direction}.
std::vector<std::pair<int, double>> turnSegments(const WalkPlan& plan);

/// The order walked in cycle `cycle` of the schedule.
const std::array<int, kWalkLegs>& orderAt(const GaitSchedule& schedule, int cycle);

/// auto order: of the six cyclic swing orders (leg 0 first), the one whose
/// gait, walked kOrderTrialCycles crab steps of r_m straight in `beta_rad`
/// with the gait's settings, has the largest minimum planned margin; ties
/// (within 1e-9 m) go to the one whose CoM travels least, then to the first.
/// planGait calls it with the direction of each stretch between turns
/// (turnSegments), and walks a new order from the rotation of it that moves
/// each leg's swing least from its slot in the order before.
std::array<int, kWalkLegs> chooseLegOrder(const RobotDescription& description, double beta_rad,
                                          double r_m);
constexpr int kOrderTrialCycles = 4;

/// The static stability margin the schedule plans at one state (its feet on
/// the floor, its CoM).
double plannedMargin(const GaitState& state);

/// A foot target outside a leg's joint limits or home IK branch.
struct ReachViolation {
  int leg = 0;
  std::string leg_name;
  double t_s = 0.0;
  Eigen::Vector3d p_H = Eigen::Vector3d::Zero();  // the target, hip frame [m]
  double beta_H_rad = 0.0;  // its horizontal direction from home, hip frame
  double r_m = 0.0;         // its horizontal distance from home [m]
  double r_max_m = 0.0;     // the leg's straight-step reach in that direction
  bool swing = false;       // during a swing (else stance)
};

/// Every foot target at the control rate's multiple `interval_s` (and every
/// lift-off, apex and touch-down) on its leg's home IK branch within the
/// joint limits (reachableOnHomeBranch: the reach code verify's envelope is
/// checked against). The first violation, or none.
std::optional<ReachViolation> checkReach(const RobotDescription& description,
                                         const GaitSchedule& schedule, double interval_s);

/// One leg at one control sample.
struct LegSample {
  Eigen::Vector3d p_d_W = Eigen::Vector3d::Zero();     // target foot [m]
  Eigen::Vector3d pdot_d_W = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d p_d_H = Eigen::Vector3d::Zero();     // target in the hip frame
  Eigen::Vector3d pdot_d_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();       // actual foot, FK(q)
  Eigen::Vector3d p_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_H = Eigen::Vector3d::Zero();       // p_d_H - p_H, eq. (12)
  Eigen::Vector3d q_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d qdot_rad_s = Eigen::Vector3d::Zero();  // the command at q(t)
  bool stance = true;
  bool at_joint_limit = false;  // a joint was clamped reaching this sample
};

struct WalkSample {
  double t_s = 0.0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  // body origin [m] (R_WB = I)
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_W = Eigen::Vector3d::Zero();
  std::array<LegSample, kWalkLegs> legs{};
  double margin_m = 0.0;  // static stability margin of the actual stance feet
  std::optional<int> swing_leg;  // as GaitState's
  int cycle = 0;
};

/// The default of WalkOptions::max_duration_s: two hours of walking. The
/// paper's world takes 1269 s with the default robot (576 crab steps at a
/// 2.2 s cycle), so the default leaves it room and still stops a goal
/// kilometres away before any step is walked.
constexpr double kDefaultMaxWalkDuration_s = 7200.0;

struct WalkOptions {
  bool feed_forward = true;        // pdot_d in eq. (18); false: qdot = J^+ K e
  double record_interval_s = 0.02; // WalkResult::samples every this long (a multiple of dt)
  double reach_check_interval_s = 0.005;  // checkReach's sampling
  bool allow_unstable = false;     // accept duty < 3/4 (for analysis)
  /// The walk's simulated time at most [s], checked against the gait's plan
  /// before any step is walked (a goal 1 km away, a cycle of 1e9 s): the
  /// walk's work budget (walk --max-duration, docs/commands/walk.md).
  double max_duration_s = kDefaultMaxWalkDuration_s;
};

/// The closed loop one control sample at a time: the schedule's targets in each
/// hip frame, tracked by eq. (18) integrated as the controller's integrator
/// does (integrateStep). A physics engine can instead read targets() and call
/// command() with its measured joint readings.
class Walker {
 public:
  /// Starts at t = 0 with every leg standing (standingJoints: at home unless
  /// gait.body_height moves the body). Throws ParamError for an invalid description.
  Walker(const RobotDescription& description, const GaitSchedule& schedule,
         const WalkOptions& options = {});

  const WalkSample& sample() const { return sample_; }
  double time() const { return sample_.t_s; }
  bool finished() const;
  /// Advances one dt (the last step shorter at the end) and fills sample().
  void step();

  /// The schedule's targets at t, each foot also in its hip frame.
  struct Targets {
    GaitState gait;
    std::array<FootTarget, kWalkLegs> feet_H{};
  };
  Targets targets(double t_s) const;
  /// Eq. (18) for leg `leg` at time t with measured joint readings q.
  ControlCommand command(int leg, double t_s, const Eigen::Vector3d& q_rad) const;

  const RobotDescription& description() const { return description_; }
  const GaitSchedule& schedule() const { return schedule_; }

 private:
  void fillSample();
  FootTarget footTarget(int leg, double t_s) const;

  RobotDescription description_;
  GaitSchedule schedule_;
  WalkOptions options_;
  std::array<Eigen::Vector3d, kWalkLegs> q_{};
  std::array<Eigen::Matrix3d, kWalkLegs> R_HB_{};
  std::array<bool, kWalkLegs> clamped_{};
  long step_index_ = 0;
  WalkSample sample_;
};

enum class WalkStatus {
  kCompleted,    // walked the whole schedule (stable or not: see `stable`)
  kBeyondReach,  // checkReach failed: nothing walked
  kBeyondServos, // checkServos failed (joint speed or torque): nothing walked
};
const char* walkStatusName(WalkStatus status);

struct UnstableEvent {
  double t_s = 0.0;
  std::optional<int> leg;  // the leg in the air; none with four feet down
  double margin_m = 0.0;
};

struct WalkResult {
  WalkStatus status = WalkStatus::kCompleted;
  std::optional<ReachViolation> beyond_reach;
  std::optional<ServoViolation> beyond_servos;
  ServoDemand servo_demand;  // what the schedule asks of the servos (not computed beyond reach)
  GaitSchedule schedule;
  std::vector<WalkSample> samples;  // every record_interval, the first and the last
  bool reached = false;  // completed with the CoM within goal_tolerance of the goal
  bool stable = false;   // margin >= gait.min_margin at every control sample
  int steps = 0;
  int cycles = 0;
  double duration_s = 0.0;
  double final_distance_m = 0.0;  // CoM to the goal at the end
  double min_stability_margin_m = std::numeric_limits<double>::infinity();
  double min_margin_time_s = 0.0;
  std::optional<UnstableEvent> first_unstable;
  double max_tracking_error_m = 0.0;    // max |e| over legs and control samples
  std::array<double, kWalkLegs> max_tracking_error_per_leg_m{};
  double max_joint_speed_rad_s = 0.0;   // max |qdot_i| of the controller's commands
  double max_joint_speed_time_s = 0.0;
  int joint_limit_hits = 0;             // control samples where some joint was clamped
  double body_path_length_m = 0.0;      // length of the CoM's floor path
  long control_samples = 0;
};

/// planGait, checkReach, then the Walker to the end, recorded. Throws
/// ParamError for invalid inputs; a step beyond reach and an unstable walk
/// are results.
WalkResult simulateWalk(const RobotDescription& description, const WalkPlan& plan,
                        const WalkOptions& options = {});

}  // namespace quadtrack
