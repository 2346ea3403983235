#include "quadtrack/field/potential_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

void validate(const FieldParams& params) { fields::validate(params, kPlannerSection); }

const char* repulsionName(Repulsion repulsion) { return fields::nameOf(repulsion); }

PotentialField::PotentialField(const FieldParams& params, const Eigen::Vector2d& goal_W,
                               std::vector<CircleObstacle> obstacles)
    : params_(params), goal_W_(goal_W), obstacles_(std::move(obstacles)) {
  validate(params_);
  const fields::Path goal(kGoalKey);
  for (std::size_t k = 0; k < 2; ++k)
    if (!(std::abs(goal_W_(static_cast<Eigen::Index>(k))) <= kMaxCoordinate_m))
      requireCoordinate(fields::Path(goal, k).str(), goal_W_(static_cast<Eigen::Index>(k)));
  if (obstacles_.size() > kMaxObstacles)
    throw ParamError(kObstaclesKey, kObstacleCountText, std::to_string(obstacles_.size()));
  const fields::Path listed(kObstaclesKey);
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    fields::validate(obstacles_[i], fields::Path(listed, i));
}

namespace {

// Eq. (6)/(7) and the Hessian: zeta*I inside d*_goal, the conic part's
// d*zeta (I - n n^T)/|p - g| beyond.
template <bool kWithHessian>
void addAttractive(const FieldParams& fp, const Eigen::Vector2d& goal, const Eigen::Vector2d& p,
                   double* value, Eigen::Vector2d* grad, Eigen::Matrix2d* hess) {
  const Eigen::Vector2d diff = p - goal;
  const double dist = diff.norm();
  if (dist <= fp.d_goal_star_m) {
    *value += 0.5 * fp.zeta * dist * dist;
    *grad += fp.zeta * diff;
    if constexpr (kWithHessian) *hess += fp.zeta * Eigen::Matrix2d::Identity();
  } else {
    const double k = fp.d_goal_star_m * fp.zeta;
    *value += k * dist - 0.5 * fp.zeta * fp.d_goal_star_m * fp.d_goal_star_m;
    const Eigen::Vector2d n = diff / dist;
    *grad += k * n;
    if constexpr (kWithHessian)
      *hess += (k / dist) * (Eigen::Matrix2d::Identity() - n * n.transpose());
  }
}

// Ge and Cui's U = f(d) g(p) with g = rho_g^n, rho_g = |p - goal|:
// grad = g f'(d) n + f grad g, Hessian = g (f'' n n^T + f'/rho (I - n n^T))
// + f' (n grad g^T + grad g n^T) + f H_g, grad g = n_g rho_g^(n-2) (p - goal),
// H_g = n_g rho_g^(n-2) (I + (n_g - 2) u u^T) with u = (p - goal) / rho_g.
// At the goal itself g = 0 and its derivatives are taken as 0 (n_g > 1) or,
// for n_g = 2, H_g = 2 I; the planner stops within its tolerance before that.
template <bool kWithHessian>
void addGeCuiFactor(const FieldParams& fp, const Eigen::Vector2d& goal, const Eigen::Vector2d& p,
                    double f, double df, const Eigen::Vector2d& n, double rho, double inv_d,
                    double s, double* value, Eigen::Vector2d* grad, Eigen::Matrix2d* hess) {
  const double ng = fp.ge_cui_n;
  const Eigen::Vector2d dg = p - goal;
  const double rg = dg.norm();
  Eigen::Vector2d grad_g = Eigen::Vector2d::Zero();
  Eigen::Matrix2d hess_g = Eigen::Matrix2d::Zero();
  double g = 0.0;
  if (rg > 0.0) {
    g = std::pow(rg, ng);
    const double c = ng * g / (rg * rg);  // n_g rho_g^(n_g - 2)
    grad_g = c * dg;
    if constexpr (kWithHessian) {
      const Eigen::Vector2d u = dg / rg;
      hess_g = c * (Eigen::Matrix2d::Identity() + (ng - 2.0) * u * u.transpose());
    }
  } else if (ng == 2.0) {
    hess_g = 2.0 * Eigen::Matrix2d::Identity();
  }
  *value += f * g;
  *grad += (g * df) * n + f * grad_g;
  if constexpr (kWithHessian) {
    const double d2f = fp.eta * inv_d * inv_d * (inv_d * inv_d + 2.0 * s * inv_d);
    const Eigen::Matrix2d nn = n * n.transpose();
    *hess += g * (d2f * nn + (df / rho) * (Eigen::Matrix2d::Identity() - nn)) +
             df * (n * grad_g.transpose() + grad_g * n.transpose()) + f * hess_g;
  }
}

// Eq. (3)/(4) for one obstacle with f(d) = eta/2 (1/d - 1/Q*)^2:
// grad = f'(d) n, Hessian = f''(d) n n^T + f'(d) (I - n n^T)/rho, with n = (p-c)/rho.
// Returns false when p is inside the obstacle or touches it (d <= kContactDistance_m).
// `min_distance` is lowered to d (the boundary distance) in every case.
template <bool kWithHessian>
bool addRepulsive(const FieldParams& fp, const CircleObstacle& obstacle, const Eigen::Vector2d& p,
                  const Eigen::Vector2d& goal, double* value, Eigen::Vector2d* grad,
                  Eigen::Matrix2d* hess, double* min_distance) {
  const Eigen::Vector2d diff = p - obstacle.center_W;
  const double rho = diff.norm();
  const double d = rho - obstacle.radius_m;
  *min_distance = std::min(*min_distance, d);
  if (!(d > kContactDistance_m)) return false;
  if (d > fp.q_star_m) return true;
  const double inv_d = 1.0 / d;
  const double s = inv_d - 1.0 / fp.q_star_m;  // >= 0 within Q*
  const double df = -fp.eta * s * inv_d * inv_d;  // eq. (4): eta (1/Q* - 1/d) / d^2
  const Eigen::Vector2d n = diff / rho;
  if (fp.repulsion == Repulsion::kGeCui) {
    addGeCuiFactor<kWithHessian>(fp, goal, p, 0.5 * fp.eta * s * s, df, n, rho, inv_d, s, value,
                                 grad, hess);
    return true;
  }
  *value += 0.5 * fp.eta * s * s;
  *grad += df * n;
  if constexpr (kWithHessian) {
    const double d2f = fp.eta * inv_d * inv_d * (inv_d * inv_d + 2.0 * s * inv_d);
    const Eigen::Matrix2d nn = n * n.transpose();
    *hess += d2f * nn + (df / rho) * (Eigen::Matrix2d::Identity() - nn);
  }
  return true;
}

}  // namespace

