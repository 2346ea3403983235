// quadtrack run | plan | track: the core jobs.

#include <cmath>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>

#include "quadtrack/app/paper_job.hpp"
#include "quadtrack/app/planner_bench.hpp"
#include "src/cli/cli.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::cli {

namespace {

void requireFlag(const char* flag, double value, bool positive) {
  if (positive) {
    requirePositive(flag, value);
  } else {
    requireFinite(flag, value);
  }
}

// The commands whose results folders plan and track write (io::ResultFolder).
constexpr const char* kPlanCommand = "quadtrack plan";
constexpr const char* kTrackCommand = "quadtrack track";

// A planner file replaces the scenario's gains and descent settings.
void usePlanner(const io::PlannerConfig& config, Scenario* scenario) {
  scenario->field = config.field;
  scenario->planner = config.planner;
}

// --- run -----------------------------------------------------------------------

struct RunOpts {
  std::string scenario, planner, leg, robot, out = "results";
  double beta = paper::kStepBeta_rad, r = paper::kStepR_m;
  bool no_figures = false, no_walk = false, json = false;
};

app::RunInputs runInputs(const RunOpts& o) {
  requireFlag("--beta", o.beta, false);
  requireFlag("--r", o.r, true);
  app::RunInputs inputs;
  if (!o.scenario.empty()) {
    inputs.walk_inputs.scenario = io::loadScenario(o.scenario);
    inputs.walk_inputs.scenario_source = o.scenario;
  }
  if (!o.planner.empty()) {
    usePlanner(io::loadPlannerConfig(o.planner), &inputs.walk_inputs.scenario);
    inputs.walk_inputs.scenario_source += ", planner from " + o.planner;
  }
  if (!o.leg.empty()) {
    inputs.leg = io::loadLegConfig(o.leg);
    inputs.leg_source = o.leg;
  }
  inputs.step_beta_rad = o.beta;
  inputs.step_r_m = o.r;
  inputs.walk = !o.no_walk;
  if (!o.robot.empty()) {
    if (o.no_walk)
      throw ParamError("--robot", "no --no-walk with it (the robot file is for the walk)",
                       "--no-walk");
    inputs.walk_inputs.robot = io::loadWalkingRobot(o.robot);
    inputs.walk_inputs.robot_source = o.robot;
  }
  return inputs;
}

// Exit 2 for a walk the robot cannot make (nothing written), as `walk` says it.
std::optional<std::string> walkRefusal(const app::RunInputs& inputs,
                                       const app::RunOutcome& outcome) {
  if (!outcome.walk) return std::nullopt;
  const WalkResult& w = outcome.walk->walk;
  if (w.beyond_reach) return app::beyondReachReport(inputs.walk_inputs, *w.beyond_reach);
  if (w.beyond_servos) return app::beyondServosReport(inputs.walk_inputs, *w.beyond_servos);
  return std::nullopt;
}

// The first failure among the files the run owes (figures, animation).
int runExit(const RunOpts& o, const app::WrittenRun& written, bool animator, Streams& s) {
  if (o.no_figures) return kExitOk;
  if (!written.figures.drawn) {
    s.err << "quadtrack run: figures not drawn: " << written.figures.error << "\n";
    return kExitFailure;
  }
  if (animator && !o.no_walk && !written.animation.written) {
    s.err << "quadtrack run: the walk's animation not written: " << written.animation.error
          << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

void printRun(std::ostream& out, const app::RunInputs& inputs, const app::RunOutcome& outcome,
              const std::optional<RunWorld>& world) {
  out << "quadtrack run: scenario " << inputs.walk_inputs.scenario_source << "; leg " << inputs.leg_source
      << "\n";
  if (world) out << world->line << "\n";
  out << io::planReport(outcome.plan, outcome.steps.size(), inputs.walk_inputs.scenario.step_r_m)
      << io::trackReport(outcome.track, inputs.step_beta_rad, inputs.step_r_m)
      << app::runWalkReport(inputs, outcome) << "paper vs its equations (values in SI units; computed from the equations):\n"
      << io::paperChecksReport(outcome.checks);
}

int runRun(const RunOpts& o, const std::vector<RunExtension>& extensions,
           const app::WalkAnimator& registry_animator, Streams& s) {
  app::RunInputs inputs = runInputs(o);
  std::vector<io::PathArg> input_paths = {{"--scenario", o.scenario},
                                          {"--planner", o.planner},
                                          {"--leg", o.leg},
                                          {"--robot", o.robot}};
  for (const RunExtension& extension : extensions) {
    if (!extension.inputs) continue;
    for (io::PathArg& a : extension.inputs()) input_paths.push_back(std::move(a));
  }
  io::ResultFolder folder({"--out", o.out}, app::kRunCommand, input_paths);
  std::optional<RunWorld> world;
  for (const RunExtension& extension : extensions)
    if (!world) world = extension.world(inputs.walk_inputs.scenario);
  if (world) {
    inputs.walk_inputs.scenario = world->scenario;
    inputs.walk_inputs.scenario_source = world->source + "; settings " + inputs.walk_inputs.scenario_source;
  }
  const app::RunOutcome outcome = app::computeRun(inputs);
  if (const std::optional<std::string> refusal = walkRefusal(inputs, outcome)) {
    s.err << *refusal << "\n";
    return kExitBadInput;
  }
  app::RunExtras extras;
  extras.walk_animator = registry_animator;
  if (world) {
    extras.files = world->files(outcome.plan.path_W, outcome.steps);
    extras.summary[world->summary_key] = world->summary;
  }
  const app::WrittenRun written = app::writeRun(inputs, outcome, folder, !o.no_figures, extras);
  if (o.json) {
    s.out << written.summary.dump(2) << "\n";
  } else {
    printRun(s.out, inputs, outcome, world);
    s.out << "results in " << o.out << "/:\n";
    for (const std::string& f : written.files) s.out << "  " << f << "\n";
  }
  return runExit(o, written, static_cast<bool>(registry_animator), s);
}

void registerRun(Registry& registry) {
  CLI::App* run = registry.app.add_subcommand(
      "run", "The paper end to end: plan, crab steps, one leg step, paper checks, the robot "
             "walking the path, figures");
  auto o = std::make_shared<RunOpts>();
  run->add_option("--scenario", o->scenario, "Scenario YAML (default: the paper's, section V)");
  run->add_option("--planner", o->planner,
                  "Planner YAML (a 'planner' section, e.g. from tune planner) replacing the "
                  "scenario's");
  run->add_option("--leg", o->leg, "Leg YAML (default: the paper's, Tables II/III, K = 5 I)");
  run->add_option("--robot", o->robot,
                  "Robot YAML for the walk (default: the built-in robot, "
                  "examples/config/robot.yaml)");
  {
    OutputFlag f;
    f.example = {"--scenario", "@examples/config/short_walk.yaml", "--no-figures", "--out", "{out}"};
    f.variant = {"--r", "0.03"};
    f.kill_test = true;
    addOutput(registry, run, "--out", o->out, "Results folder", f)->capture_default_str();
  }
  run->add_option("--beta", o->beta, "Direction of the simulated leg step [rad]")
      ->capture_default_str();
  run->add_option("--r", o->r, "Length of the simulated leg step [m]")->capture_default_str();
  run->add_flag("--no-figures", o->no_figures, "Skip the gnuplot figures and the walk's animation");
  run->add_flag("--no-walk", o->no_walk, "Do not walk the four-legged robot along the path");
  run->add_flag("--json", o->json, "Print summary.json's content on stdout");
  run->callback([&registry, o] {
    registry.select([&registry, o](Streams& s) {
      return runRun(*o, registry.run_extensions, registry.walk_animator, s);
    });
  });
}

// --- plan, track -------------------------------------------------------------------

void registerPlan(Registry& registry) {
  struct PlanOpts {
    std::string scenario, planner, out;
    bool json = false;
  };
  auto o = std::make_shared<PlanOpts>();
  CLI::App* cmd = registry.app.add_subcommand("plan", "Gradient descent on the potential field, eq. (8)");
  cmd->add_option("--scenario", o->scenario, "Scenario YAML")->required();
  cmd->add_option("--planner", o->planner,
                  "Planner YAML (a 'planner' section, e.g. from tune planner) replacing the "
                  "scenario's");
  {
    OutputFlag f;
    f.example = {"--scenario", "@examples/config/paper_scenario.yaml", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "Folder for path.csv and steps.csv", f);
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      Scenario scenario = io::loadScenario(o->scenario);
      if (!o->planner.empty()) usePlanner(io::loadPlannerConfig(o->planner), &scenario);
      std::optional<io::ResultFolder> folder;  // checked, locked and staged before the plan
      if (!o->out.empty())
        folder.emplace(io::PathArg{"--out", o->out}, kPlanCommand,
                       std::vector<io::PathArg>{{"--scenario", o->scenario}, {"--planner", o->planner}});
      const PlanResult result = plan(makeField(scenario), scenario.planner, scenario.start_W);
      const std::vector<CrabStep> steps = discretizePath(result.path_W, scenario.step_r_m);
      if (folder) io::writePlanFolder(*folder, result, steps);
      if (o->json) {
        s.out << io::planJson(result, steps.size()).dump() << "\n";
      } else {
        s.out << io::planReport(result, steps.size(), scenario.step_r_m);
        if (!o->out.empty())
          s.out << "wrote " << io::joinPath(o->out, "path.csv") << ", "
                << io::joinPath(o->out, "steps.csv") << "\n";
      }
      return kExitOk;
    });
  });
}

