// The generator's worlds are solvable, checked by a method of the test's own:
// a shortest path on the visibility graph of the discs grown by the clearance
// (Dijkstra over start, goal and tangent-ish points around each grown disc),
// not the generator's grid search hasClearPath.

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <queue>

#include "quadtrack/tune/scenario_generator.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;
using Eigen::Vector2d;

namespace {

constexpr int kRingPoints = 32;     // vertices around each grown disc
constexpr double kRingSlack = 1.03; // ring radius over the grown radius (the ring polygon stays out)

double segmentDistance(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((c - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - c).norm();
}

// Length of a shortest start-goal path inside [0, arena]^2 keeping `clearance`
// from every disc, on the visibility graph; +inf when there is none.
double visibilityShortestPath(const Scenario& s, double arena, double clearance) {
  std::vector<Vector2d> nodes{s.start_W, s.goal_W};
  for (const CircleObstacle& o : s.obstacles) {
    const double r = (o.radius_m + clearance) * kRingSlack / std::cos(M_PI / kRingPoints);
    for (int k = 0; k < kRingPoints; ++k) {
      const double a = 2.0 * M_PI * k / kRingPoints;
      const Vector2d p = o.center_W + r * Vector2d(std::cos(a), std::sin(a));
      if (p.minCoeff() >= 0.0 && p.maxCoeff() <= arena) nodes.push_back(p);
    }
  }
  const auto visible = [&](const Vector2d& a, const Vector2d& b) {
    for (const CircleObstacle& o : s.obstacles)
      if (segmentDistance(a, b, o.center_W) < o.radius_m + clearance) return false;
    return true;
  };
  const std::size_t n = nodes.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<char> done(n, 0);
  dist[0] = 0.0;
  for (std::size_t iter = 0; iter < n; ++iter) {
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && (u == n || dist[i] < dist[u])) u = i;
    if (u == n || !std::isfinite(dist[u])) break;
    if (u == 1) return dist[1];
    done[u] = 1;
    for (std::size_t v = 0; v < n; ++v)
      if (!done[v] && visible(nodes[u], nodes[v]))
        dist[v] = std::min(dist[v], dist[u] + (nodes[v] - nodes[u]).norm());
  }
  return dist[1];
}

}  // namespace

TEST_CASE("the visibility-graph check finds a detour round a disc and no way through a wall") {
  Scenario s;
  s.start_W = Vector2d(1, 5);
  s.goal_W = Vector2d(9, 5);
  s.obstacles = {CircleObstacle{Vector2d(5, 5), 1.0}};
  const double detour = visibilityShortestPath(s, 10.0, 0.25);
  CHECK(detour > 8.0);
  CHECK(detour < 8.0 * 1.2);
  // A wall of discs across the whole arena.
  for (double y = 0.0; y <= 10.0; y += 0.5) s.obstacles.push_back(CircleObstacle{Vector2d(5, y), 0.4});
  CHECK(std::isinf(visibilityShortestPath(s, 10.0, 0.25)));
}

TEST_CASE("generated worlds are solvable by an independent visibility-graph search") {
  ScenarioGenParams gen;
  gen.count = 60;
  gen.seed = 5;
  for (const Scenario& s : generateScenarios(gen)) {
    // A little less than the generator's clearance: the ring polygon and the
    // generator's grid both approximate the grown discs.
    CHECK(std::isfinite(visibilityShortestPath(s, gen.arena_m, 0.9 * gen.clearance_m)));
  }
}
