// `escape`: eq. (8)'s descent, with random walks out of its stalls
// (Barraquand and Latombe's randomized path planner, simplified: one walk per
// stall, longer each time the same trap is met again).

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "src/plan/methods.hpp"

namespace quadtrack::detail {

namespace {

constexpr int kWalkTries = 16;  // directions drawn for one walk step before it stays put
constexpr double kTurn_rad = M_PI / 6.0;  // largest turn of the walk's heading in one step

// A uniform double in [0, 1) from 53 random bits: the same on every standard
// library (std::uniform_real_distribution is not specified bit for bit).
double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Smallest distance from the segment [a, b] to an obstacle boundary [m].
double segmentClearance(const PotentialField& field, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  for (const CircleObstacle& o : field.obstacles()) {
    const double t = len2 > 0.0 ? std::clamp((o.center_W - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * ab - o.center_W).norm() - o.radius_m);
  }
  return best;
}

}  // namespace

void finishPlan(const PotentialField& field, PlanStatus status, PlanResult* r) {
  const Eigen::Vector2d p = r->path_W.back();
  r->status = status;
  r->iterations = static_cast<int>(r->path_W.size()) - 1;
  r->final_position_W = p;
  r->final_distance_m = (p - field.goal()).norm();
  Eigen::Vector2d grad;
  if (field.gradient(p, &grad)) {
    r->final_gradient_norm = grad.norm();
  } else {
    r->final_gradient_norm = 0.0;
    r->collided_obstacle = obstacleEntered(field, p);
  }
}

PlanResult planEscape(const PotentialField& field, const PlannerParams& params,
                      const Eigen::Vector2d& start_W) {
  const EscapeParams& e = params.escape;
  std::mt19937_64 rng(e.seed);
  PlanResult result;
  result.method = PlannerMethod::kEscape;
  result.path_W.push_back(start_W);

  Eigen::Vector2d p = start_W;
  Eigen::Vector2d grad;
  double clearance = 0.0;
  bool outside = field.gradient(p, &grad, &clearance);
  result.min_clearance_m = clearance;
  if (!outside) {
    finishPlan(field, PlanStatus::kCollision, &result);
    return result;
  }
  std::vector<Eigen::Vector2d> stalls;  // also the virtual obstacles
  const auto descentGradient = [&](const Eigen::Vector2d& q, Eigen::Vector2d* g, double* c) {
    return field.gradient(q, g, c);
  };
  const auto distance = [&] { return (p - field.goal()).norm(); };
  double last_side = 1.0;
  int anchor_iteration = 0;          // start of the current progress window
  double anchor_distance = distance();
  double best_distance = anchor_distance;

  int iteration = 0;
  while (iteration < params.max_iterations) {
    const double dist = distance();
    if (dist <= params.goal_tolerance_m) {
      finishPlan(field, PlanStatus::kReached, &result);
      return result;
    }
    best_distance = std::min(best_distance, dist);
    const double grad_norm = grad.norm();
    const bool critical = grad_norm <= params.epsilon;
    bool no_progress = false;
    if (iteration - anchor_iteration >= e.stall_window) {
      no_progress = best_distance > anchor_distance * (1.0 - e.stall_progress);
      anchor_iteration = iteration;
      anchor_distance = best_distance;
    }
    if (critical || no_progress) {
      // With FIRAS, a stall in clear sight of the goal is U's own minimum
      // pushed off the goal by the repulsion of a nearby obstacle: no walk
      // leads to another basin, so it is reported as the descent's end.
      const bool in_sight = field.params().repulsion == Repulsion::kFiras &&
                            segmentClearance(field, p, field.goal()) >= e.walk_clearance_m;
      if (result.escapes >= e.max_escapes || in_sight) {
        PlanStatus status = PlanStatus::kStalled;
        if (critical)
          status = classifyCriticalPoint(field.evaluate(p).hessian, &result.critical_eigenvalues.emplace());
        finishPlan(field, status, &result);
        result.final_gradient_norm = grad_norm;
        return result;
      }
      int again = 0;
      for (const Eigen::Vector2d& s : stalls)
        if ((s - p).norm() <= kSameStallRadius_m) ++again;
      stalls.push_back(p);
      ++result.escapes;
      // Sideways to the goal direction, one side then the other, each pair of
      // walks twice as long as the last.
      const long steps = static_cast<long>(e.walk_steps) << std::min(again / 2, e.max_doublings);
      const Eigen::Vector2d to_goal = field.goal() - p;
      // A persistent walk: one drawn heading, turned by up to kTurn_rad a
      // step, drawn afresh when the way is blocked.
      double side = unit(rng) < 0.5 ? 1.0 : -1.0;
      if (again % 2 == 1) side = -last_side;
      last_side = side;
      double heading = std::atan2(to_goal.y(), to_goal.x()) + side * 0.5 * M_PI;
      for (long k = 0; k < steps && iteration < params.max_iterations; ++k) {
        // A step may not come nearer an obstacle than walk_clearance, nor
        // nearer than the walk already is when it started closer.
        const double floor_m = std::min(e.walk_clearance_m, field.clearance(p));
        for (int t = 0; t < kWalkTries; ++t) {
          const double angle = t == 0 ? heading + kTurn_rad * (2.0 * unit(rng) - 1.0)
                                      : 2.0 * M_PI * unit(rng);
          const Eigen::Vector2d q =
              p + params.max_step_m * Eigen::Vector2d(std::cos(angle), std::sin(angle));
          const double c = field.clearance(q);
          if (c >= floor_m && c > kContactDistance_m) {
            heading = angle;
            p = q;
            result.path_W.push_back(p);
            result.path_length_m += params.max_step_m;
            result.min_clearance_m = std::min(result.min_clearance_m, c);
            ++iteration;
            break;
          }
        }
        if ((p - field.goal()).norm() <= params.goal_tolerance_m) break;
      }
      outside = descentGradient(p, &grad, &clearance);
      if (!outside) {  // not reached: walk steps keep out of obstacles
        finishPlan(field, PlanStatus::kCollision, &result);
        return result;
      }
      anchor_iteration = iteration;
      anchor_distance = best_distance = distance();
      continue;
    }
    takeDescentStep(params, grad, grad_norm, &p, &result);
    ++iteration;
    outside = descentGradient(p, &grad, &clearance);
    result.min_clearance_m = std::min(result.min_clearance_m, clearance);
    if (!outside) {
      finishPlan(field, PlanStatus::kCollision, &result);
      return result;
    }
  }
  finishPlan(field, PlanStatus::kMaxIterations, &result);
  return result;
}

}  // namespace quadtrack::detail
