// `navigation`: a potential without spurious local minima. On a sphere world
// (disjoint grown discs inside an outer sphere) Rimon and Koditschek's
// navigation function; elsewhere a harmonic potential on a grid.
//
// phi = gamma / (gamma^kappa + beta)^(1/kappa) = (x / (1 + x))^(1/kappa) with
// x = gamma^kappa / beta is a monotone function of x, so phi and
// psi = ln x = kappa ln gamma - sum ln beta_i have the same gradient direction
// and the same critical points. Far from the goal phi is flat to within
// rounding (1 - phi ~ beta / gamma^kappa), psi is not: the descent runs on psi
// with normalised steps and a backtracking test on psi itself.

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "quadtrack/common/geometry.hpp"
#include "src/plan/methods.hpp"

namespace quadtrack::detail {

namespace {

/// Kappas tried in order when NavigationParams::kappa is 0.
constexpr std::array<double, 13> kKappaSchedule = {2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128};
constexpr double kMinBacktrackStep_m = 1e-9;
constexpr int kMaxSaddleExits = 10;
constexpr int kMaxSorSweeps = 20000;
constexpr double kSorTolerance = 1e-12;        // largest change of u in a sweep that ends it
constexpr double kCoarseSorTolerance = 1e-6;   // on the coarse grids (initial guesses only)

struct Disc {
  Eigen::Vector2d c;
  double r;  // grown radius
};

struct SphereWorld {
  Eigen::Vector2d goal;
  std::vector<Disc> discs;
  Eigen::Vector2d c0;  // outer sphere
  double r0 = 0.0;
  double kappa = 2.0;

  // psi and its gradient; false outside the free space (a beta_i <= 0).
  bool evaluate(const Eigen::Vector2d& q, double* psi, Eigen::Vector2d* grad) const {
    const Eigen::Vector2d dg = q - goal;
    const double gamma = dg.squaredNorm();
    double value = kappa * std::log(gamma);
    Eigen::Vector2d g = (2.0 * kappa / gamma) * dg;
    for (const Disc& d : discs) {
      const Eigen::Vector2d dc = q - d.c;
      const double beta = dc.squaredNorm() - d.r * d.r;
      if (!(beta > 0.0)) return false;
      value -= std::log(beta);
      g -= (2.0 / beta) * dc;
    }
    const Eigen::Vector2d d0 = q - c0;
    const double beta0 = r0 * r0 - d0.squaredNorm();
    if (!(beta0 > 0.0)) return false;
    value -= std::log(beta0);
    g += (2.0 / beta0) * d0;
    *psi = value;
    if (grad != nullptr) *grad = g;
    return true;
  }

  // The Hessian of psi (for the saddles of the descent).
  Eigen::Matrix2d hessian(const Eigen::Vector2d& q) const {
    const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
    const Eigen::Vector2d dg = q - goal;
    const double gamma = dg.squaredNorm();
    Eigen::Matrix2d H = kappa * (2.0 / gamma * I - 4.0 / (gamma * gamma) * dg * dg.transpose());
    for (const Disc& d : discs) {
      const Eigen::Vector2d dc = q - d.c;
      const double beta = dc.squaredNorm() - d.r * d.r;
      H -= 2.0 / beta * I - 4.0 / (beta * beta) * dc * dc.transpose();
    }
    const Eigen::Vector2d d0 = q - c0;
    const double beta0 = r0 * r0 - d0.squaredNorm();
    H += 2.0 / beta0 * I + 4.0 / (beta0 * beta0) * d0 * d0.transpose();
    return H;
  }

