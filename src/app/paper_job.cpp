#include "quadtrack/app/paper_job.hpp"


#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::app {

RunOutcome computeRun(const RunInputs& inputs) {
  validate(inputs.scenario);
  RunOutcome outcome;
  const PotentialField field = makeField(inputs.scenario);
  outcome.plan = plan(field, inputs.scenario.planner, inputs.scenario.start_W);
  outcome.steps = discretizePath(outcome.plan.path_W, inputs.scenario.step_r_m);
  outcome.track = simulateCrabStep(inputs.leg.leg, inputs.leg.controller, inputs.step_r_m,
                                   inputs.step_beta_rad);
  outcome.checks = paper::checkPaper(inputs.scenario, inputs.leg.leg, inputs.leg.controller,
                                     outcome.track);
  return outcome;
}

nlohmann::json runSummary(const RunInputs& inputs, const RunOutcome& outcome,
                          const FigureReport* figures) {
  nlohmann::json summary;
  summary["plan"] = io::planJson(outcome.plan, outcome.steps.size());
  summary["track"] = io::trackJson(outcome.track);
  summary["track"]["beta"] = inputs.step_beta_rad;
  summary["track"]["r"] = inputs.step_r_m;
  summary["paper_checks"] = io::paperChecksJson(outcome.checks);
  nlohmann::json obstacles = nlohmann::json::array();
  for (const CircleObstacle& o : inputs.scenario.obstacles)
    obstacles.push_back({{"center", {o.center_W.x(), o.center_W.y()}}, {"radius", o.radius_m}});
  summary["inputs"] = {
      {"scenario", inputs.scenario_source},
      {"leg", inputs.leg_source},
      {"start", {inputs.scenario.start_W.x(), inputs.scenario.start_W.y()}},
      {"goal", {inputs.scenario.goal_W.x(), inputs.scenario.goal_W.y()}},
      {"obstacles", obstacles},
  };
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
  if (draw_figures) {
    written.figures = drawFigures(folder.dir(), inputs.scenario, outcome.plan.path_W,
                                  inputs.leg.leg, outcome.track, out_dir);
    written.files.insert(written.files.end(), written.figures.files.begin(),
                         written.figures.files.end());
  } else {
    written.figures.error = "not requested (--no-figures)";
  }
  for (const auto& [name, content] : extras.files) put(name, content);
  written.summary = runSummary(inputs, outcome, &written.figures);
  for (const auto& [key, section] : extras.summary.items()) written.summary[key] = section;
  put("summary.json", written.summary.dump(2) + "\n");
  folder.commit();
  return written;
}

}  // namespace quadtrack::app
