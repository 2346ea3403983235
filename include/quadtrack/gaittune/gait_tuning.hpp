#pragma once
// Gait tuning (`tune gait`, docs/commands/tune.md#gait-tuning): the walking
// robot's cycle time, duty factor, swing height, body height and the sway's
// amplitude (sway_slack) and timing (sway_spread) that maximise walking speed
// (m/s along the path) over a set of worlds, subject to the kinematic walk's
// constraints (static stability margin >= gait.min_margin, planned joint speed
// and quasi-static torque within the servos, every foot target within reach)
// and a physics check under MuJoCo on the same short walks (no fall, no stance
// contact lost outside the unloading window before a lift-off, mean slip per
// stance <= a bound). A cycle search of the problem's own (kCycleSearch:
// shapes screened for their servo-limited cycle, then the cycle time searched
// under MuJoCo) and NLopt's constrained algorithms (COBYLA from its best
// point) through quadtrack::tune's staged optimizer, its
// checkpoint journal and its held-out split; worlds are dealt over MPI ranks
// and threads, so that 1, 2 and 4 ranks give the same result.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/io/output_json.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/tune/optimizer.hpp"
#include "quadtrack/tune/planner_tuning.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::gaittune {

/// The global stage of `tune gait`'s own (docs/commands/tune.md#gait-tuning):
/// the gait's shape (every tuned value but the cycle time) screened for its
/// servo-limited shortest cycle without physics, then the cycle time of the
/// best shapes searched under MuJoCo.
inline constexpr const char* kCycleSearch = "CYCLE_SEARCH";

struct Range {
  double min = 0.0;
  double max = 0.0;
  bool operator==(const Range& o) const { return min == o.min && max == o.max; }
};

struct GaitTuningParams {
  Range cycle_time_s{0.8, 3.0};    // [s]
  Range duty_factor{0.78, 0.95};   // statically stable crab gaits with sway (> 3/4)
  Range swing_height_m{0.008, 0.026};  // [m]; the apex must also be within reach
  /// [m]; every leg must stand there on its home IK branch (the default
  /// robot's legs stand from 0.031 to 0.154 m, at home 0.0576 m; at 0.045 m
  /// the swing apex reaches 1.44 cm).
  Range body_height_m{0.045, 0.07};
  Range sway_slack_m{0.001, 0.01};  // [m]
  Range sway_spread{0.0, 1.0};
  /// [m] bounds of gait.step_length, the crab step length the path is cut
  /// into; not given: the step length is not tuned (the robot file's, or the
  /// worlds' r). The start's must lie inside them.
  std::optional<Range> step_length_m;
  int walk_steps = 8;              // crab steps of each world's plan walked, [1, 1000]
  int max_evaluations = 40;
  double max_mean_slip_m = 0.002;  // mean slip per stance under MuJoCo [m]
  /// Share of the servos' speed and torque the tuning walks keep in reserve,
  /// [0, 0.5): the objective's walks must stay within (1 - servo_margin) of
  /// max_speed and max_torque, so that worlds it has not seen (another first
  /// step, another turn) keep the servos themselves. The reports (training
  /// and held out) are against the servos.
  double servo_margin = 0.0;
  /// The slip constraint over the steady walk's stances: each foot's first
  /// (standing, before the body sets off) and last (at the goal) left out.
  /// Those two slip least (a few crab steps' mean is below a whole path's,
  /// docs/commands/tune.md, "Twice as fast, and whole walks"); false: every stance.
  bool steady_slip = false;
  /// A stance foot may leave the floor only this long before its lift-off
  /// (the foot the sway has unloaded) [s].
  double unloading_window_s = 0.06;
  double holdout_fraction = 0.25;  // share of the worlds held out, [0, 1)
  /// Seeded perturbed copies of each tuning world (tune planner's), [0, 20];
  /// start, goal and obstacles moved by up to perturbation_m [m], [0, 1].
  int perturbed_copies = 0;
  double perturbation_m = 0.1;
  tune::OptimizerSpec algorithm{kCycleSearch, "LN_COBYLA"};
  /// Shapes kCycleSearch screens (the robot file's and a seeded Halton
  /// design in the other five values' bounds), [1, 4096].
  int screen_shapes = 64;
  std::uint64_t seed = 1;  // split, perturbed copies and NLopt's random algorithms
  int jobs = 1;            // threads walking worlds in parallel