  // Half the distance to the nearest boundary of the free space.
  double room(const Eigen::Vector2d& q) const {
    double m = r0 - (q - c0).norm();
    for (const Disc& d : discs) m = std::min(m, (q - d.c).norm() - d.r);
    return 0.5 * m;
  }
};

// The normalised descent on psi from start; path appended to result->path_W.
PlanStatus descendSphereWorld(const SphereWorld& w, const PlannerParams& params,
                              PlanResult* result) {
  Eigen::Vector2d q = result->path_W.back();
  double psi = 0.0;
  Eigen::Vector2d grad;
  if (!w.evaluate(q, &psi, &grad)) return PlanStatus::kStalled;
  int saddles = 0;
  while (static_cast<int>(result->path_W.size()) - 1 < params.max_iterations) {
    const double dist = (q - w.goal).norm();
    if (dist <= params.goal_tolerance_m) return PlanStatus::kReached;
    const double norm = grad.norm();
    if (!(norm > 0.0)) return PlanStatus::kLocalMinimum;
    const Eigen::Vector2d direction = -grad / norm;
    double h = std::min({params.max_step_m, dist, w.room(q)});
    bool accepted = false;
    for (; h >= kMinBacktrackStep_m; h *= 0.5) {
      const Eigen::Vector2d next = q + h * direction;
      if ((next - w.goal).norm() <= params.goal_tolerance_m) {
        q = next;
        accepted = true;
        break;
      }
      double psi_next = 0.0;
      Eigen::Vector2d grad_next;
      if (w.evaluate(next, &psi_next, &grad_next) && psi_next < psi) {
        q = next;
        psi = psi_next;
        grad = grad_next;
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      // No descent left: a critical point of psi. A start on a saddle's
      // stable manifold (e.g. exactly on the line through an obstacle's
      // centre) leaves along the direction of negative curvature.
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(w.hessian(q));
      if (!(eig.eigenvalues()(0) < 0.0) || saddles >= kMaxSaddleExits) {
        result->critical_eigenvalues = eig.eigenvalues();
        return eig.eigenvalues()(0) > 0.0 ? PlanStatus::kLocalMinimum : PlanStatus::kSaddle;
      }
      ++saddles;
      const Eigen::Vector2d v = eig.eigenvectors().col(0);
      const double step = std::min(params.max_step_m, w.room(q));
      double psi_plus = 0.0, psi_minus = 0.0;
      const bool plus = w.evaluate(q + step * v, &psi_plus, nullptr);
      const bool minus = w.evaluate(q - step * v, &psi_minus, nullptr);
      if (!plus && !minus) return PlanStatus::kSaddle;
      q += (plus && (!minus || psi_plus <= psi_minus) ? step : -step) * v;
      result->path_length_m += step;
      result->path_W.push_back(q);
      w.evaluate(q, &psi, &grad);
      continue;
    }
    result->path_length_m += (q - result->path_W.back()).norm();
    result->path_W.push_back(q);
    if ((q - w.goal).norm() <= params.goal_tolerance_m) return PlanStatus::kReached;
    if (!w.evaluate(q, &psi, &grad)) return PlanStatus::kStalled;
  }
  return PlanStatus::kMaxIterations;
}

bool segmentClear(const std::vector<CircleObstacle>& obstacles, const Eigen::Vector2d& a,
                  const Eigen::Vector2d& b, double clearance_m) {
  for (const CircleObstacle& o : obstacles)
    if (segmentDistance(a, b, o.center_W) - o.radius_m < clearance_m) return false;
  return true;
}

struct Grid {
  Eigen::Vector2d origin;
  double h = 0.0;
  int nx = 0, ny = 0;
  Eigen::Vector2d at(int i, int j) const { return origin + h * Eigen::Vector2d(i, j); }
  int cellOf(const Eigen::Vector2d& p, int* i, int* j) const {
    *i = std::clamp(static_cast<int>(std::lround((p.x() - origin.x()) / h)), 0, nx - 1);
    *j = std::clamp(static_cast<int>(std::lround((p.y() - origin.y()) / h)), 0, ny - 1);
    return *j * nx + *i;
  }
};

// Up to `sweeps` red-black SOR sweeps on u with `fixed` cells held, from the
// initial u; true once a sweep changes no value by `tolerance` or more.
bool solveLaplace(const Grid& g, const std::vector<char>& fixed, double tolerance, int sweeps,
                  std::vector<double>* u) {
  const double omega = 2.0 / (1.0 + std::sin(M_PI / std::max(g.nx, g.ny)));
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    double change = 0.0;
    for (int colour = 0; colour < 2; ++colour) {
      for (int j = 1; j < g.ny - 1; ++j) {
        for (int i = 1 + ((j + colour) & 1); i < g.nx - 1; i += 2) {
          const int k = j * g.nx + i;
          if (fixed[static_cast<std::size_t>(k)]) continue;
          double& v = (*u)[static_cast<std::size_t>(k)];
          const double avg = 0.25 * ((*u)[static_cast<std::size_t>(k - 1)] +
                                     (*u)[static_cast<std::size_t>(k + 1)] +
                                     (*u)[static_cast<std::size_t>(k - g.nx)] +
                                     (*u)[static_cast<std::size_t>(k + g.nx)]);
          const double delta = omega * (avg - v);
          v += delta;
          change = std::max(change, std::abs(delta));
        }
      }
    }
    if (change < tolerance) return true;
  }
  return false;
}

struct HarmonicProblem {
  Grid grid;
  std::vector<char> fixed;
  std::vector<double> u;
  int start_cell = 0, goal_cell = 0;
};

HarmonicProblem makeHarmonic(const PotentialField& field, const Eigen::Vector2d& start,
                             const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double h,
                             double blocked_m) {
  HarmonicProblem p;
  Grid& g = p.grid;
  g.origin = lo;
  g.h = h;
  g.nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / h)) + 1;
  g.ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / h)) + 1;
  const std::size_t n = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
  p.fixed.assign(n, 0);
  p.u.assign(n, 1.0);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j * g.nx + i);
      const bool border = i == 0 || j == 0 || i == g.nx - 1 || j == g.ny - 1;
      if (border || field.clearance(g.at(i, j)) < blocked_m) p.fixed[k] = 1;
    }
  }
  int i = 0, j = 0;
  p.start_cell = g.cellOf(start, &i, &j);
  p.fixed[static_cast<std::size_t>(p.start_cell)] = 0;
  p.goal_cell = g.cellOf(field.goal(), &i, &j);
  p.fixed[static_cast<std::size_t>(p.goal_cell)] = 1;
  p.u[static_cast<std::size_t>(p.goal_cell)] = 0.0;
  return p;
}