struct TrackOpts {
  std::string leg, out;
  double beta = paper::kStepBeta_rad, r = paper::kStepR_m;
  bool json = false;
};

int runTrack(const TrackOpts& o, Streams& s) {
  requireFlag("--beta", o.beta, false);
  requireFlag("--r", o.r, true);
  const io::LegConfig config = io::loadLegConfig(o.leg);
  std::optional<io::ResultFolder> folder;  // checked, locked and staged before the step
  if (!o.out.empty()) folder.emplace(io::PathArg{"--out", o.out}, kTrackCommand, std::vector<io::PathArg>{{"--leg", o.leg}});
  const TrackResult result = simulateCrabStep(config.leg, config.controller, o.r, o.beta);
  if (folder) io::writeTrackFolder(*folder, result);
  // The controller runs whatever the target; a target the leg cannot
  // reach is worth saying before anyone reads the trajectory.
  const bool reachable = reachableWithinLimits(config.leg, result.p_desired_H);
  if (!reachable)
    s.err << "track: warning: the target is beyond the leg's reach (no joint solution within "
             "the limits; see quadtrack reach)\n";
  if (o.json) {
    s.out << io::trackJson(result, reachable).dump() << "\n";
  } else {
    s.out << io::trackReport(result, o.beta, o.r);
    if (!o.out.empty()) s.out << "wrote " << io::joinPath(o.out, "leg_step.csv") << "\n";
  }
  return kExitOk;
}

