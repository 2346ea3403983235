#include "quadtrack/gait/crab_steps.hpp"

#include <cmath>
#include <string>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

Eigen::Vector3d crabStepOffset(double r_m, double beta_rad) {
  return Eigen::Vector3d(r_m * std::sin(beta_rad), r_m * std::cos(beta_rad), 0.0);
}

Eigen::Vector3d crabStepTarget(const Eigen::Vector3d& p_e0, double r_m, double beta_rad) {
  return p_e0 + crabStepOffset(r_m, beta_rad);
}

Eigen::Vector2d stepDisplacement(double r_m, double beta_rad) {
  return crabStepOffset(r_m, beta_rad).head<2>();
}

namespace {

// Shorter remainders are rounding noise from the arc-length sum, not a step.
constexpr double kMinLastStep_m = 1e-12;

CrabStep makeStep(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const Eigen::Vector2d d = to - from;
  return CrabStep{d.norm(), std::atan2(d.x(), d.y()), from, to};
}

}  // namespace

std::vector<CrabStep> discretizePath(const std::vector<Eigen::Vector2d>& path_W, double r_m) {
  requirePositive("steps.r", r_m);
  for (std::size_t i = 0; i < path_W.size(); ++i) {
    if (!path_W[i].allFinite())
      throw ParamError("path[" + std::to_string(i) + "]", "finite coordinates", "NaN or inf");
  }
  std::vector<CrabStep> steps;
  if (path_W.size() < 2) return steps;

  double total = 0.0;
  for (std::size_t i = 1; i < path_W.size(); ++i) total += (path_W[i] - path_W[i - 1]).norm();
  if (total <= kMinLastStep_m) return steps;
  if (total / r_m > kMaxCrabSteps) {
    throw ParamError("steps.r", "at most 1e7 crab steps along the path (" + formatNumber(total) +
                                    " m long)",
                     "r = " + formatNumber(r_m) + " m, " + formatNumber(total / r_m) + " steps");
  }
  steps.reserve(static_cast<std::size_t>(total / r_m) + 2);

  // Walk the polyline once; targets are j*r (not accumulated) so that rounding
  // does not drift over thousands of steps.
  Eigen::Vector2d last = path_W.front();
  double segment_start_s = 0.0;  // arc length at path_W[seg - 1]
  std::size_t seg = 1;
  for (long j = 1;; ++j) {
    const double target_s = static_cast<double>(j) * r_m;
    if (target_s >= total - kMinLastStep_m) break;
    while (seg < path_W.size()) {
      const double len = (path_W[seg] - path_W[seg - 1]).norm();
      if (segment_start_s + len >= target_s) break;
      segment_start_s += len;
      ++seg;
    }
    if (seg >= path_W.size()) break;  // unreachable given target_s < total; guards rounding
    const double len = (path_W[seg] - path_W[seg - 1]).norm();
    const double t = len > 0.0 ? (target_s - segment_start_s) / len : 0.0;
    const Eigen::Vector2d point = path_W[seg - 1] + t * (path_W[seg] - path_W[seg - 1]);
    steps.push_back(makeStep(last, point));
    last = point;
  }
  steps.push_back(makeStep(last, path_W.back()));
  return steps;
}

}  // namespace quadtrack
