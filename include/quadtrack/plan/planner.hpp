#pragma once
// Gradient descent on the potential field, eq. (8), with the loop condition the
// paper meant (descend while |grad U| > epsilon; the paper writes '<'), and two
// methods that do not stall where it does: `escape` (the same descent, with
// random walks out of its stalls) and `navigation` (a potential without local
// minima: Rimon-Koditschek on sphere worlds, a harmonic grid potential
// otherwise). src/plan/escape.cpp and src/plan/navigation.cpp hold them.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/field/potential_field.hpp"

namespace quadtrack {

enum class PlannerMethod {
  kGradient,    // eq. (8) as corrected: the paper's planner, the default
  kEscape,      // eq. (8) with escapes from its stalls (Barraquand and Latombe's random walks)
  kNavigation,  // a navigation function (Rimon and Koditschek) or a harmonic grid potential
};

inline constexpr std::array<fields::EnumName<PlannerMethod>, 3> kPlannerMethodNames{{
    {PlannerMethod::kGradient, "gradient"},
    {PlannerMethod::kEscape, "escape"},
    {PlannerMethod::kNavigation, "navigation"}}};
constexpr const auto& enumNames(PlannerMethod) { return kPlannerMethodNames; }

/// The YAML spelling: "gradient", "escape", "navigation".
const char* methodName(PlannerMethod method);
/// The method of that name, or nothing.
std::optional<PlannerMethod> parseMethod(const std::string& name);
/// "gradient, escape, navigation": the valid names, for messages.
std::string methodNames();

/// Settings of `escape`. A stall is a critical point (|grad U| <= epsilon, as
/// `gradient` stops) or a window of iterations in which the distance to the
/// goal did not shrink by stall_progress of itself. An escape is a random walk
/// of walk_steps steps of max_step in uniformly drawn directions, each step
/// that would come closer than walk_clearance to an obstacle drawn again; the
/// walk doubles in length each time the descent stalls again within
/// kSameStallRadius_m of an earlier stall. Then the descent resumes. A stall
/// whose straight way to the goal keeps walk_clearance is not escaped: it is
/// U's own minimum, pushed off the goal by the repulsion (FIRAS with an
/// obstacle near the goal; Ge-Cui repulsion has none), and is reported.
struct EscapeParams {
  int max_escapes = 30;             // escapes before the plan gives up, [0, 10000]
  int stall_window = 300;           // iterations, [10, 1e6]
  double stall_progress = 0.01;     // fraction of the distance to the goal, (0, 1)
  int walk_steps = 40;              // steps of the first walk, [1, 1e6]
  double walk_clearance_m = 0.15;   // [m], >= 0
  std::uint64_t seed = 1;           // of the walks' directions
  int max_doublings = 16;           // a repeated walk doubles at most this often, [0, 20]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = EscapeParams;
    a(field("max_escapes", &P::max_escapes).in(0, 10000).optional()
          .doc("escapes before the plan gives up"));
    a(field("stall_window", &P::stall_window).in(10, 1000000).optional()
          .doc("iterations over which the distance to the goal must shrink"));
    a(field("stall_progress", &P::stall_progress).interval(0.0, 1.0, true, true)
          .noun("a fraction").optional()
          .doc("shrinking by less than this fraction of the distance over the window is a stall"));
    a(field("walk_steps", &P::walk_steps).in(1, 1000000).optional()
          .doc("steps of the first random walk (doubled at each repeated stall)"));
    a(field("walk_clearance", &P::walk_clearance_m).unit("m").nonNegative().optional()
          .doc("a walk's step never comes closer than this to an obstacle"));
    a(field("seed", &P::seed).nonNegative().optional().doc("seed of the walks' directions"));
    a(field("max_doublings", &P::max_doublings).in(0, 20).optional()
          .doc("a walk repeated at the same stall doubles in length at most this often"));
  }
};
/// Stalls closer than this to an earlier stall are the same trap [m].
constexpr double kSameStallRadius_m = 0.25;

constexpr double kMaxKappa = 1000.0;