// Bilinear value of a coarse solution at p.
double sample(const HarmonicProblem& c, const Eigen::Vector2d& p) {
  const Grid& g = c.grid;
  const double x = std::clamp((p.x() - g.origin.x()) / g.h, 0.0, g.nx - 1.0);
  const double y = std::clamp((p.y() - g.origin.y()) / g.h, 0.0, g.ny - 1.0);
  const int i = std::min(static_cast<int>(x), g.nx - 2);
  const int j = std::min(static_cast<int>(y), g.ny - 2);
  const double fx = x - i, fy = y - j;
  const auto u = [&](int a, int b) { return c.u[static_cast<std::size_t>(b * g.nx + a)]; };
  return (1 - fx) * (1 - fy) * u(i, j) + fx * (1 - fy) * u(i + 1, j) + (1 - fx) * fy * u(i, j + 1) +
         fx * fy * u(i + 1, j + 1);
}

// Steepest descent over the 8 neighbours of the grid, start to goal cell: a
// discrete harmonic function has no interior minimum, so each step lowers u.
// False at a cell without a lower neighbour (before the solve has converged,
// or where no path exists).
bool descendGrid(const HarmonicProblem& problem, const Eigen::Vector2d& goal,
                 const Eigen::Vector2d& start, std::vector<Eigen::Vector2d>* path) {
  const Grid& g = problem.grid;
  path->assign(1, start);
  int k = problem.start_cell;
  while (k != problem.goal_cell) {
    const int i = k % g.nx, j = k / g.nx;
    std::optional<int> best;  // none: no neighbour lies lower (a local minimum)
    double best_u = problem.u[static_cast<std::size_t>(k)];
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const int ni = i + di, nj = j + dj;
        if ((di == 0 && dj == 0) || ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
        const int nk = nj * g.nx + ni;
        if (problem.fixed[static_cast<std::size_t>(nk)] && nk != problem.goal_cell) continue;
        if (problem.u[static_cast<std::size_t>(nk)] < best_u) {
          best_u = problem.u[static_cast<std::size_t>(nk)];
          best = nk;
        }
      }
    if (!best) return false;
    k = *best;
    path->push_back(k == problem.goal_cell ? goal : g.at(k % g.nx, k / g.nx));
  }
  if (path->back() != goal) path->push_back(goal);
  return true;
}

