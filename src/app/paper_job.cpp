#include "quadtrack/app/paper_job.hpp"


#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::app {

RunOutcome computeRun(const RunInputs& inputs) {
  const Scenario& scenario = inputs.walk_inputs.scenario;
  validate(scenario);
  RunOutcome outcome;
  const PotentialField field = makeField(scenario);
  outcome.plan = plan(field, scenario.planner, scenario.start_W);
  outcome.steps = discretizePath(outcome.plan.path_W, scenario.step_r_m);
  outcome.track = simulateCrabStep(inputs.leg.leg, inputs.leg.controller, inputs.step_r_m,
                                   inputs.step_beta_rad);
  outcome.checks = paper::checkPaper(scenario, inputs.leg.leg, inputs.leg.controller,
                                     outcome.track);
  // The walk's plan is the run's: the same field and planner, and the same
  // crab steps unless the robot file states a step length of its own.
  if (inputs.walk) {
    const double step_m = walkStepLength(inputs.walk_inputs.robot, scenario.step_r_m);
    outcome.walk = walkPlanned(inputs.walk_inputs, outcome.plan,
                               step_m == scenario.step_r_m
                                   ? outcome.steps
                                   : discretizePath(outcome.plan.path_W, step_m));
  }
  return outcome;
}

nlohmann::json runSummary(const RunInputs& inputs, const RunOutcome& outcome,
                          const FigureReport* figures, const AnimationReport* animation) {
  const Scenario& scenario = inputs.walk_inputs.scenario;
  nlohmann::json summary;
  summary["plan"] = io::planJson(outcome.plan, outcome.steps.size());
  summary["track"] = io::trackJson(outcome.track);
  summary["track"]["beta"] = inputs.step_beta_rad;
  summary["track"]["r"] = inputs.step_r_m;
  summary["paper_checks"] = io::paperChecksJson(outcome.checks);
  nlohmann::json obstacles = nlohmann::json::array();
  for (const CircleObstacle& o : scenario.obstacles)
    obstacles.push_back({{"center", {o.center_W.x(), o.center_W.y()}}, {"radius", o.radius_m}});
  summary["inputs"] = {
      {"scenario", inputs.walk_inputs.scenario_source},
      {"leg", inputs.leg_source},
      {"start", {scenario.start_W.x(), scenario.start_W.y()}},
      {"goal", {scenario.goal_W.x(), scenario.goal_W.y()}},
      {"obstacles", obstacles},
      {"robot", inputs.walk ? nlohmann::json(inputs.walk_inputs.robot_source) : nlohmann::json(nullptr)},
  };
  if (outcome.walk) {
    // The objects of walk's summary.json, so that a run's walk reads as a walk's.
    const nlohmann::json w = walkSummary(inputs.walk_inputs, *outcome.walk, nullptr, animation);
    summary["walk"] = w["walk"];
    if (animation != nullptr) summary["animation"] = w["animation"];
  }
  if (figures != nullptr) {
    summary["figures"] = {{"drawn", figures->drawn},
                          {"files", figures->files},
                          {"error", figures->error.empty() ? nlohmann::json(nullptr)
                                                           : nlohmann::json(figures->error)}};
  }
  return summary;
}

WrittenRun writeRun(const RunInputs& inputs, const RunOutcome& outcome,
                    const std::string& out_dir, bool draw_figures, const RunExtras& extras) {
  io::ResultFolder folder(out_dir, kRunCommand);
  return writeRun(inputs, outcome, folder, draw_figures, extras);
}

WrittenRun writeRun(const RunInputs& inputs, const RunOutcome& outcome, io::ResultFolder& folder,
                    bool draw_figures, const RunExtras& extras) {
  const std::string& out_dir = folder.path();
  WrittenRun written;
  const auto put = [&](const std::string& name, const std::string& content) {
    io::writeFileAtomic(folder.file(name), content);
    written.files.push_back(folder.finalFile(name));
  };
  put("path.csv", io::pathCsv(outcome.plan.path_W));
  put("steps.csv", io::stepsCsv(outcome.steps));
  put("leg_step.csv", io::trackCsv(outcome.track));
  const bool walked = outcome.walk && outcome.walk->walk.status == WalkStatus::kCompleted;
  if (draw_figures) {
    written.figures = drawFigures(folder.dir(), inputs.walk_inputs.scenario, outcome.plan.path_W,
                                  inputs.leg.leg, outcome.track, out_dir);
    written.files.insert(written.files.end(), written.figures.files.begin(),
                         written.figures.files.end());
  } else {
    written.figures.error = "not requested (--no-figures)";
  }
  WrittenWalk walk;
  if (walked) {
    walk = writeWalkFiles(inputs.walk_inputs, *outcome.walk, folder, draw_figures,
                          extras.walk_animator);
    written.files.insert(written.files.end(), walk.files.begin(), walk.files.end());
    written.figures.files.insert(written.figures.files.end(), walk.figures.files.begin(),
                                 walk.figures.files.end());
    if (draw_figures && written.figures.drawn && !walk.figures.drawn) {
      written.figures.drawn = false;
      written.figures.error = "the walk's figures: " + walk.figures.error;
    }
  }
  written.animation = walk.animation;
  for (const auto& [name, content] : extras.files) put(name, content);
  written.summary =
      runSummary(inputs, outcome, &written.figures, walked ? &written.animation : nullptr);
  for (const auto& [key, section] : extras.summary.items()) written.summary[key] = section;
  put("summary.json", written.summary.dump(2) + "\n");
  folder.commit();
  return written;
}

std::string runWalkReport(const RunInputs& inputs, const RunOutcome& outcome) {
  if (!outcome.walk) return "";
  return "robot: " + inputs.walk_inputs.robot_source + "\n" +
         walkGaitReport(inputs.walk_inputs, *outcome.walk);
}

}  // namespace quadtrack::app