  /// The settings of `tune gait` (its flags); the bounds' MIN < MAX is validate()'s.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = GaitTuningParams;
    a(field("cycle_time", &P::cycle_time_s).unit("s").optional().flag("--cycle-time")
          .doc("bounds of gait.cycle_time"));
    a(field("duty_factor", &P::duty_factor).optional().flag("--duty-factor")
          .doc("bounds of gait.duty_factor"));
    a(field("swing_height", &P::swing_height_m).unit("m").optional().flag("--swing-height")
          .doc("bounds of gait.swing_height"));
    a(field("body_height", &P::body_height_m).unit("m").optional().flag("--body-height")
          .doc("bounds of gait.body_height"));
    a(field("sway_slack", &P::sway_slack_m).unit("m").optional().flag("--sway-slack")
          .doc("bounds of gait.sway_slack (the sway's amplitude)"));
    a(field("sway_spread", &P::sway_spread).optional().flag("--sway-spread")
          .doc("bounds of gait.sway_spread (the sway's timing)"));
    a(field("step_length", &P::step_length_m).unit("m").optional().flag("--step-length")
          .doc("bounds of gait.step_length (the stride; not given: not tuned)"));
    a(field("walk_steps", &P::walk_steps).in(1, 1000).optional().flag("--walk-steps")
          .doc("crab steps of each world walked"));
    a(field("max_evaluations", &P::max_evaluations).in(1, 1e9).expect("a positive integer")
          .optional().flag("--max-evals").doc("objective evaluations"));
    a(field("max_mean_slip", &P::max_mean_slip_m).unit("m").positive().optional()
          .flag("--max-slip").doc("mean slip per stance allowed under MuJoCo"));
    a(field("servo_margin", &P::servo_margin).interval(0.0, 0.5, false, true).noun("a fraction")
          .optional().flag("--servo-margin")
          .doc("share of the servos' speed and torque the tuning walks keep in reserve"));
    a(field("steady_slip", &P::steady_slip).optional().flag("--steady-slip")
          .doc("the slip constraint over the steady walk's stances (each foot's first and last left out)"));
    a(field("unloading_window", &P::unloading_window_s).unit("s").positive().optional()
          .doc("a stance foot may leave the floor this long before its lift-off"));
    a(field("holdout", &P::holdout_fraction).interval(0.0, 1.0, false, true).noun("a fraction")
          .optional().flag("--holdout").doc("share of the worlds held out"));
    a(field("perturbed_copies", &P::perturbed_copies).in(0, 20).optional()
          .flag("--perturbed-copies").doc("perturbed copies of each tuning world"));
    a(field("perturbation", &P::perturbation_m).unit("m").in(0.0, 1.0).noun("a length").optional()
          .flag("--perturbation").doc("their start, goal and obstacles moved by up to this"));
    a(field("algorithm", &P::algorithm).optional().flag("--algorithm")
          .doc("GLOBAL+LOCAL, GLOBAL or LOCAL (constrained; GLOBAL CYCLE_SEARCH or NLopt's)"));
    a(field("screen_shapes", &P::screen_shapes).in(1, 4096).optional().flag("--screen-shapes")
          .doc("gait shapes the cycle search screens for their servo-limited cycle"));
    a(field("seed", &P::seed).optional().flag("--seed")
          .doc("seed of the split, the perturbed copies and NLopt"));
    a(field("jobs", &P::jobs).in(1, 256).optional().flag("--jobs")
          .doc("threads walking worlds in parallel"));
  }
};

/// Throws ParamError keyed by the field (the Describe keys: "cycle_time",
/// "duty_factor", "walk_steps", ...) for values out of range or min >= max.
void validate(const GaitTuningParams& params);

/// One world as the tuner walks it: its planned path, cut into crab steps of
/// the gait's step length (walkStepLength: the world's r unless the gait
/// states one), of which the first max_steps are walked (walkPlanOf).
struct TuningWalk {
  std::vector<Eigen::Vector2d> path_W;  // the planner's path
  double step_r_m = 0.02;               // the scenario's r [m]
  double goal_tolerance_m = 0.02;
  int max_steps = 8;
};
/// The walk plan of `walk` with `robot`'s step length: the first max_steps
/// crab steps, the goal at the last one's end (no steps: an empty plan).
WalkPlan walkPlanOf(const TuningWalk& walk, const RobotDescription& robot);

