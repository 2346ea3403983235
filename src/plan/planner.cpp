#include "quadtrack/plan/planner.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "quadtrack/common/param_error.hpp"
#include "src/plan/methods.hpp"

namespace quadtrack {

namespace {

void requireIntIn(const char* key, long value, long lo, long hi) {
  if (value < lo || value > hi)
    throw ParamError(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                     std::to_string(value));
}

}  // namespace

const char* methodName(PlannerMethod method) {
  switch (method) {
    case PlannerMethod::kGradient: return "gradient";
    case PlannerMethod::kEscape: return "escape";
    case PlannerMethod::kNavigation: return "navigation";
  }
  return "unknown";
}

std::optional<PlannerMethod> parseMethod(const std::string& name) {
  for (PlannerMethod m :
       {PlannerMethod::kGradient, PlannerMethod::kEscape, PlannerMethod::kNavigation})
    if (name == methodName(m)) return m;
  return std::nullopt;
}

std::string methodNames() {
  return std::string(methodName(PlannerMethod::kGradient)) + ", " +
         methodName(PlannerMethod::kEscape) + ", " + methodName(PlannerMethod::kNavigation);
}

const char* potentialName(NavigationPotential potential) {
  switch (potential) {
    case NavigationPotential::kNone: return "none";
    case NavigationPotential::kSphereWorld: return "sphere_world";
    case NavigationPotential::kHarmonicGrid: return "harmonic_grid";
  }
  return "unknown";
}

void validate(const EscapeParams& e) {
  requireIntIn("planner.escape.max_escapes", e.max_escapes, 0, 10000);
  requireIntIn("planner.escape.stall_window", e.stall_window, 10, 1000000);
  if (!(e.stall_progress > 0.0 && e.stall_progress < 1.0))
    throw ParamError("planner.escape.stall_progress", "a fraction in (0, 1)",
                     formatNumber(e.stall_progress));
  requireIntIn("planner.escape.walk_steps", e.walk_steps, 1, 1000000);
  requireNonNegative("planner.escape.walk_clearance", e.walk_clearance_m);
}

void validate(const NavigationParams& n) {
  if (!(n.kappa == 0.0 || (n.kappa >= 1.0 && n.kappa <= kMaxKappa)))
    throw ParamError("planner.navigation.kappa",
                     "0 (automatic) or a value in [1, " + formatNumber(kMaxKappa) + "]",
                     formatNumber(n.kappa));
  requireNonNegative("planner.navigation.inflation", n.inflation_m);
  requirePositive("planner.navigation.margin", n.margin_m);
  if (!(n.grid_cell_m >= 0.005 && n.grid_cell_m <= 1.0))
    throw ParamError("planner.navigation.grid_cell", "a cell in [0.005, 1] m",
                     formatNumber(n.grid_cell_m));
}

void validate(const PlannerParams& params) {
  requirePositive("planner.alpha", params.alpha);
  requirePositive("planner.epsilon", params.epsilon);
  if (params.max_iterations < 1 || params.max_iterations > kMaxPlannerIterations)
    throw ParamError("planner.max_iterations",
                     "an integer in [1, " + std::to_string(kMaxPlannerIterations) + "]",
                     std::to_string(params.max_iterations));
  requirePositive("planner.goal_tolerance", params.goal_tolerance_m);
  requirePositive("planner.max_step", params.max_step_m);
  validate(params.escape);
  validate(params.navigation);
}

const char* statusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kReached: return "reached";
    case PlanStatus::kLocalMinimum: return "local_minimum";
    case PlanStatus::kSaddle: return "saddle";
    case PlanStatus::kMaximum: return "maximum";
    case PlanStatus::kCollision: return "collision";
    case PlanStatus::kMaxIterations: return "max_iterations";
    case PlanStatus::kStalled: return "stalled";
  }
  return "unknown";
}

PlanStatus classifyCriticalPoint(const Eigen::Matrix2d& hessian, Eigen::Vector2d* eigenvalues) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(hessian,
                                                              Eigen::EigenvaluesOnly);
  const Eigen::Vector2d lambda = solver.eigenvalues();
  if (eigenvalues != nullptr) *eigenvalues = lambda;
  // An eigenvalue within rounding of zero (e.g. the conic Hessian's
  // (k / rho)(I - n n^T) along n) counts as zero, not as its noisy sign.
  const double zero = 1e-9 * lambda.cwiseAbs().maxCoeff();
  if (lambda(0) > zero) return PlanStatus::kLocalMinimum;
  if (lambda(1) < -zero) return PlanStatus::kMaximum;
  return PlanStatus::kSaddle;
}

PlanResult plan(const PotentialField& field, const PlannerParams& params,
                const Eigen::Vector2d& start_W) {
  validate(params);
  requireFinite("start[0]", start_W.x());
  requireFinite("start[1]", start_W.y());
  switch (params.method) {
    case PlannerMethod::kGradient: return detail::planGradient(field, params, start_W);
    case PlannerMethod::kEscape: return detail::planEscape(field, params, start_W);
    case PlannerMethod::kNavigation: return detail::planNavigation(field, params, start_W);
  }
  return detail::planGradient(field, params, start_W);
}

namespace detail {

void takeDescentStep(const PlannerParams& params, const Eigen::Vector2d& grad, double grad_norm,
                     Eigen::Vector2d* p, PlanResult* result) {
  double step_length = params.alpha * grad_norm;
  double scale = params.alpha;
  if (step_length > params.max_step_m) {
    scale = params.max_step_m / grad_norm;
    step_length = params.max_step_m;
  }
  *p -= scale * grad;
  result->path_W.push_back(*p);
  result->path_length_m += step_length;
}

PlanResult planGradient(const PotentialField& field, const PlannerParams& params,
                        const Eigen::Vector2d& start_W) {
  PlanResult result;
  result.path_W.reserve(static_cast<std::size_t>(params.max_iterations) + 1);
  result.path_W.push_back(start_W);

  Eigen::Vector2d p = start_W;
  Eigen::Vector2d grad;
  double clearance = std::numeric_limits<double>::infinity();
  bool outside = field.gradient(p, &grad, &clearance);
  result.min_clearance_m = clearance;

  const auto finish = [&](PlanStatus status, int iterations) {
    result.status = status;
    result.iterations = iterations;
    result.final_position_W = p;
    result.final_distance_m = (p - field.goal()).norm();
    result.final_gradient_norm = outside ? grad.norm() : 0.0;
    if (!outside) result.collided_obstacle = field.obstacleContaining(p);
    // Give back the untouched part of the max_iterations reservation.
    result.path_W.shrink_to_fit();
  };

  if (!outside) {
    finish(PlanStatus::kCollision, 0);
    return result;
  }
  for (int i = 0; i < params.max_iterations; ++i) {
    if ((p - field.goal()).norm() <= params.goal_tolerance_m) {
      finish(PlanStatus::kReached, i);
      return result;
    }
    const double grad_norm = grad.norm();
    if (grad_norm <= params.epsilon) {
      const FieldSample sample = field.evaluate(p);
      finish(classifyCriticalPoint(sample.hessian, &result.critical_eigenvalues), i);
      return result;
    }
    takeDescentStep(params, grad, grad_norm, &p, &result);
    outside = field.gradient(p, &grad, &clearance);
    result.min_clearance_m = std::min(result.min_clearance_m, clearance);
    if (!outside) {
      finish(PlanStatus::kCollision, i + 1);
      return result;
    }
  }
  finish(PlanStatus::kMaxIterations, params.max_iterations);
  return result;
}

}  // namespace detail

}  // namespace quadtrack