PlanStatus planHarmonic(const PotentialField& field, const PlannerParams& params,
                        double inflation_m, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                        PlanResult* result) {
  const Eigen::Vector2d start = result->path_W.front();
  double h = params.navigation.grid_cell_m;
  const auto cells = [&](double cell) {
    return (std::ceil((hi.x() - lo.x()) / cell) + 1) * (std::ceil((hi.y() - lo.y()) / cell) + 1);
  };
  while (cells(h) > static_cast<double>(kMaxGridCells)) h *= 1.25;
  result->grid_cell_m = h;
  // A cell is blocked when its centre is nearer than inflation + 3/4 h: the
  // segments between neighbouring free centres then keep the inflation.
  const double blocked_m = inflation_m + 0.75 * h;

  // Cascadic solve: coarse grids first, each one the next one's initial guess.
  std::vector<double> levels{h};
  while (levels.size() < 4 && cells(levels.back() * 2.0) >= 400.0)
    levels.push_back(levels.back() * 2.0);
  HarmonicProblem problem;
  for (auto it = levels.rbegin(); it != levels.rend(); ++it) {
    HarmonicProblem next = makeHarmonic(field, start, lo, hi, *it, blocked_m);
    if (it != levels.rbegin()) {
      for (int j = 0; j < next.grid.ny; ++j)
        for (int i = 0; i < next.grid.nx; ++i) {
          const std::size_t k = static_cast<std::size_t>(j * next.grid.nx + i);
          if (!next.fixed[k]) next.u[k] = sample(problem, next.grid.at(i, j));
        }
    }
    if (std::next(it) != levels.rend())
      solveLaplace(next.grid, next.fixed, kCoarseSorTolerance, kMaxSorSweeps, &next.u);
    problem = std::move(next);
  }

  // On the finest grid, sweeps in chunks until the steepest descent from the
  // start reaches the goal (or the solve has converged and it does not).
  const Grid& g = problem.grid;
  const int chunk = std::max(20, std::max(g.nx, g.ny) / 4);
  std::vector<Eigen::Vector2d> cells_path;
  for (int done = 0;; done += chunk) {
    const bool converged = solveLaplace(g, problem.fixed, kSorTolerance, chunk, &problem.u);
    if (descendGrid(problem, field.goal(), start, &cells_path)) break;
    if (converged || done + chunk >= kMaxSorSweeps) return PlanStatus::kStalled;
  }

  // Shorten: from each kept point, jump to the farthest later point whose
  // segment keeps the inflation from every obstacle.
  std::vector<Eigen::Vector2d> kept{cells_path.front()};
  std::size_t at = 0;
  while (at + 1 < cells_path.size()) {
    std::size_t next = at + 1;
    for (std::size_t t = cells_path.size() - 1; t > at + 1; --t) {
      if (segmentClear(field.obstacles(), cells_path[at], cells_path[t], inflation_m)) {
        next = t;
        break;
      }
    }
    kept.push_back(cells_path[next]);
    at = next;
  }
  // Steps of at most max_step along the kept polyline.
  for (std::size_t s = 1; s < kept.size(); ++s) {
    const Eigen::Vector2d a = kept[s - 1], b = kept[s];
    const double len = (b - a).norm();
    const int pieces = std::max(1, static_cast<int>(std::ceil(len / params.max_step_m - 1e-12)));
    for (int q = 1; q <= pieces; ++q) {
      if (static_cast<int>(result->path_W.size()) - 1 >= params.max_iterations)
        return PlanStatus::kMaxIterations;
      result->path_W.push_back(q == pieces ? b : a + (static_cast<double>(q) / pieces) * (b - a));
      result->path_length_m += (result->path_W.back() - result->path_W[result->path_W.size() - 2]).norm();
      if ((result->path_W.back() - field.goal()).norm() <= params.goal_tolerance_m)
        return PlanStatus::kReached;
    }
  }
  return PlanStatus::kReached;
}

}  // namespace