/// Settings of `navigation`. Obstacles are first grown by `inflation` (less
/// when start or goal is nearer: at most half their clearance), so the path
/// keeps that clearance. When the grown discs are disjoint the world is a
/// sphere world: the navigation function phi = gamma / (gamma^kappa +
/// beta)^(1/kappa) (gamma = |p - goal|^2, beta = product of the obstacles'
/// |p - c|^2 - r^2 and of the outer sphere's r0^2 - |p - c0|^2; the outer
/// sphere encloses start, goal and obstacles with `margin` to spare) is
/// descended with normalised steps of max_step. Otherwise a harmonic potential
/// (Laplace's equation, 1 on obstacles and the box border, 0 at the goal) is
/// solved on a grid of grid_cell and descended cell by cell, then shortened.
struct NavigationParams {
  /// 0: chosen automatically: of 2, 3, 4, 6, ..., 96, 128, the one whose
  /// descent reaches the goal by the shortest path (the harmonic grid when
  /// none does); else used as given, in [1, kMaxKappa].
  double kappa = 0.0;
  double inflation_m = 0.15;  // [m], >= 0
  double margin_m = 1.0;      // outer sphere and grid box beyond everything [m], > 0
  double grid_cell_m = 0.1;   // harmonic grid cell [m], in [0.005, 1]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = NavigationParams;
    a(field("kappa", &P::kappa).in(1.0, kMaxKappa).orZero().optional()
          .doc("navigation-function exponent; 0: the best of 2 ... 128"));
    a(field("inflation", &P::inflation_m).unit("m").nonNegative().optional()
          .doc("obstacles grown by this (at most half the start's and goal's clearance)"));
    a(field("margin", &P::margin_m).unit("m").positive().optional()
          .doc("outer sphere and grid box beyond everything"));
    a(field("grid_cell", &P::grid_cell_m).unit("m").in(0.005, 1.0).noun("a cell").optional()
          .doc("harmonic grid cell"));
  }
};
/// Most cells of a harmonic grid; a larger box gets coarser cells.
constexpr long kMaxGridCells = 250000;

/// The path buffer is reserved up front (16 bytes an iteration), so the
/// iteration budget is bounded: 1e7 iterations reserve 160 MB.
constexpr long kMaxPlannerIterations = 10000000;

struct PlannerParams {
  double alpha = 0.01;            // step gain of eq. (8): step = alpha grad U
  double epsilon = 1.0e-3;        // critical-point threshold on |grad U|
  int max_iterations = 200000;    // descent steps before giving up
  double goal_tolerance_m = 0.01; // reached when |p - goal| <= this [m]
  double max_step_m = 0.05;       // steps longer than this are shortened to it [m]
  PlannerMethod method = PlannerMethod::kGradient;
  EscapeParams escape;            // method escape
  NavigationParams navigation;    // method navigation

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = PlannerParams;
    a(field("alpha", &P::alpha).positive().doc("step gain of eq. (8): step = alpha grad U"));
    a(field("epsilon", &P::epsilon).positive()
          .doc("critical-point threshold on |grad U|: the descent stops below it"));
    a(field("max_iterations", &P::max_iterations)
          .in(1, static_cast<double>(kMaxPlannerIterations)).doc("descent steps before giving up"));
    a(field("goal_tolerance", &P::goal_tolerance_m).unit("m").positive()
          .doc("reached when |p - goal| <= this"));
    a(field("max_step", &P::max_step_m).unit("m").positive()
          .doc("longer steps are shortened to this"));
    a(field("method", &P::method).optional()
          .doc("gradient (eq. 8, the paper), escape (random walks out of stalls) or navigation"));
    a(field("escape", &P::escape).optional().doc("settings of method escape"));
    a(field("navigation", &P::navigation).optional().doc("settings of method navigation"));
  }
};

/// Throws ParamError (keys "planner.alpha", ..., "planner.escape.max_escapes",
/// "planner.navigation.kappa", ...) for non-positive or non-finite values,
/// max_iterations outside [1, kMaxPlannerIterations] and method settings out
/// of the ranges written beside them.
void validate(const PlannerParams& params);
void validate(const EscapeParams& params);
void validate(const NavigationParams& params);

/// kStalled: `escape` out of escapes at a stall that is not a critical point
/// (no progress over its window), or `navigation` with no descent to the goal
/// (the goal cannot be reached at the inflated clearance).
enum class PlanStatus {
  kReached, kLocalMinimum, kSaddle, kMaximum, kCollision, kMaxIterations, kStalled
};

