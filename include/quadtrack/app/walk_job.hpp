#pragma once
// The `quadtrack walk` job: plan the scenario, walk the robot along it
// (simulateWalk), and write the results folder: body.csv, feet.csv,
// joints.csv, footholds.csv, the figures, the animation (when a capability
// that can encode video provides one) and, last, summary.json.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/common/output_fields.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/walk/default_robot.hpp"

namespace quadtrack::app {

struct WalkInputs {
  Scenario scenario = paper::scenario();
  RobotDescription robot = defaultRobot();
  WalkOptions options;
  std::string scenario_source = "built-in: paper section V";
  std::string robot_source = "built-in: default robot (Tables II/III leg, X layout)";
  std::string robot_path;  // the robot file, empty for the built-in robot (its other sections)
  /// The results' staging folder (io::ResultFolder::dir), where what a walk
  /// streams (the closed loop's video) is written as it goes; empty: none.
  std::string stream_dir;
};

struct WalkOutcome {
  PlanResult plan;
  std::vector<CrabStep> steps;
  WalkPlan walk_plan;
  WalkResult walk;
};

/// Plans, discretizes (the scenario's steps.r) and walks. Throws ParamError
/// for invalid inputs; a step beyond reach is walk.status.
WalkOutcome computeWalk(const WalkInputs& inputs);
/// Walks a plan already made (its result and crab steps): computeWalk after
/// planning, for a job that planned the scenario itself (`run`).
WalkOutcome walkPlanned(const WalkInputs& inputs, PlanResult plan, std::vector<CrabStep> steps);

/// The walk in words, as `walk` prints it: the inputs, the plan, the gait, the
/// walk and its stability ('\n'-terminated lines).
std::string walkReport(const WalkInputs& inputs, const WalkOutcome& outcome);
/// Its lines from the gait on: the gait, the walk, its stability, the servos.
std::string walkGaitReport(const WalkInputs& inputs, const WalkOutcome& outcome);

/// One line (no '\n'): which leg cannot follow its foot target, when, where
/// and how far it can go.
std::string beyondReachReport(const WalkInputs& inputs, const ReachViolation& violation);

/// One line (no '\n'): the robot-file key to change and the servos' limit it
/// breaks (docs/commands/walk.md, "servos").
std::string beyondServosReport(const WalkInputs& inputs, const ServoViolation& violation);

/// An animation file and how it went.
struct AnimationReport {
  bool written = false;
  std::string file;   // the path written
  std::string error;  // why not
  int frames = 0;
  double seconds = 0.0;  // playing time
};
/// Writes the animation of a walk to a path (the extension says the format).
using WalkAnimator =
    std::function<AnimationReport(const std::string& path, const WalkInputs&, const WalkOutcome&)>;

struct WrittenWalk {
  std::vector<std::string> files;  // every file written, summary.json last
  FigureReport figures;
  AnimationReport animation;
  nlohmann::json summary;
};

/// The figure names, and every other file a walk writes (so that a new walk
/// removes what an earlier one left).
const std::vector<std::string>& walkFigureNames();
const std::vector<std::string>& walkFileNames();
constexpr const char* kWalkAnimationName = "walk.mp4";

/// What an optional component adds to a walk's folder (physics: the walk
/// under MuJoCo, the closed loop): fields of summary.json's "walk" object,
/// and files it writes itself (after the walk's own, before summary.json).
struct WalkExtras {
  nlohmann::json walk_fields = nlohmann::json::object();
  /// Writes into out_dir, the staging folder (figures only when draw_figures);
  /// returns the paths written. Empty: nothing to write.
  std::function<std::vector<std::string>(const std::string& out_dir, bool draw_figures)> write;
  /// Names an earlier walk with the extension may have left (a walk's folder
  /// is written whole, so nothing is left of an earlier one; kept for callers).
  std::vector<std::string> stale_names;
};

/// The command whose results folder a walk writes (io::ResultFolder's marker).
constexpr const char* kWalkCommand = "quadtrack walk";

/// The walk's own files into `folder`'s staging folder, not committed and
/// without summary.json: body.csv, feet.csv, joints.csv, footholds.csv and,
/// when `draw_figures`, the figures and the animation (encoded while gnuplot
/// draws). What `walk` and `run` (which walks the robot beside the paper's
/// figures) both write. `summary` is left empty.
WrittenWalk writeWalkFiles(const WalkInputs& inputs, const WalkOutcome& outcome,
                           io::ResultFolder& folder, bool draw_figures,
                           const WalkAnimator& animator);

/// Writes the results into `folder` (its staging folder) and commits it: the
/// files listed are named by their final paths. `animator` may be empty (no
/// video capability built): the summary says so. Throws io::InputError when
/// the folder cannot be written.
WrittenWalk writeWalk(const WalkInputs& inputs, const WalkOutcome& outcome,
                      io::ResultFolder& folder, bool draw_figures,
                      const WalkAnimator& animator, const WalkExtras& extras = {});
/// The same into a ResultFolder(out_dir, kWalkCommand) made now.
WrittenWalk writeWalk(const WalkInputs& inputs, const WalkOutcome& outcome,
                      const std::string& out_dir, bool draw_figures,
                      const WalkAnimator& animator, const WalkExtras& extras = {});

/// A results folder's `figures` (run's and walk's summary.json), described once.
template <typename Archive>
void describeFigures(Archive& a, const FigureReport& f) {
  using outputs::field;
  a(field("drawn", f.drawn));
  a(field("files", f.files).doc("the PNG files written"));
  a(field("error", f.error).nullUnless(!f.error.empty()).doc("why not drawn; null when drawn"));
}

/// A results folder's `animation` (the walk's video), described once.
template <typename Archive>
void describeAnimation(Archive& a, const AnimationReport& r) {
  using outputs::field;
  a(field("written", r.written));
  a(field("file", r.file).nullUnless(r.written).doc("null when not written"));
  a(field("frames", r.frames).nonNegative());
  a(field("seconds", r.seconds).nonNegative().unit("s").doc("playing time"));
  a(field("error", r.error).nullUnless(!r.error.empty()).doc("why not written, null when written"));
}

/// {"walk", "plan", "inputs", "figures", "animation"}.
nlohmann::json walkSummary(const WalkInputs& inputs, const WalkOutcome& outcome,
                           const FigureReport* figures, const AnimationReport* animation);

/// Support polygons (floor, counter-clockwise) of the planned stance at each
/// leg lift, in time order.
std::vector<std::vector<Eigen::Vector2d>> liftPolygons(const GaitSchedule& schedule);

}  // namespace quadtrack::app