PlanResult planNavigation(const PotentialField& field, const PlannerParams& params,
                          const Eigen::Vector2d& start_W) {
  const NavigationParams& nav = params.navigation;
  PlanResult result;
  result.method = PlannerMethod::kNavigation;
  result.path_W.push_back(start_W);
  const Eigen::Vector2d goal = field.goal();
  const double start_clearance = field.clearance(start_W);
  if (field.obstacleContaining(start_W)) {
    result.min_clearance_m = start_clearance;
    finishPlan(field, PlanStatus::kCollision, &result);
    return result;
  }
  const double inflation =
      std::min({nav.inflation_m, 0.5 * start_clearance, 0.5 * field.clearance(goal)});
  result.inflation_m = inflation;

  std::vector<Disc> discs;
  Eigen::Vector2d lo = start_W.cwiseMin(goal), hi = start_W.cwiseMax(goal);
  for (const CircleObstacle& o : field.obstacles()) {
    discs.push_back({o.center_W, o.radius_m + inflation});
    lo = lo.cwiseMin(o.center_W - Eigen::Vector2d::Constant(discs.back().r));
    hi = hi.cwiseMax(o.center_W + Eigen::Vector2d::Constant(discs.back().r));
  }
  bool sphere_world = true;
  for (std::size_t a = 0; a < discs.size() && sphere_world; ++a)
    for (std::size_t b = a + 1; b < discs.size() && sphere_world; ++b)
      sphere_world = (discs[a].c - discs[b].c).norm() > discs[a].r + discs[b].r;

  PlanStatus status = PlanStatus::kStalled;
  if ((start_W - goal).norm() <= params.goal_tolerance_m) {
    status = PlanStatus::kReached;
  } else if (sphere_world) {
    SphereWorld w;
    w.goal = goal;
    w.discs = discs;
    w.c0 = 0.5 * (lo + hi);
    w.r0 = std::max((start_W - w.c0).norm(), (goal - w.c0).norm());
    for (const Disc& d : discs) w.r0 = std::max(w.r0, (d.c - w.c0).norm() + d.r);
    w.r0 += nav.margin_m;
    const std::vector<double> kappas =
        nav.kappa > 0.0 ? std::vector<double>{nav.kappa}
                        : std::vector<double>(kKappaSchedule.begin(), kKappaSchedule.end());
    // Every kappa of the schedule; the shortest path that reaches the goal wins
    // (small kappa: wide berths; large kappa: close to the grown discs).
    PlanResult best;
    for (double kappa : kappas) {
      w.kappa = kappa;
      PlanResult trial;
      trial.path_W.push_back(start_W);
      const PlanStatus s = descendSphereWorld(w, params, &trial);
      if (s == PlanStatus::kReached &&
          (status != PlanStatus::kReached || trial.path_length_m < best.path_length_m)) {
        best = std::move(trial);
        best.kappa = kappa;
        status = s;
      } else if (status != PlanStatus::kReached && kappa == kappas.back()) {
        best = std::move(trial);
        best.kappa = kappa;
        status = s;
      }
    }
    result.path_W = std::move(best.path_W);
    result.path_length_m = best.path_length_m;
    w.kappa = best.kappa;
    result.potential = NavigationPotential::kSphereWorld;
    result.kappa = w.kappa;
  }
  // No sphere world, or no kappa of the schedule whose descent gets there:
  // the harmonic potential has no local minimum whatever the obstacles.
  if (status != PlanStatus::kReached && (!sphere_world || nav.kappa == 0.0)) {
    result.path_W.resize(1);
    result.path_length_m = 0.0;
    result.potential = NavigationPotential::kHarmonicGrid;
    result.kappa = std::numeric_limits<double>::quiet_NaN();
    const Eigen::Vector2d margin = Eigen::Vector2d::Constant(nav.margin_m);
    status = planHarmonic(field, params, inflation, lo - margin, hi + margin, &result);
  }
  result.min_clearance_m = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& p : result.path_W)
    result.min_clearance_m = std::min(result.min_clearance_m, field.clearance(p));
  finishPlan(field, status, &result);
  return result;
}

}  // namespace quadtrack::detail
