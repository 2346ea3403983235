#include "quadtrack/walk/stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "quadtrack/common/geometry.hpp"

namespace quadtrack {

namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

std::vector<Eigen::Vector2d> supportPolygon(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() <= 2) return pts;
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  std::size_t k = 0;
  for (const Eigen::Vector2d& p : pts) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = pts.size() - 1, lower = k + 1; i-- > 0;) {  // upper hull
    while (k >= lower && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0.0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);  // the last point is the first
  return hull;
}

double stabilityMargin(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  const std::size_t n = hull.size();
  if (n == 0) return -std::numeric_limits<double>::infinity();
  if (n == 1) return -(hull[0] - p).norm();
  if (n == 2) return -segmentDistance(hull[0], hull[1], p);
  bool inside = true;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % n];
    if (cross(a, b, p) < 0.0) inside = false;  // right of a counter-clockwise edge
    nearest = std::min(nearest, segmentDistance(a, b, p));
  }
  return inside ? nearest : -nearest;
}

double stabilityMargin(const std::vector<Eigen::Vector2d>& feet_W, const Eigen::Vector2d& com_W,
                       bool feet_are_hull) {
  return feet_are_hull ? stabilityMargin(feet_W, com_W)
                       : stabilityMargin(supportPolygon(feet_W), com_W);
}

}  // namespace quadtrack
