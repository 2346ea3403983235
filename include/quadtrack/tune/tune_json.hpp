#pragma once
// The JSON formats of quadtrack::tune's results (`calibrate leg`, `simulate
// measurements`, `scenarios generate`, `tune planner`, `tune controller` print
// them with --json;
// docs/formats.md and docs/schemas/). Built on io's helpers, so a library user
// gets the objects the CLI prints.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/tune/controller_tuning.hpp"
#include "quadtrack/tune/leg_calibration.hpp"
#include "quadtrack/tune/measurements.hpp"
#include "quadtrack/tune/planner_tuning.hpp"

namespace quadtrack::tune {

/// {"a", "theta_offset", "std", "rms", "outliers", "warnings", "parameters",
///  "determined", "correlation", "outlier_lines", "noise_sigma",
///  "outlier_threshold", "measurements", "inliers", "iterations", "converged",
///  "termination"}; `lines` are the measurements' CSV lines (outlier_lines).
nlohmann::json calibrationJson(const CalibrationResult& result, const std::vector<int>& lines);

/// {"file", "count", "noise", "seed", "outliers"} of measurements simulated
/// with `params` and written to `file`.
nlohmann::json simulatedMeasurementsJson(const SimulatedMeasurements& sim,
                                         const MeasurementSimParams& params,
                                         const std::string& file);

/// {"count", "seed", "worlds": [{"file", "obstacles", "across_line", "start",
///  "goal"}]}: `files[i]` is where worlds[i] was written (writeScenarioSet).
nlohmann::json scenarioSetJson(const std::vector<Scenario>& worlds,
                               const std::vector<std::string>& files, std::uint64_t seed);

/// {"worlds", "successes", "success_rate", "success_ci95", "failures",
///  "mean_clearance", "worst_clearance", "length_ratio", "worst_length_ratio",
///  "objective"}; rates and the interval are null for no worlds.
nlohmann::json worldSetStatsJson(const WorldSetStats& stats);

/// The tuned planner section, as its YAML holds it (io::fieldsJson: the
/// required keys, and the method keys where they differ from the defaults).
nlohmann::json plannerSectionJson(const io::PlannerConfig& config);

/// {"params", "before", "after", "holdout", "evaluations", "planner",
///  "min_clearance", "worst_success_clearance", "perturbation", "algorithm",
///  "stages", "worlds", "warnings"} of a tunePlanner run with `params`.
nlohmann::json plannerTuningJson(const PlannerTuningResult& result,
                                 const PlannerTuningParams& params);

/// {"K", "worst_settle_time", "peak_joint_speed", "feasible", "directions":
///  [{"beta", "converged", "settle_time", "peak_joint_speed"}]}; settle times
///  that never come are null.
nlohmann::json gainEvaluationJson(const GainEvaluation& evaluation);

/// The tuned gain's gainEvaluationJson with {"form", "max_joint_speed",
/// "evaluations", "algorithm", "stages", "before" (the leg file's K),
/// "warnings"} of a tuneController run with `params`.
nlohmann::json controllerTuningJson(const ControllerTuningResult& result,
                                    const ControllerTuningParams& params);

/// tune's outputs: calibrate-leg, simulate-measurements, scenarios-generate,
/// tune-planner, tune-controller.
std::vector<io::OutputFormat> outputFormats();

}  // namespace quadtrack::tune
