#pragma once
// The `quadtrack run` job: plan, step and track one world and leg, compare with
// the paper, and write the results folder. Computation and writing are apart so
// that library users can run the first without touching files.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadtrack/app/figures.hpp"
#include "quadtrack/app/walk_job.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/paper/paper.hpp"

namespace quadtrack::app {

struct RunInputs {
  /// The scenario (the run plans it), the robot and the walk's options: the
  /// inputs of the run's walk as they are.
  WalkInputs walk_inputs;
  io::LegConfig leg{paper::leg(), paper::controller()};
  double step_beta_rad = paper::kStepBeta_rad;  // direction of the simulated leg step
  double step_r_m = paper::kStepR_m;            // its length
  std::string leg_source = "built-in: paper Tables II/III";
  /// The four-legged robot walks the planned path too (`run --no-walk`: not).
  bool walk = true;
};

struct RunOutcome {
  PlanResult plan;
  std::vector<CrabStep> steps;
  TrackResult track;  // one leg step from the leg's home, target fixed (Fig. 10)
  std::vector<paper::PaperCheck> checks;
  /// The robot walking the planned path (its plan is the run's), when asked
  /// for. walk->walk.status says whether it was walked (reach, servos).
  std::optional<WalkOutcome> walk;
};

/// Plans, discretizes and tracks. Throws ParamError for invalid inputs.
RunOutcome computeRun(const RunInputs& inputs);

struct WrittenRun {
  std::vector<std::string> files;  // every file written, summary.json last
  FigureReport figures;            // the paper's and the walk's
  AnimationReport animation;       // the walk's
  nlohmann::json summary;
};

/// What another capability adds to a run (e.g. `run --image`): files (name in
/// the results folder, content) and top-level sections of summary.json.
struct RunExtras {
  std::vector<std::pair<std::string, std::string>> files;
  nlohmann::json summary = nlohmann::json::object();
  /// The walk's animation (a capability that encodes video); empty: none.
  WalkAnimator walk_animator;
};

/// The command a run's results folder belongs to (its marker, io::ResultFolder).
constexpr const char* kRunCommand = "quadtrack run";

/// Writes path.csv, steps.csv, leg_step.csv, the walk's files (writeWalkFiles,
/// when the run walked), the figures (when `draw_figures`),
/// the extra files and summary.json as the results folder `out_dir`, in one
/// transaction (io::ResultFolder): a kill or an error at any point leaves the
/// earlier result there whole. `out_dir` must be new, empty or hold an earlier
/// run. Throws io::InputError when the folder cannot be written.
WrittenRun writeRun(const RunInputs& inputs, const RunOutcome& outcome,
                    const std::string& out_dir, bool draw_figures,
                    const RunExtras& extras = {});
/// The same into `folder`, made (checked and locked) before the work.
WrittenRun writeRun(const RunInputs& inputs, const RunOutcome& outcome, io::ResultFolder& folder,
                    bool draw_figures, const RunExtras& extras = {});

/// The summary.json object: {"plan", "track", "paper_checks", "inputs", "figures"}
/// and, when the run walked, "walk" (walk's summary.json "walk") and "animation".
nlohmann::json runSummary(const RunInputs& inputs, const RunOutcome& outcome,
                          const FigureReport& figures, const AnimationReport* animation = nullptr);

/// `run --json` and its summary.json (runSummary; vision adds `vision`).
io::OutputFormat runOutputFormat();

/// The walk in words for a run: the robot and gait, the walk, the servos
/// ('\n'-terminated lines; walkReport without its inputs and plan).
std::string runWalkReport(const RunInputs& inputs, const RunOutcome& outcome);

}  // namespace quadtrack::app
