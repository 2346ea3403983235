#include "quadtrack/tune/scenario_generator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <random>
#include <stdexcept>
#include <string>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/stop.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/paper/paper.hpp"

namespace quadtrack::tune {

namespace {
constexpr int kWorldAttempts = 200;
constexpr int kObstacleAttempts = 200;
constexpr double kAcrossFraction = 1.0 / 3.0;  // share of obstacles placed across the line
constexpr double kAcrossOffset = 0.7;          // lateral offset, fraction of the radius

double clearanceTo(const std::vector<CircleObstacle>& obstacles, const Eigen::Vector2d& p) {
  double c = std::numeric_limits<double>::infinity();
  for (const CircleObstacle& o : obstacles) c = std::min(c, (p - o.center_W).norm() - o.radius_m);
  return c;
}
}  // namespace

Scenario ScenarioGenParams::defaultBase() {
  Scenario s = paper::scenario();
  s.obstacles.clear();
  s.planner.max_iterations = 20000;
  return s;
}

void validate(const ScenarioGenParams& p) {
  using P = ScenarioGenParams;
  fields::validate(p, "");
  if (p.min_obstacles < 0 || p.max_obstacles > 200 || p.min_obstacles > p.max_obstacles)
    throw ParamError(fields::keyOf(p.max_obstacles > 200 ? &P::max_obstacles : &P::min_obstacles),
                     "MIN:MAX with 0 <= MIN <= MAX <= 200",
                     std::to_string(p.min_obstacles) + ":" + std::to_string(p.max_obstacles));
  if (!(p.max_radius_m >= p.min_radius_m))
    throw ParamError(fields::keyOf(&P::max_radius_m),
                     std::string("a radius >= ") + fields::keyOf(&P::min_radius_m),
                     formatNumber(p.max_radius_m));
  if (p.min_start_goal_m > 0.9 * p.arena_m)
    throw ParamError(fields::keyOf(&P::min_start_goal_m),
                     std::string("at most 0.9 ") + fields::keyOf(&P::arena_m),
                     formatNumber(p.min_start_goal_m));
  // Start and goal are drawn in the square [2c, arena - 2c]^2 until they are
  // min_start_goal apart; its diagonal must leave room for that (with some
  // slack, or the draw takes forever).
  const double diagonal = (p.arena_m - 4.0 * p.clearance_m) * std::sqrt(2.0);
  if (!(diagonal >= 1.25 * p.min_start_goal_m)) {
    const double largest = (p.arena_m - 1.25 * p.min_start_goal_m / std::sqrt(2.0)) / 4.0;
    throw ParamError(fields::keyOf(&P::clearance_m),
                     "a clearance <= " + formatNumber(largest) +
                         " m (start and goal keep twice the clearance from the walls and must be " +
                         formatNumber(p.min_start_goal_m) + " m apart in a " +
                         formatNumber(p.arena_m) + " m arena)",
                     formatNumber(p.clearance_m));
  }
  validate(p.base);
}

int obstaclesAcrossLine(const Scenario& s) {
  const Eigen::Vector2d d = s.goal_W - s.start_W;
  int n = 0;
  for (const CircleObstacle& o : s.obstacles) {
    const double t = std::clamp((o.center_W - s.start_W).dot(d) / d.squaredNorm(), 0.0, 1.0);
    if ((s.start_W + t * d - o.center_W).norm() < o.radius_m) ++n;
  }
  return n;
}

bool hasClearPath(const Scenario& s, double arena_m, double clearance_m, double cell_m) {
  const int cells = static_cast<int>(std::ceil(arena_m / cell_m)) + 1;
  const auto toCell = [&](double v) {
    return std::clamp(static_cast<int>(std::lround(v / cell_m)), 0, cells - 1);
  };
  const auto index = [&](const Eigen::Vector2d& p) {
    return std::pair<int, int>(toCell(p.x()), toCell(p.y()));
  };
  // Cells whose centre is closer than the clearance to an obstacle, each disc
  // rasterised over its bounding box only.
  std::vector<char> free(static_cast<std::size_t>(cells * cells), 1);
  for (const CircleObstacle& o : s.obstacles) {
    const double reach = o.radius_m + clearance_m;
    for (int i = toCell(o.center_W.x() - reach); i <= toCell(o.center_W.x() + reach); ++i) {
      for (int j = toCell(o.center_W.y() - reach); j <= toCell(o.center_W.y() + reach); ++j) {
        if ((Eigen::Vector2d(i * cell_m, j * cell_m) - o.center_W).norm() - o.radius_m <
            clearance_m)
          free[static_cast<std::size_t>(i * cells + j)] = 0;
      }
    }
  }
  const auto [si, sj] = index(s.start_W);
  const auto [gi, gj] = index(s.goal_W);
  if (!free[static_cast<std::size_t>(si * cells + sj)] ||
      !free[static_cast<std::size_t>(gi * cells + gj)])
    return false;
  std::vector<char> seen(free.size(), 0);
  std::deque<std::pair<int, int>> queue{{si, sj}};
  seen[static_cast<std::size_t>(si * cells + sj)] = 1;
  while (!queue.empty()) {
    const auto [i, j] = queue.front();
    queue.pop_front();
    if (i == gi && j == gj) return true;
    for (int di = -1; di <= 1; ++di) {
      for (int dj = -1; dj <= 1; ++dj) {
        const int ni = i + di, nj = j + dj;
        if (ni < 0 || nj < 0 || ni >= cells || nj >= cells) continue;
        const std::size_t k = static_cast<std::size_t>(ni * cells + nj);
        if (free[k] && !seen[k]) {
          seen[k] = 1;
          queue.emplace_back(ni, nj);
        }
      }
    }
  }
  return false;
}

Scenario generateScenario(const ScenarioGenParams& p, int index) {
  validate(p);
  std::seed_seq seq{static_cast<std::uint32_t>(p.seed), static_cast<std::uint32_t>(p.seed >> 32),
                    static_cast<std::uint32_t>(index)};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + unit(rng) * (hi - lo); };
  const double margin = 2.0 * p.clearance_m;  // start and goal keep this from obstacles and walls
  const double start_goal_clear = 2.0 * p.clearance_m;

