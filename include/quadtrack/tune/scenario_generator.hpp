#pragma once
// Random solvable worlds for planner tuning (`scenarios generate`): a square
// arena, start and goal well apart, circular obstacles of which some lie across
// the straight start-goal line, start and goal clear of every obstacle, and a
// path that keeps a clearance from every obstacle inside the arena.

#include <cstdint>
#include <string>
#include <vector>

#include "quadtrack/io/files.hpp"
#include "quadtrack/plan/scenario.hpp"

namespace quadtrack::tune {

struct ScenarioGenParams {
  int count = 20;
  std::uint64_t seed = 1;
  int min_obstacles = 3;
  int max_obstacles = 8;
  double arena_m = 10.0;      // the world is [0, arena] x [0, arena] [m]
  double min_radius_m = 0.2;  // obstacle radii, uniform in [min, max] [m]
  double max_radius_m = 0.6;
  /// Every world has a path inside the arena that keeps this distance from all
  /// obstacles; start and goal keep twice as much [m].
  double clearance_m = 0.25;
  double min_start_goal_m = 5.0;  // distance between start and goal [m]
  /// Planner, field and step settings of every world (Table I gains).
  Scenario base = defaultBase();

  /// Table I and the core's planner defaults, with max_iterations 20000: a
  /// plan that reaches its goal in such a world takes about a thousand
  /// iterations, and a stalled one should not cost two hundred thousand.
  static Scenario defaultBase();

  /// The settings of `scenarios generate` (its flags; `base` is a Scenario,
  /// described as the scenario file); the checks across fields are validate()'s.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = ScenarioGenParams;
    a(field("count", &P::count).in(1, 100000).flag("--count").doc("number of worlds"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("random seed"));
    a(field("min_obstacles", &P::min_obstacles).optional().flag("--obstacles")
          .doc("fewest obstacles of a world"));
    a(field("max_obstacles", &P::max_obstacles).optional().flag("--obstacles")
          .doc("most obstacles of a world"));
    a(field("arena", &P::arena_m).unit("m").positive().optional()
          .doc("the world is [0, arena] x [0, arena]"));
    a(field("min_radius", &P::min_radius_m).unit("m").positive().optional()
          .doc("smallest obstacle radius"));
    a(field("max_radius", &P::max_radius_m).unit("m").optional().doc("largest obstacle radius"));
    a(field("clearance", &P::clearance_m).unit("m").positive().optional().flag("--clearance")
          .doc("every world has a path keeping this from obstacles (start and goal twice)"));
    a(field("min_start_goal", &P::min_start_goal_m).unit("m").positive().optional()
          .doc("distance between start and goal"));
  }
};

/// Throws ParamError keyed by the field (ScenarioGenParams::Describe's keys:
/// "count", "min_obstacles", "max_obstacles", "clearance", "arena", ...).
void validate(const ScenarioGenParams& params);

/// World `index` of the set: drawn from (seed, index) alone, so a larger count
/// extends a smaller one. Throws ParamError("max_obstacles") when no solvable
/// world is found (too many or too large obstacles for the arena).
Scenario generateScenario(const ScenarioGenParams& params, int index);

/// Worlds 0 .. count-1.
std::vector<Scenario> generateScenarios(const ScenarioGenParams& params);

/// Throws io::InputError unless `folder` can hold a scenario set: new, empty,
/// or an earlier set written by writeScenarioSet (its marker says so).
void requireScenarioSetFolder(const std::string& folder);

/// Writes worlds[i] to `folder`/world_NNNN.yaml (i in 4 digits) as one results
/// folder (io::ResultFolder): the folder is replaced whole, so worlds of an
/// earlier, larger set do not join this one in `loadTuningWorlds`, and a
/// failure leaves the earlier set as it was. Returns the files' final paths.
/// Throws io::InputError (see requireScenarioSetFolder) or what writing throws.
std::vector<std::string> writeScenarioSet(const std::string& folder,
                                          const std::vector<Scenario>& worlds);

/// The results folder of a scenario set at `folder`, checked, locked and
/// staged (io::ResultFolder): made before the worlds are generated, so that a
/// bad or busy folder is refused before the work. Throws io::InputError.
io::ResultFolder scenarioSetFolder(const std::string& folder);
/// Writes worlds[i] into `set` (as above) and commits it.
std::vector<std::string> writeScenarioSet(io::ResultFolder& set, const std::vector<Scenario>& worlds);

/// Number of obstacles that the straight start-goal segment passes through.
int obstaclesAcrossLine(const Scenario& scenario);

/// True when start and goal are joined by a path inside [0, arena]^2 that keeps
/// at least `clearance_m` from every obstacle (8-connected search on a grid of
/// `cell_m` cells).
bool hasClearPath(const Scenario& scenario, double arena_m, double clearance_m,
                  double cell_m = 0.05);

}  // namespace quadtrack::tune
