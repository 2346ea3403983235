#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "quadtrack/walk/stability.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;

namespace {

constexpr double kAgreement_m = 1e-12;

double segmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double side(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

// Independent of the hull code: p is inside when it lies in some triangle of
// three feet (barycentric signs); the boundary is every pair of feet with all
// others on one side of it; the margin is the distance to the nearest such
// edge, negative outside.
double bruteMargin(const std::vector<Eigen::Vector2d>& f, const Eigen::Vector2d& p) {
  const std::size_t n = f.size();
  bool inside = false;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        const double s1 = side(f[i], f[j], p), s2 = side(f[j], f[k], p), s3 = side(f[k], f[i], p);
        if ((s1 > 0 && s2 > 0 && s3 > 0) || (s1 < 0 && s2 < 0 && s3 < 0)) inside = true;
      }
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      bool pos = false, neg = false;
      for (std::size_t k = 0; k < n; ++k) {
        if (k == i || k == j) continue;
        const double s = side(f[i], f[j], f[k]);
        pos = pos || s > 0;
        neg = neg || s < 0;
      }
      if (!(pos && neg)) nearest = std::min(nearest, segmentDistance(f[i], f[j], p));
    }
  return inside ? nearest : -nearest;
}

}  // namespace

TEST_CASE("the margin matches an independent point-in-polygon distance on random stances") {
  test::checkProperty("margin == brute force", [] {
    const int n = *rc::gen::inRange(3, 5);  // three or four stance feet
    std::vector<Eigen::Vector2d> feet;
    for (int i = 0; i < n; ++i)
      feet.emplace_back(*rc::gen::inRange(-1000, 1000) / 5000.0, *rc::gen::inRange(-1000, 1000) / 5000.0);
    const Eigen::Vector2d com(*rc::gen::inRange(-1500, 1500) / 5000.0,
                              *rc::gen::inRange(-1500, 1500) / 5000.0);
    const double a = stabilityMargin(feet, com, false);
    const double b = bruteMargin(feet, com);
    RC_ASSERT(std::abs(a - b) <= kAgreement_m);
  });
}

TEST_CASE("a square's margin is the distance to its nearest side, negative outside") {
  const std::vector<Eigen::Vector2d> sq = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  CHECK(stabilityMargin(sq, {0.5, 0.5}, false) == doctest::Approx(0.5));
  CHECK(stabilityMargin(sq, {0.9, 0.5}, false) == doctest::Approx(0.1));
  CHECK(stabilityMargin(sq, {1.5, 0.5}, false) == doctest::Approx(-0.5));
  CHECK(stabilityMargin(sq, {2.0, 2.0}, false) == doctest::Approx(-std::sqrt(2.0)));
}

TEST_CASE("two feet or fewer give no inside: the margin is never positive") {
  CHECK(stabilityMargin({{0, 0}, {1, 0}}, {0.5, 0.0}, false) == 0.0);
  CHECK(stabilityMargin({{0, 0}, {1, 0}}, {0.5, 0.2}, false) == doctest::Approx(-0.2));
  CHECK(stabilityMargin({{0, 0}}, {0.3, 0.4}, false) == doctest::Approx(-0.5));
  CHECK(std::isinf(stabilityMargin({}, {0, 0}, false)));
}

TEST_CASE("the support polygon is the counter-clockwise hull without inner or repeated feet") {
  const std::vector<Eigen::Vector2d> hull =
      supportPolygon({{0, 0}, {1, 0}, {0.5, 0.2}, {1, 1}, {1, 1}, {0, 1}, {0.5, 0}});
  REQUIRE(hull.size() == 4);
  double area = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    area += a.x() * b.y() - a.y() * b.x();
  }
  CHECK(area / 2 == doctest::Approx(1.0));  // positive: counter-clockwise
}
