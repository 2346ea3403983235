#include "quadtrack/common/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack {

double segmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double wrapAngle(double angle_rad) {
  const double w = std::remainder(angle_rad, 2.0 * M_PI);  // [-pi, pi]
  return w <= -M_PI ? w + 2.0 * M_PI : w;
}

}  // namespace quadtrack