void registerTrack(Registry& registry) {
  auto o = std::make_shared<TrackOpts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "track", "One crab step of one leg from its home with the backstepping controller");
  cmd->add_option("--leg", o->leg, "Leg YAML")->required();
  cmd->add_option("--beta", o->beta, "Step direction [rad], from +y towards +x")
      ->capture_default_str();
  cmd->add_option("--r", o->r, "Step length [m]")->capture_default_str();
  {
    OutputFlag f;
    f.example = {"--leg", "@examples/config/paper_leg.yaml", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "Folder for leg_step.csv", f);
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) { return runTrack(*o, s); });
  });
}

// --- bench planners ------------------------------------------------------------

struct BenchOpts {
  std::vector<std::string> scenarios;
  std::string out;
  app::PlannerBenchSettings settings;
  bool json = false, no_figures = false;
};

int runBenchPlanners(const BenchOpts& o, Streams& s) {
  const FlagMap flags = flagsOf<app::PlannerBenchSettings>();
  withFlags(flags, [&] { fields::validate(o.settings, ""); });  // before reading the worlds
  std::optional<io::ResultFolder> folder;  // checked, locked and staged before the bench
  if (!o.out.empty()) {
    std::vector<io::PathArg> inputs;
    for (const std::string& path : o.scenarios) inputs.push_back({"--scenarios", path});
    folder.emplace(io::PathArg{"--out", o.out}, app::kPlannerBenchCommand, inputs);
  }
  std::vector<app::BenchWorld> worlds;
  for (const std::string& path : o.scenarios)
    for (const std::string& f : io::scenarioFiles(path)) worlds.push_back({f, io::loadScenario(f)});
  const app::PlannerBench bench = withFlags(flags, [&] {
    return app::benchPlanners(worlds, o.settings);
  });
  std::vector<std::string> files;
  app::FigureReport figure;
  if (folder) figure = app::writePlannerBench(*folder, bench, worlds, !o.no_figures, &files);
  if (o.json) {
    s.out << app::plannerBenchJson(bench, worlds).dump() << "\n";
  } else {
    s.out << "bench planners: " << worlds.size() << " worlds, success = reached with "
          << "clearance >= " << o.settings.min_clearance_m << " m\n"
          << app::plannerBenchTable(bench) << "figure world: "
          << worlds[static_cast<std::size_t>(bench.figure_world)].name << "\n";
    for (const std::string& f : files) s.out << "wrote " << f << "\n";
  }
  if (!o.out.empty() && !o.no_figures && !figure.drawn) {
    s.err << "bench planners: figure not drawn: " << figure.error << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

void registerBenchPlanners(Registry& registry) {
  auto o = std::make_shared<BenchOpts>();
  CLI::App* group = commandGroup(registry.app, "bench", "Compare the planner methods over worlds");
  CLI::App* cmd = group->add_subcommand(
      "planners", "Every planner method (gradient, escape, navigation; FIRAS and Ge-Cui) over "
                  "a set of worlds: success, length ratio, clearance, time per plan");
  cmd->add_option("--scenarios", o->scenarios, "Scenario files or folders of them")->required();
  using Settings = app::PlannerBenchSettings;
  cmd->add_option(flagName(&Settings::min_clearance_m), o->settings.min_clearance_m,
                  "A plan succeeds when it reaches the goal at least this far from every "
                  "obstacle [m]")
      ->capture_default_str();
  {
    OutputFlag f;
    f.example = {"--scenarios", "@tests/data/scenario_saddle.yaml", "--out", "{out}"};
    f.variant = {"--min-clearance", "0.2"};
    f.kill_test = true;
    addOutput(registry, cmd, "--out", o->out, "Folder for planners.csv and the figure planner_paths.png", f);
  }
  cmd->add_option_function<int>(
      flagName(&Settings::figure_world), [o](int world) { o->settings.figure_world = world; },
      "Index of the world drawn (default: the first where gradient fails)");
  cmd->add_flag("--no-figures", o->no_figures, "With --out: skip the figure");
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) { return runBenchPlanners(*o, s); });
  });
}

}  // namespace

void registerCoreCommands(Registry& registry) {
  registry.output_formats.push_back(app::runOutputFormat());
  registry.output_formats.push_back(app::plannerBenchOutputFormat());
  registerRun(registry);
  registerPlan(registry);
  registerTrack(registry);
  registerBenchPlanners(registry);
}

}  // namespace quadtrack::cli
