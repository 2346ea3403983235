// quadtrack walk: the whole robot walks the planned path (docs/commands/walk.md; its report:
// quadtrack/app/walk_job.hpp).

#include <memory>
#include <optional>
#include <ostream>

#include "quadtrack/app/walk_job.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/walk_results.hpp"
#include "src/cli/cli.hpp"

namespace quadtrack::cli {

namespace {

struct WalkOpts {
  std::string scenario, robot, out = "results_walk";
  bool no_figures = false, allow_unstable = false, json = false, no_feed_forward = false;
};

app::WalkInputs walkInputs(const WalkOpts& o) {
  app::WalkInputs in;
  if (!o.scenario.empty()) {
    in.scenario = io::loadScenario(o.scenario);
    in.scenario_source = o.scenario;
  }
  if (!o.robot.empty()) {
    in.robot = io::loadWalkingRobot(o.robot, o.allow_unstable);
    in.robot_source = o.robot;
    in.robot_path = o.robot;
  }
  in.options.allow_unstable = o.allow_unstable;
  in.options.feed_forward = !o.no_feed_forward;
  return in;
}

// The first failure among the files the walk owes (figures, animation).
int walkExit(const WalkOpts& o, const Registry& registry, const std::optional<WalkAddition>& addition,
             const app::WrittenWalk& written, Streams& s) {
  if (addition && addition->error_ptr && !addition->error_ptr->empty()) {
    s.err << *addition->error_ptr << "\n";
    return kExitFailure;
  }
  if (!o.no_figures && !written.figures.drawn) {
    s.err << "quadtrack walk: figures not drawn: " << written.figures.error << "\n";
    return kExitFailure;
  }
  if (!o.no_figures && registry.walk_animator && !written.animation.written) {
    s.err << "quadtrack walk: animation not written: " << written.animation.error << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

int runWalk(const WalkOpts& o, const Registry& registry, Streams& s) {
  const app::WalkInputs in = walkInputs(o);
  for (const WalkExtension& extension : registry.walk_extensions) extension.check(in);
  const app::WalkOutcome outcome = app::computeWalk(in);
  if (outcome.walk.beyond_reach) {
    s.err << app::beyondReachReport(in, *outcome.walk.beyond_reach) << "\n";
    return kExitBadInput;
  }
  if (outcome.walk.beyond_servos) {
    s.err << app::beyondServosReport(in, *outcome.walk.beyond_servos) << "\n";
    return kExitBadInput;
  }
  std::optional<WalkAddition> addition;
  app::WalkExtras extras;
  for (const WalkExtension& extension : registry.walk_extensions) {
    extras.stale_names.insert(extras.stale_names.end(), extension.file_names.begin(),
                              extension.file_names.end());
    if (!addition) addition = extension.run(in, outcome, !o.no_figures);
  }
  if (addition) {
    extras.walk_fields = addition->extras.walk_fields;
    extras.write = addition->extras.write;
  }
  const app::WrittenWalk written =
      app::writeWalk(in, outcome, o.out, !o.no_figures, registry.walk_animator, extras);
  if (o.json) {
    s.out << written.summary["walk"].dump(2) << "\n";
  } else {
    s.out << app::walkReport(in, outcome);
    if (addition)
      for (const std::string& line : addition->lines) s.out << line << "\n";
    s.out << "results in " << o.out << "/:\n";
    for (const std::string& f : written.files) s.out << "  " << f << "\n";
  }
  return walkExit(o, registry, addition, written, s);
}

}  // namespace

void registerWalkCommands(Registry& registry) {
  auto o = std::make_shared<WalkOpts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "walk", "The whole robot walks the planned path: four-leg crab gait, static stability, "
              "every leg tracked by the backstepping controller");
  cmd->add_option("--scenario", o->scenario, "Scenario YAML (default: the paper's, section V)");
  cmd->add_option("--robot", o->robot,
                  "Robot YAML with body, hips, leg, gait and controller (default: the built-in "
                  "robot, examples/config/robot.yaml)");
  cmd->add_option("--out", o->out, "Results folder")->capture_default_str();
  cmd->add_flag("--no-figures", o->no_figures, "Skip the figures and the animation");
  cmd->add_flag("--allow-unstable", o->allow_unstable,
                "Walk a duty factor below 0.75 (statically unstable) for analysis");
  cmd->add_flag("--no-feed-forward", o->no_feed_forward,
                "Track without pdot_d (qdot = J^+ K e), for comparison");
  cmd->add_flag("--json", o->json, "Print summary.json's \"walk\" object on stdout");
  cmd->callback([&registry, o] {
    registry.select([&registry, o](Streams& s) { return runWalk(*o, registry, s); });
  });
}

void registerPhysicsUnavailable(Registry& registry) {
  CLI::App* walk = registry.app.get_subcommand("walk");
  auto given = std::make_shared<std::vector<std::string>>();
  for (const char* flag : {"--physics", "--camera"})
    walk->add_option_function<std::string>(
        flag, [given, flag](const std::string&) { given->push_back(flag); },
        "Needs a build with MuJoCo (QUADTRACK_WITH_PHYSICS)");
  walk->add_flag_function(
      "--closed-loop", [given](std::int64_t) { given->push_back("--closed-loop"); },
      "Needs a build with MuJoCo (QUADTRACK_WITH_PHYSICS)");
  WalkExtension extension;
  extension.check = [given](const app::WalkInputs&) {
    if (!given->empty())
      throw ParamError(given->front(), "a build with MuJoCo (cmake -DQUADTRACK_WITH_PHYSICS=ON, Debian's libmujoco-dev)",
                       "this build has no physics");
  };
  extension.run = [](const app::WalkInputs&, const app::WalkOutcome&, bool) { return std::optional<WalkAddition>(); };
  registry.walk_extensions.push_back(std::move(extension));
}

}  // namespace quadtrack::cli