/// One world walked (walk_steps crab steps) with one gait.
struct GaitWorldOutcome {
  bool valid = true;            // the gait passes validate(robot); otherwise nothing was walked
  bool beyond_reach = false;    // checkReach failed: nothing walked
  double speed_m_s = 0.0;       // crab steps' length / the walk's duration
  double min_margin_m = 0.0;    // kinematic static stability margin (NaN: not walked)
  double speed_ratio = 0.0;     // planned peak joint speed / its servo's max_speed
  double torque_ratio = 0.0;    // quasi-static peak torque / max_torque
  bool physics = false;         // walked under MuJoCo (only a kinematically feasible gait)
  bool fell = false;
  int stance_contact_losses = 0;
  double loss_lead_s = 0.0;     // PhysicsReport::stance_contact_loss_lead_s (inf: never lifted)
  double mean_slip_m = 0.0;
  /// The mean slip of the steady stances (each foot's first and last left
  /// out); NaN when the walk has none (it is then mean_slip_m's constraint).
  double steady_slip_m = 0.0;
  double min_contact_margin_m = 0.0;
  /// The constraints' largest normalised violation (<= 0: every one held).
  double constraint = 0.0;
};

/// A set of worlds walked with one gait.
struct GaitSetStats {
  int worlds = 0;
  double speed_m_s = 0.0;          // mean over the worlds
  double min_margin_m = 0.0;       // smallest (NaN when some world was not walked)
  double speed_ratio = 0.0;        // largest
  double torque_ratio = 0.0;       // largest
  int beyond_reach = 0;
  int invalid = 0;                 // gaits the robot file would refuse
  int physics_walks = 0;
  int falls = 0;
  int stance_contact_losses = 0;   // over the worlds
  double loss_lead_s = 0.0;        // largest
  double mean_slip_m = 0.0;        // mean over the worlds walked under MuJoCo
  double max_mean_slip_m = 0.0;    // the worst world's mean slip
  double steady_slip_m = 0.0;      // mean over the worlds of the steady stances' (NaN: none)
  double max_steady_slip_m = 0.0;  // the worst world's
  double min_contact_margin_m = 0.0;
  double constraint = 0.0;         // largest over the worlds
  bool feasible() const { return worlds > 0 && constraint <= 0.0; }
};

struct GaitTuningResult {
  GaitParams start, tuned;
  double standing_height_m = 0.0;  // the body height of a gait that states none (walkBodyHeight)
  /// The worlds' r, the step length of a gait that states none; none when
  /// the worlds' r differ (each world then walks its own).
  std::optional<double> worlds_step_r_m;
  GaitSetStats training_start, training_tuned;  // the objective's worlds
  GaitSetStats holdout_start, holdout_tuned;    // held out
  std::vector<std::string> training, holdout;   // world names
  int evaluations = 0;
  int replayed = 0;
  std::vector<std::string> stages;
  std::vector<std::string> warnings;
  int ranks = 1;
  int jobs = 1;
  double compute_s = 0.0;          // wall time of the evaluations computed (not replayed)
  double evaluations_per_s = 0.0;  // computed evaluations / compute_s (NaN: none computed)
  bool kept_start = false;         // nothing feasible and faster was found: the start is kept
};

/// Everything that changes the result (worlds as parsed, robot, physics,
/// parameters but `jobs`), for the checkpoint's fingerprint.
std::string gaitTuningJob(const std::vector<tune::TuningWorld>& worlds,
                          const RobotDescription& robot, const physics::PhysicsParams& physics,
                          const GaitTuningParams& params);

/// Plans every world once (its own planner section), walks the first
/// walk_steps crab steps of each with candidate gaits. Throws ParamError for
/// invalid params, no worlds, a start gait outside the bounds, more MPI ranks
/// than tuning worlds; io::InputError for a world whose plan has no crab step.
GaitTuningResult tuneGait(const std::vector<tune::TuningWorld>& worlds,
                          const RobotDescription& robot, const physics::PhysicsParams& physics,
                          const GaitTuningParams& params, tune::EvaluationJournal* journal,
                          const tune::ProgressCallback& progress = nullptr);

/// The worlds walked with one gait (threads and MPI ranks).
std::vector<GaitWorldOutcome> walkWorlds(const std::vector<TuningWalk>& walks,
                                         const RobotDescription& robot,
                                         const physics::PhysicsParams& physics,
                                         const GaitTuningParams& params, int jobs);
GaitSetStats summarize(const std::vector<GaitWorldOutcome>& outcomes);

