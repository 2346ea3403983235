#pragma once
// What the tune commands print, built by the library (in the manner of Ceres'
// Solver::Summary): each summary holds a result with what it was computed
// for, and describes itself in words (fullReport) and as JSON (toJson, the
// formats of docs/formats.md), so that a C++ caller gets the CLI's words and
// fields.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/tune/controller_tuning.hpp"
#include "quadtrack/tune/leg_calibration.hpp"
#include "quadtrack/tune/measurements.hpp"
#include "quadtrack/tune/optimizer.hpp"
#include "quadtrack/tune/planner_tuning.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

namespace quadtrack::tune {

/// `calibrate leg`: the fit with where it started and the data's file lines.
struct CalibrationSummary {
  CalibrationResult result;
  LegParams start;         // the leg the fit started from
  std::vector<int> lines;  // each measurement's line in its CSV file

  std::string briefReport() const;  ///< the first line, without '\n'
  std::string fullReport() const;   ///< every line, each ending in '\n'
  nlohmann::json toJson() const;    ///< calibrationJson
};

/// Reads the measurements CSV and calibrates `start` on it; errors of the data
/// name the file.
CalibrationSummary calibrateLegCsv(const std::string& measurements_csv, const LegParams& start,
                                   const CalibrationOptions& options);

/// `simulate measurements`: "wrote FILE: N measurements of LEG (...)".
std::string simulatedMeasurementsReport(const SimulatedMeasurements& sim,
                                        const MeasurementSimParams& params,
                                        const std::string& file, const std::string& leg_source);

/// `scenarios generate`: "wrote N worlds to FOLDER/ (...)".
std::string scenarioSetReport(const std::vector<Scenario>& worlds, const ScenarioGenParams& params,
                              const std::string& folder);

/// `tune planner`: the run with its parameters and the worlds' own settings.
struct PlannerTuningSummary {
  PlannerTuningResult result;
  PlannerTuningParams params;
  double worlds_inflation_m = 0.0;       // the first world's planner.navigation.inflation
  double worlds_walk_clearance_m = 0.0;  // its planner.escape.walk_clearance

  std::string fullReport() const;  ///< the stages, the tuned values, the table, the YAML
  nlohmann::json toJson() const;   ///< plannerTuningJson
  std::string plannerYaml() const; ///< the tuned planner section (the --out file)
};

/// `tune controller`: the run with its parameters.
struct ControllerTuningSummary {
  ControllerTuningResult result;
  ControllerTuningParams params;

  std::string fullReport() const;
  nlohmann::json toJson() const;  ///< controllerTuningJson
};

/// A tuning job's progress in words: "LABEL: N/M evaluations (R from the
/// checkpoint), best BEST, about T left" (", done in T" when `done`).
std::string progressReport(const std::string& label, const OptimizationProgress& progress,
                           const std::string& best, bool done);

/// The progress's best evaluation in words.
std::string plannerBestReport(const Evaluation& best, int plans_per_evaluation);
std::string controllerBestReport(const Evaluation& best, bool feasible);

}  // namespace quadtrack::tune