  for (int attempt = 0; attempt < kWorldAttempts; ++attempt) {
    Scenario s = p.base;
    s.obstacles.clear();
    // Each draw is a statement of its own, in the order gcc's right-to-left
    // evaluation of arguments and operands gave (y before x, the offset before
    // the point along the line), so that one seed is one world on every
    // compiler (common/random.hpp).
    do {
      const double start_y = uniform(margin, p.arena_m - margin);
      const double start_x = uniform(margin, p.arena_m - margin);
      s.start_W = Eigen::Vector2d(start_x, start_y);
      const double goal_y = uniform(margin, p.arena_m - margin);
      const double goal_x = uniform(margin, p.arena_m - margin);
      s.goal_W = Eigen::Vector2d(goal_x, goal_y);
    } while ((s.goal_W - s.start_W).norm() < p.min_start_goal_m);
    const Eigen::Vector2d line = s.goal_W - s.start_W;
    const Eigen::Vector2d normal = Eigen::Vector2d(-line.y(), line.x()).normalized();
    const int n =
        p.min_obstacles +
        static_cast<int>(rng() % static_cast<std::uint64_t>(p.max_obstacles - p.min_obstacles + 1));
    const int across = n == 0 ? 0 : std::max(1, static_cast<int>(std::lround(kAcrossFraction * n)));
    bool placed_all = true;
    for (int k = 0; k < n && placed_all; ++k) {
      bool placed = false;
      for (int tries = 0; tries < kObstacleAttempts && !placed; ++tries) {
        CircleObstacle o;
        o.radius_m = uniform(p.min_radius_m, p.max_radius_m);
        if (k < across) {
          // Across the line: the segment passes through the disc, off its centre
          // so the detour side does not hinge on rounding.
          const double offset = uniform(-kAcrossOffset, kAcrossOffset);
          const double along = uniform(0.25, 0.75);
          o.center_W = s.start_W + along * line + offset * o.radius_m * normal;
        } else {
          const double y = uniform(0.0, p.arena_m);
          const double x = uniform(0.0, p.arena_m);
          o.center_W = Eigen::Vector2d(x, y);
        }
        const std::vector<CircleObstacle> one{o};
        placed = clearanceTo(one, s.start_W) >= start_goal_clear &&
                 clearanceTo(one, s.goal_W) >= start_goal_clear;
        if (placed) s.obstacles.push_back(o);
      }
      placed_all = placed;
    }
    if (placed_all && hasClearPath(s, p.arena_m, p.clearance_m)) return s;
  }
  throw ParamError(fields::keyOf(&ScenarioGenParams::max_obstacles), "settings that admit a solvable world (fewer obstacles or a "
                                  "smaller --clearance)",
                   "none for world " + std::to_string(index) + " in " +
                       std::to_string(kWorldAttempts) + " attempts with --obstacles " +
                       std::to_string(p.min_obstacles) + ":" + std::to_string(p.max_obstacles) +
                       " and --clearance " + formatNumber(p.clearance_m));
}

std::vector<Scenario> generateScenarios(const ScenarioGenParams& p) {
  validate(p);
  std::vector<Scenario> worlds;
  worlds.reserve(static_cast<std::size_t>(p.count));
  for (int i = 0; i < p.count; ++i) {
    throwIfStopRequested();  // docs/python.md: Ctrl-C within one world
    worlds.push_back(generateScenario(p, i));
  }
  return worlds;
}

namespace {
// The command named by a scenario set's results-folder marker.
constexpr const char* kScenarioSetCommand = "quadtrack scenarios generate";
}  // namespace

void requireScenarioSetFolder(const std::string& folder) {
  io::requireOutputFolder(folder, kScenarioSetCommand);
}

io::ResultFolder scenarioSetFolder(const std::string& folder) {
  return io::ResultFolder(folder, kScenarioSetCommand);
}

std::vector<std::string> writeScenarioSet(const std::string& folder,
                                          const std::vector<Scenario>& worlds) {
  io::ResultFolder set = scenarioSetFolder(folder);
  return writeScenarioSet(set, worlds);
}

std::vector<std::string> writeScenarioSet(io::ResultFolder& set, const std::vector<Scenario>& worlds) {
  std::vector<std::string> files;
  files.reserve(worlds.size());
  for (std::size_t i = 0; i < worlds.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "world_%04zu.yaml", i);
    io::writeFileAtomic(set.file(name), io::toYaml(worlds[i]));
    files.push_back(set.finalFile(name));
  }
  set.commit();
  return files;
}

}  // namespace quadtrack::tune
