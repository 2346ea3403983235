#include "quadtrack/app/paper_job.hpp"


#include "quadtrack/io/files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/io/walk_results.hpp"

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

namespace {

template <typename Archive>
void describeRun(Archive& a, const RunInputs& inputs, const RunOutcome& outcome,
                 const FigureReport& figures, const AnimationReport* animation) {
  using outputs::field;
  using outputs::object;
  const Scenario& scenario = inputs.walk_inputs.scenario;
  a(outputs::embedded("plan", "plan.schema.json",
                      [&] { return io::planJson(outcome.plan, outcome.steps.size()); }));
  a(object("track", [&](auto& t) {
     io::describeTrack(t, outcome.track);
     t(field("beta", inputs.step_beta_rad).unit("rad").doc("the step's direction"));
     t(field("r", inputs.step_r_m).unit("m").doc("the step's length"));
   }).doc("the simulated leg step: track --json's fields without target_reachable, with the step's "
          "beta and r"));
  a(outputs::list("paper_checks", outcome.checks,
                  [](auto& c, const paper::PaperCheck& check) { io::describePaperCheck(c, check); })
        .doc("Table III and section V against the equations"));
  a(object("inputs", [&](auto& i) {
    i(field("scenario", inputs.walk_inputs.scenario_source));
    i(field("leg", inputs.leg_source));
    i(field("start", scenario.start_W).unit("m"));
    i(field("goal", scenario.goal_W).unit("m"));
    i(outputs::list("obstacles", scenario.obstacles, [](auto& o, const CircleObstacle& c) {
      o(field("center", c.center_W).unit("m"));
      o(field("radius", c.radius_m).unit("m"));
    }).items(0, static_cast<long long>(kMaxObstacles)));
    i(field("robot", inputs.walk_inputs.robot_source)
          .nullUnless(inputs.walk)
          .doc("the walking robot's file or built-in name; null with --no-walk (no walk)"));
  }));
  // The objects of walk's summary.json, so that a run's walk reads as a walk's.
  const double step_length_m = walkStepLength(inputs.walk_inputs.robot, scenario.step_r_m);
  a(outputs::embedded("walk", "walk.schema.json",
                      [&] { return io::walkJson(inputs.walk_inputs.robot, outcome.walk->walk, step_length_m); })
        .when(outcome.walk.has_value())
        .doc("the robot walking the planned path: walk --json's object (absent with --no-walk)"));
  static const AnimationReport no_animation;  // the schema's (it describes every key)
  const AnimationReport& walk_animation = animation != nullptr ? *animation : no_animation;
  a(object("animation", [&](auto& r) { describeAnimation(r, walk_animation); })
        .when(outcome.walk && animation != nullptr)
        .doc("the walk's animation, as in walk's summary.json (absent with --no-walk)"));
  a(object("figures", [&](auto& f) { describeFigures(f, figures); }));
}

}  // namespace

nlohmann::json runSummary(const RunInputs& inputs, const RunOutcome& outcome,
                          const FigureReport& figures, const AnimationReport* animation) {
  return io::outputJson([&](auto& a) { describeRun(a, inputs, outcome, figures, animation); });
}

io::OutputFormat runOutputFormat() {
  return {"run", "quadtrack run --json / results/summary.json",
          "The paper end to end (docs/commands/run.md): plan, leg step, the paper's checks, inputs and "
          "figures; the robot walking the path (walk, animation; not with --no-walk); with --image "
          "also what the camera saw.",
          [] {
            const RunInputs inputs;
            const RunOutcome outcome;
            const FigureReport figures;
            return io::OutputSchema::described(
                [&](io::OutputSchema& a) { describeRun(a, inputs, outcome, figures, nullptr); });
          }};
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
      runSummary(inputs, outcome, written.figures, walked ? &written.animation : nullptr);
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
