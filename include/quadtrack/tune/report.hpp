#pragma once
// The JSON formats of quadtrack::tune's results (`calibrate leg`,
// `scenarios generate`, `tune planner` print them with --json;
// docs/formats.md and docs/schemas/). Built on io's helpers, so a library user
// gets the objects the CLI prints.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/tune/leg_calibration.hpp"
#include "quadtrack/tune/planner_tuning.hpp"

namespace quadtrack::tune {

/// {"a", "theta_offset", "std", "rms", "outliers", "warnings", "parameters",
///  "determined", "correlation", "outlier_lines", "noise_sigma",
///  "outlier_threshold", "measurements", "inliers", "iterations", "converged",
///  "termination"}; `lines` are the measurements' CSV lines (outlier_lines).
nlohmann::json calibrationJson(const CalibrationResult& result, const std::vector<int>& lines);

/// {"count", "seed", "worlds": [{"file", "obstacles", "across_line", "start",
///  "goal"}]}: `files[i]` is where worlds[i] was written (writeScenarioSet).
nlohmann::json scenarioSetJson(const std::vector<Scenario>& worlds,
                               const std::vector<std::string>& files, std::uint64_t seed);

/// {"worlds", "successes", "success_rate", "success_ci95", "failures",
///  "mean_clearance", "worst_clearance", "length_ratio", "worst_length_ratio",
///  "objective"}; rates and the interval are null for no worlds.
nlohmann::json worldSetStatsJson(const WorldSetStats& stats);

/// The tuned planner section, as its YAML holds it: {"eta", "zeta", "q_star",
/// "d_goal_star", "alpha", "epsilon", "max_iterations", "goal_tolerance", "max_step"}.
nlohmann::json plannerSectionJson(const io::PlannerConfig& config);

/// {"params", "before", "after", "holdout", "evaluations", "planner",
///  "min_clearance", "worst_success_clearance", "perturbation", "algorithm",
///  "stages", "worlds", "warnings"} of a tunePlanner run with `params`.
nlohmann::json plannerTuningJson(const PlannerTuningResult& result,
                                 const PlannerTuningParams& params);

}  // namespace quadtrack::tune
