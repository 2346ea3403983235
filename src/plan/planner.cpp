#include "quadtrack/plan/planner.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "quadtrack/common/param_error.hpp"
#include "src/plan/methods.hpp"

namespace quadtrack {

const char* methodName(PlannerMethod method) { return fields::nameOf(method); }

std::optional<PlannerMethod> parseMethod(const std::string& name) {
  return fields::parseName<PlannerMethod>(name);
}

std::string methodNames() { return fields::joinNames<PlannerMethod>(); }

const char* potentialName(NavigationPotential potential) { return fields::nameOf(potential); }

void validate(const EscapeParams& e) {
  const fields::Path planner(kPlannerSection);
  fields::validate(e, fields::Path(planner, fields::keyOf(&PlannerParams::escape)));
}

void validate(const NavigationParams& n) {
  const fields::Path planner(kPlannerSection);
  fields::validate(n, fields::Path(planner, fields::keyOf(&PlannerParams::navigation)));
}

void validate(const PlannerParams& params) { fields::validate(params, kPlannerSection); }

const char* statusName(PlanStatus status) { return fields::nameOf(status); }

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
    if (!outside) result.collided_obstacle = obstacleEntered(field, p);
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
      finish(classifyCriticalPoint(sample.hessian, &result.critical_eigenvalues.emplace()), i);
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
