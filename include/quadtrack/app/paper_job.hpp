#pragma once
// The `quadtrack run` job: plan, step and track one world and leg, compare with
// the paper, and write the results folder. Computation and writing are apart so
// that library users can run the first without touching files.

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "quadtrack/app/figures.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/paper/paper.hpp"

namespace quadtrack::app {

struct RunInputs {
  Scenario scenario = paper::scenario();
  io::LegConfig leg{paper::leg(), paper::controller()};
  double step_beta_rad = paper::kStepBeta_rad;  // direction of the simulated leg step
  double step_r_m = paper::kStepR_m;            // its length
  std::string scenario_source = "built-in: paper section V";
  std::string leg_source = "built-in: paper Tables II/III";
};

struct RunOutcome {
  PlanResult plan;
  std::vector<CrabStep> steps;
  TrackResult track;  // one leg step from the leg's home, target fixed (Fig. 10)
  std::vector<paper::PaperCheck> checks;
};

/// Plans, discretizes and tracks. Throws ParamError for invalid inputs.
RunOutcome computeRun(const RunInputs& inputs);

struct WrittenRun {
  std::vector<std::string> files;  // every file written, summary.json last
  FigureReport figures;
  nlohmann::json summary;
};

/// What another capability adds to a run (e.g. `run --image`): files (name in
/// the results folder, content) and top-level sections of summary.json.
struct RunExtras {
  std::vector<std::pair<std::string, std::string>> files;
  nlohmann::json summary = nlohmann::json::object();
  /// Names an earlier run of another kind may have left that this one must not
  /// appear to have written (removed before anything is written).
  std::vector<std::string> stale_names;
};

/// Writes path.csv, steps.csv, leg_step.csv, the figures (when `draw_figures`),
/// the extra files and, last, summary.json into `out_dir`. Throws
/// io::InputError when the folder cannot be written.
WrittenRun writeRun(const RunInputs& inputs, const RunOutcome& outcome,
                    const std::string& out_dir, bool draw_figures,
                    const RunExtras& extras = {});

/// Removes from `out_dir` what a run writes that vouches for, or is drawn
/// from, the CSVs: summary.json, the figures and their plot/ data, plus
/// `extra_names`. Called before any CSV of a run, a plan or a track is
/// written, so that an earlier run's summary or figures never sit beside new
/// data as if they belonged to it.
void removeRunOutputs(const std::string& out_dir, const std::vector<std::string>& extra_names = {});

/// The summary.json object: {"plan", "track", "paper_checks", "inputs", "figures"}.
nlohmann::json runSummary(const RunInputs& inputs, const RunOutcome& outcome,
                          const FigureReport* figures);

}  // namespace quadtrack::app