/// The shortest cycle time [s] at which each shape's planned joint speeds fit
/// the servos on every walk (docs/commands/walk.md#servos: the speeds scale
/// as 1/T), without walking: +inf for a shape beyond reach, beyond the
/// servos' torque or refused by the robot file's rules at any cycle. A
/// shape is a point of the tuner's six values, or seven with the step
/// length (its cycle time is ignored; each walk is cut at the shape's step
/// length); shapes and walks are dealt over threads and MPI ranks.
/// With `servo_margin` m the shape must keep (1 - m) of the servos: its
/// cycle is the one at which the peak is (1 - m) max_speed.
std::vector<double> servoCycles(const std::vector<std::vector<double>>& shapes,
                                const std::vector<TuningWalk>& walks, const RobotDescription& robot,
                                int jobs, double servo_margin = 0.0);

/// The robot file's shape (x, index 0) and count - 1 more from a Halton
/// design (bases 2, 3, 5, 7, 11 and, with a seventh value, the step length,
/// 13, shifted by a draw from `seed`) in the bounds of values 1..5 (or 1..6);
/// every point's cycle time is x's.
std::vector<std::vector<double>> shapeDesign(const std::vector<double>& x,
                                             const std::vector<double>& lower,
                                             const std::vector<double>& upper, int count,
                                             std::uint64_t seed);

/// A shape's servo-limited cycle (servoCycles of one shape, on the tuning walks).
using ServoCycleOf = std::function<double(const std::vector<double>&)>;

/// kCycleSearch's search, given the shapes and their servo-limited cycles
/// (servoCycles): `budget / 3` (1 to 5) shapes are walked at one probe
/// cycle (where the fastest shape's servo limit and `start_cycle_s` meet
/// halfway, geometrically), one from the middle of each of as many equal
/// strata (by servo cycle) of the shapes within their servos there. The best
/// probe's cycle is bracketed between a feasible and an infeasible one (its
/// servo limit or the start's cycle) and narrowed by regula falsi in 1/T
/// aiming 5 % inside the constraints (the slip's normalised violation is
/// close to linear in 1/T), a bisection after a step that did not halve it,
/// until the bracket is 1 % wide; each other probed shape is walked once at
/// the best cycle (searched down where it holds). Then coordinate moves of
/// the best shape (15 % of each value's range, halved after a round without
/// gain down to 2 %) are walked 3 % faster than the best cycle (or at their
/// servo limit) and searched down where they hold, until the budget is spent.
/// With a seventh value (the step length L) the speed is L / T, not 1 / T:
/// every cycle above is then one at shapes[0]'s step length L0, the cycle
/// T L0 / L of the same speed (each shape walked at that cycle's T), and the
/// coordinate moves include the step length. Returns the stage's outcome in words.
std::string cycleSearch(const std::vector<std::vector<double>>& shapes,
                        const std::vector<double>& servo_cycle_s, const std::vector<double>& lower,
                        const std::vector<double>& upper, double start_cycle_s, int budget,
                        const tune::StageEvaluator& evaluate, const ServoCycleOf& servo_cycle);

/// What `tune gait` prints: the run with its parameters (Ceres'
/// Solver::Summary manner: the library's words and JSON).
struct GaitTuningSummary {
  GaitTuningResult result;
  GaitTuningParams params;
  std::string robot_source;  // "built-in: ..." or the file
  std::optional<std::string> out;  // the tuned robot file written; none without --out

  std::string briefReport() const;  ///< the first line, without '\n'
  std::string fullReport() const;   ///< every line, each ending in '\n'
  /// {"start", "tuned" (each {"gait", "speed", "constraints"} on the held-out
  /// worlds), "training", "speedup", "feasible", "evaluations", ...}
  /// (docs/schemas/tune-gait.schema.json).
  nlohmann::json toJson() const;
  /// `tune gait --json` (toJson).
  static io::OutputFormat outputFormat();
};

/// The best evaluation so far in words, for the progress line.
std::string gaitBestReport(const tune::Evaluation& best, bool feasible);

/// The robot file `robot_yaml` (its text, as read) with the gait section's
/// tuned keys (duty_factor, swing_height, cycle_time, sway_slack, sway_spread,
/// and body_height and step_length when `gait` states them) set to `gait`'s; every other key
/// and section kept. Throws io::InputError naming `source` for text that is
/// not a robot file with a gait section.
std::string tunedRobotYaml(const std::string& robot_yaml, const std::string& source,
                           const GaitParams& gait);

}  // namespace quadtrack::gaittune
