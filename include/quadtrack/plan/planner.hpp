#pragma once
// Gradient descent on the potential field, eq. (8), with the loop condition the
// paper meant (descend while |grad U| > epsilon; the paper writes '<').

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "quadtrack/field/potential_field.hpp"

namespace quadtrack {

struct PlannerParams {
  double alpha = 0.01;            // step gain of eq. (8): step = alpha grad U
  double epsilon = 1.0e-3;        // critical-point threshold on |grad U|
  int max_iterations = 200000;    // descent steps before giving up
  double goal_tolerance_m = 0.01; // reached when |p - goal| <= this [m]
  double max_step_m = 0.05;       // steps longer than this are shortened to it [m]
};

/// The path buffer is reserved up front (16 bytes an iteration), so the
/// iteration budget is bounded: 1e7 iterations reserve 160 MB.
constexpr long kMaxPlannerIterations = 10000000;

/// Throws ParamError (keys "planner.alpha", ...) for non-positive or non-finite
/// values and max_iterations outside [1, kMaxPlannerIterations].
void validate(const PlannerParams& params);

enum class PlanStatus { kReached, kLocalMinimum, kSaddle, kMaximum, kCollision, kMaxIterations };

/// The contract's spelling: "reached", "local_minimum", "saddle", "maximum",
/// "collision", "max_iterations".
const char* statusName(PlanStatus status);

/// Type of a critical point from the Hessian's eigenvalues (ascending).
/// Both > 0: local minimum; both < 0: maximum; otherwise (mixed signs, or a zero
/// eigenvalue, where second order cannot decide) saddle. |lambda| <= 1e-9 max|lambda|
/// counts as zero.
PlanStatus classifyCriticalPoint(const Eigen::Matrix2d& hessian, Eigen::Vector2d* eigenvalues);

struct PlanResult {
  PlanStatus status = PlanStatus::kMaxIterations;
  std::vector<Eigen::Vector2d> path_W;  // iterates p_0 (start) ... p_n [m]
  int iterations = 0;                   // descent steps taken, path_W.size() - 1
  double path_length_m = 0.0;           // sum of step lengths
  /// Smallest distance from an iterate to an obstacle boundary [m]; +inf without
  /// obstacles; <= 0 when the last iterate entered an obstacle (status kCollision).
  double min_clearance_m = 0.0;
  Eigen::Vector2d final_position_W = Eigen::Vector2d::Zero();
  double final_distance_m = 0.0;        // |final_position - goal|
  double final_gradient_norm = 0.0;     // |grad U| at the last iterate (0 after a collision)
  int collided_obstacle = -1;           // index, for kCollision
  /// Hessian eigenvalues at a critical point (kLocalMinimum, kSaddle, kMaximum), else NaN.
  Eigen::Vector2d critical_eigenvalues = Eigen::Vector2d::Constant(
      std::numeric_limits<double>::quiet_NaN());

  bool reached() const { return status == PlanStatus::kReached; }
};

/// Runs the exact rule of eq. (8) as corrected: starting at p_0 = start, for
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
