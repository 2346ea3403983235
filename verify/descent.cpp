#include "quadtrack/verify/descent.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack::verify {

namespace {

constexpr int kBisections = 40;

double potential(const PotentialField& field, const Eigen::Vector2d& p) {
  const FieldSample f = field.evaluate(p);
  return f.valid ? f.value : std::numeric_limits<double>::infinity();
}

// The first step length s in (0, s_max] along -g/|g| from p where U stops being
// below U(p) (inf when it stays below on the whole range).
double firstNonDescent(const PotentialField& field, const Eigen::Vector2d& p,
                       const Eigen::Vector2d& direction, double u0, double s_max) {
  const auto ascends = [&](double s) { return !(potential(field, p + s * direction) < u0); };
  const double ds = s_max / DescentReport::kScanSteps;
  double ok = 0.0;
  for (int k = 1; k <= DescentReport::kScanSteps; ++k) {
    const double s = k * ds;
    if (ascends(s)) {
      double bad = s;
      for (int b = 0; b < kBisections; ++b) {
        const double mid = 0.5 * (ok + bad);
        (ascends(mid) ? bad : ok) = mid;
      }
      return bad;
    }
    ok = s;
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace

DescentReport verifyDescent(const Scenario& scenario) {
  validate(scenario);
  const PotentialField field = makeField(scenario);
  DescentReport r;
  r.plan = plan(field, scenario.planner, scenario.start_W);
  const std::vector<Eigen::Vector2d>& path = r.plan.path_W;
  r.max_increase = -std::numeric_limits<double>::infinity();
  double u = potential(field, path.front());
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const double u_next = potential(field, path[i + 1]);
    const double increase = u_next - u;
    r.max_increase = std::max(r.max_increase, increase);
    if (!(u_next < u)) {
      if (r.violations++ == 0) {
        r.first_violation = static_cast<int>(i);
        r.first_U_before = u;
        r.first_U_after = u_next;
      }
    }

    // How far the planner's step could go from p_i and still descend.
    const FieldSample f = field.evaluate(path[i]);
    const double g = f.gradient.norm();
    if (f.valid && g > 0.0) {
      const Eigen::Vector2d direction = -f.gradient / g;
      const double s_shortened =
          firstNonDescent(field, path[i], direction, f.value, scenario.planner.max_step_m);
      if (s_shortened / g < r.alpha_max) {
        r.alpha_max = s_shortened / g;
        r.alpha_max_iteration = static_cast<int>(i);
      }
      // Unshortened: U grows at least linearly far away (eq. 6), so the first
      // non-descent lies within a few times the distance to the goal.
      const double reach = 4.0 * ((path[i] - field.goal()).norm() + field.params().q_star_m) + 1.0;
      const double s_free = firstNonDescent(field, path[i], direction, f.value, reach);
      if (s_free / g < r.alpha_max_unshortened) {
        r.alpha_max_unshortened = s_free / g;
        r.alpha_max_unshortened_iteration = static_cast<int>(i);
      }
    }
    u = u_next;
  }
  if (path.size() < 2) r.max_increase = 0.0;
  return r;
}

}  // namespace quadtrack::verify