FieldSample PotentialField::evaluate(const Eigen::Vector2d& p_W) const {
  FieldSample sample;
  double min_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    if (!addRepulsive<true>(params_, obstacles_[i], p_W, goal_W_, &sample.value, &sample.gradient,
                            &sample.hessian, &min_distance)) {
      return FieldSample{false, static_cast<int>(i), 0.0, Eigen::Vector2d::Zero(),
                         Eigen::Matrix2d::Zero()};
    }
  }
  addAttractive<true>(params_, goal_W_, p_W, &sample.value, &sample.gradient, &sample.hessian);
  return sample;
}

bool PotentialField::gradient(const Eigen::Vector2d& p_W, Eigen::Vector2d* gradient,
                              double* clearance) const {
  // The value is accumulated too: it costs one multiply-add per obstacle and
  // keeps one code path for value, gradient and Hessian.
  double value = 0.0;
  double min_distance = std::numeric_limits<double>::infinity();
  Eigen::Vector2d grad = Eigen::Vector2d::Zero();
  bool outside = true;
  for (const CircleObstacle& obstacle : obstacles_) {
    // After a contact, the remaining obstacles still lower min_distance.
    if (!addRepulsive<false>(params_, obstacle, p_W, goal_W_, &value, &grad, nullptr,
                             &min_distance))
      outside = false;
  }
  if (clearance != nullptr) *clearance = min_distance;
  if (!outside) return false;
  addAttractive<false>(params_, goal_W_, p_W, &value, &grad, nullptr);
  *gradient = grad;
  return true;
}

double PotentialField::clearance(const Eigen::Vector2d& p_W) const {
  double best = std::numeric_limits<double>::infinity();
  for (const CircleObstacle& obstacle : obstacles_)
    best = std::min(best, (p_W - obstacle.center_W).norm() - obstacle.radius_m);
  return best;
}

std::optional<int> PotentialField::obstacleContaining(const Eigen::Vector2d& p_W) const {
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    if (!((p_W - obstacles_[i].center_W).norm() - obstacles_[i].radius_m > kContactDistance_m))
      return static_cast<int>(i);
  }
  return std::nullopt;
}

}  // namespace quadtrack