inline constexpr std::array<fields::EnumName<PlanStatus>, 7> kPlanStatusNames{{
    {PlanStatus::kReached, "reached"},
    {PlanStatus::kLocalMinimum, "local_minimum"},
    {PlanStatus::kSaddle, "saddle"},
    {PlanStatus::kMaximum, "maximum"},
    {PlanStatus::kCollision, "collision"},
    {PlanStatus::kMaxIterations, "max_iterations"},
    {PlanStatus::kStalled, "stalled"}}};
constexpr const auto& enumNames(PlanStatus) { return kPlanStatusNames; }

/// The contract's spelling: "reached", "local_minimum", "saddle", "maximum",
/// "collision", "max_iterations", "stalled".
const char* statusName(PlanStatus status);

/// Type of a critical point from the Hessian's eigenvalues (ascending).
/// Both > 0: local minimum; both < 0: maximum; otherwise (mixed signs, or a zero
/// eigenvalue, where second order cannot decide) saddle. |lambda| <= 1e-9 max|lambda|
/// counts as zero.
PlanStatus classifyCriticalPoint(const Eigen::Matrix2d& hessian, Eigen::Vector2d* eigenvalues);

/// Which potential `navigation` descended.
enum class NavigationPotential { kNone, kSphereWorld, kHarmonicGrid };
inline constexpr std::array<fields::EnumName<NavigationPotential>, 3> kNavigationPotentialNames{{
    {NavigationPotential::kNone, "none"},
    {NavigationPotential::kSphereWorld, "sphere_world"},
    {NavigationPotential::kHarmonicGrid, "harmonic_grid"}}};
constexpr const auto& enumNames(NavigationPotential) { return kNavigationPotentialNames; }

/// "none", "sphere_world", "harmonic_grid".
const char* potentialName(NavigationPotential potential);

struct PlanResult {
  PlanStatus status = PlanStatus::kMaxIterations;
  PlannerMethod method = PlannerMethod::kGradient;
  int escapes = 0;  // `escape`: random walks taken
  // `navigation`: the potential, its kappa (sphere world; NaN otherwise), the
  // inflation used [m] and the harmonic grid's cell [m] (NaN on a sphere world).
  NavigationPotential potential = NavigationPotential::kNone;
  double kappa = std::numeric_limits<double>::quiet_NaN();
  double inflation_m = std::numeric_limits<double>::quiet_NaN();
  double grid_cell_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<Eigen::Vector2d> path_W;  // iterates p_0 (start) ... p_n [m]
  int iterations = 0;                   // descent steps taken, path_W.size() - 1
  double path_length_m = 0.0;           // sum of step lengths
  /// Smallest distance from an iterate to an obstacle boundary [m]; +inf without
  /// obstacles; <= 0 when the last iterate entered an obstacle (status kCollision).
  double min_clearance_m = 0.0;
  Eigen::Vector2d final_position_W = Eigen::Vector2d::Zero();
  double final_distance_m = 0.0;        // |final_position - goal|
  double final_gradient_norm = 0.0;     // |grad U| at the last iterate (0 after a collision)
  /// The obstacle entered (kCollision); none when no obstacle was entered.
  std::optional<int> collided_obstacle;
  /// Hessian eigenvalues at a critical point (kLocalMinimum, kSaddle, kMaximum);
  /// none when the plan did not end at one.
  std::optional<Eigen::Vector2d> critical_eigenvalues;

  bool reached() const { return status == PlanStatus::kReached; }
};

/// Plans with params.method: `gradient` as below; `escape` and `navigation` as
/// EscapeParams and NavigationParams say (their paths also start at `start`,
/// keep steps <= max_step and end within goal_tolerance when reached).
///
/// `gradient` runs the exact rule of eq. (8) as corrected: starting at p_0 = start, for
/// i = 0 .. max_iterations-1: |p_i - goal| <= goal_tolerance -> reached;
/// |grad U(p_i)| <= epsilon -> critical point classified by the Hessian;
/// otherwise p_{i+1} = p_i - step with step = alpha grad U(p_i) shortened to
/// max_step; p_{i+1} inside an obstacle -> collision (p_{i+1} is kept in the path
/// so the caller sees where). Exhausting the iterations -> max_iterations.
/// A start inside an obstacle is reported as a collision after 0 iterations.
/// Throws ParamError for invalid params or a non-finite start.
/// The path buffer is reserved once (max_iterations + 1): no allocation in the loop.
PlanResult plan(const PotentialField& field, const PlannerParams& params,
                const Eigen::Vector2d& start_W);

}  // namespace quadtrack
