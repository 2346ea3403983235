#pragma once
// `quadtrack bench planners`: every planner method over a set of worlds, a
// table (success rate, length ratio, clearance, time per plan) and a figure
// of one world's paths, one per method.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/common/fields.hpp"
#include "quadtrack/plan/scenario.hpp"

namespace quadtrack::app {

/// One column of the comparison: a method with a repulsion.
struct PlannerVariant {
  std::string name;  // "gradient", "gradient+ge_cui", ...
  PlannerMethod method = PlannerMethod::kGradient;
  Repulsion repulsion = Repulsion::kFiras;
};

/// gradient, gradient+ge_cui, escape, escape+ge_cui, navigation (navigation
/// has no repulsive term).
std::vector<PlannerVariant> plannerVariants();

struct BenchWorld {
  std::string name;
  Scenario scenario;
};

struct VariantStats {
  PlannerVariant variant;
  int worlds = 0;
  int reached = 0;
  int successes = 0;               // reached with min clearance >= the required one
  double mean_length_ratio = 0.0;  // path / straight line, over successes; NaN if none
  double mean_clearance_m = 0.0;   // over reached plans in worlds with obstacles; NaN if none
  double worst_clearance_m = 0.0;  // over reached plans; NaN if none
  double mean_time_s = 0.0;        // wall time per plan [s]
  double worst_time_s = 0.0;
  std::vector<std::string> statuses;  // per world, in the worlds' order
  double successRate() const { return worlds > 0 ? static_cast<double>(successes) / worlds : 0.0; }
};

struct PlannerBench {
  double min_clearance_m = 0.0;
  std::vector<VariantStats> rows;
  int figure_world = 0;  // index of the world drawn
  std::vector<std::vector<Eigen::Vector2d>> figure_paths;  // one per row
};

/// What `bench planners` is asked (its flags set these fields).
struct PlannerBenchSettings {
  double min_clearance_m = 0.1;
  /// The world drawn; not stated: the first world where gradient does not
  /// succeed (the interesting one), else world 0.
  std::optional<int> figure_world;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using S = PlannerBenchSettings;
    a(field("min_clearance", &S::min_clearance_m).unit("m").nonNegative().flag("--min-clearance")
          .doc("a plan succeeds when it reaches the goal this clear of every obstacle"));
    a(field("figure_world", &S::figure_world).nonNegative().optional().flag("--figure-world")
          .doc("index of the world whose paths the figure draws"));
  }
};

/// Plans every world with every variant (each world's other planner settings
/// kept). Throws ParamError ("min_clearance", "figure_world") for values out
/// of range or no worlds ("worlds").
PlannerBench benchPlanners(const std::vector<BenchWorld>& worlds,
                           const PlannerBenchSettings& settings);

/// The table as text, one row per variant.
std::string plannerBenchTable(const PlannerBench& bench);

/// The JSON of `bench planners --json` (docs/schemas/bench-planners.schema.json).
nlohmann::json plannerBenchJson(const PlannerBench& bench, const std::vector<BenchWorld>& worlds);
/// Its output format (`quadtrack schema bench-planners`).
io::OutputFormat plannerBenchOutputFormat();

/// The command whose results folder `bench planners --out` writes.
constexpr const char* kPlannerBenchCommand = "quadtrack bench planners";

/// Writes planners.csv (the table) and, with `figure`, planner_paths.png (with
/// plot/planner_paths.gp, plot/planner_paths_<k>.dat) into the results
/// folder and commits it; `files` gets the paths written, by their final
/// names. Throws io::InputError when the folder cannot be written; gnuplot
/// trouble is reported.
FigureReport writePlannerBench(io::ResultFolder& folder, const PlannerBench& bench,
                               const std::vector<BenchWorld>& worlds, bool figure,
                               std::vector<std::string>* files);
/// The same into a ResultFolder(out_dir, kPlannerBenchCommand) made now.
FigureReport writePlannerBench(const std::string& out_dir, const PlannerBench& bench,
                               const std::vector<BenchWorld>& worlds, bool figure,
                               std::vector<std::string>* files);

}  // namespace quadtrack::app
