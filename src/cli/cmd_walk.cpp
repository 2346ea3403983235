// quadtrack walk: the whole robot walks the planned path (docs/commands/walk.md).

#include <iomanip>
#include <memory>
#include <ostream>
#include <sstream>

#include "quadtrack/app/walk_job.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/walk_results.hpp"
#include "src/cli/cli.hpp"

namespace quadtrack::cli {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// One line: which leg, when, where and how far it can go.
std::string beyondReachLine(const app::WalkInputs& in, const ReachViolation& v) {
  std::ostringstream s;
  s << std::setprecision(6) << "quadtrack walk: " << in.robot_source << ": leg " << v.leg_name
    << " cannot follow its foot target at t = " << v.t_s << " s ("
    << (v.swing ? "swing" : "stance") << "): beta = " << v.beta_H_rad
    << " rad in its hip frame, r = " << v.r_m << " m from home, r_max = " << v.r_max_m
    << " m (joint limits and home IK branch; see quadtrack reach --robot)";
  return s.str();
}

// One line: the key to change and the servos' limit.
std::string beyondServosLine(const app::WalkInputs& in, const ServoViolation& v) {
  return "quadtrack walk: " + in.robot_source + ": " + v.key + ": expected " + v.expected +
         ", found " + v.found;
}

void printWalk(std::ostream& out, const app::WalkInputs& in, const app::WalkOutcome& o) {
  const WalkResult& w = o.walk;
  const GaitParams& g = w.schedule.gait;
  out << std::setprecision(6);
  out << "quadtrack walk: scenario " << in.scenario_source << "; robot " << in.robot_source
      << "\n";
  out << "plan:  " << statusName(o.plan.status) << " after " << o.plan.iterations
      << " iterations; path " << o.plan.path_length_m << " m; " << o.steps.size()
      << " crab steps of r = " << in.scenario.step_r_m << " m\n";
  out << "gait:  order " << joined(g.order) << (w.schedule.order_chosen ? " (auto)" : "")
      << "; duty factor " << g.duty_factor << "; cycle " << g.cycle_time_s << " s; swing height "
      << g.swing_height_m << " m; sway " << (g.sway ? "on" : "off") << "; pdot_d feed-forward "
      << (in.options.feed_forward ? "on" : "off") << "\n";
  out << "walk:  " << (w.reached ? "reached" : "did NOT reach") << " the goal: CoM "
      << w.final_distance_m << " m from it after " << w.steps << " crab steps in " << w.cycles
      << " cycles (" << w.duration_s << " s, CoM path " << w.body_path_length_m << " m)\n";
  out << "       " << (w.stable ? "stable" : "NOT stable") << ": min margin "
      << w.min_stability_margin_m << " m at t = " << w.min_margin_time_s
      << " s (gait.min_margin " << in.robot.gait.min_margin_m << " m)";
  if (w.first_unstable) {
    const UnstableEvent& u = *w.first_unstable;
    out << "; first below it at t = " << u.t_s << " s, margin " << u.margin_m << " m, "
        << (u.leg >= 0 ? in.robot.robot.legs[u.leg].name + " in the air"
                       : std::string("four feet down"));
  }
  out << "\n       max tracking error " << w.max_tracking_error_m << " m; max joint speed "
      << w.max_joint_speed_rad_s << " rad/s at t = " << w.max_joint_speed_time_s
      << " s; joint-limit hits " << w.joint_limit_hits << "\n";
  const ServoDemand& d = w.servo_demand;
  out << "servos: planned joint speed max " << d.speed.value << " rad/s (" << d.speed.ratio
      << " of max_speed) at t = " << d.speed.t_s << " s; quasi-static torque max " << d.torque.value
      << " N m (" << d.torque.ratio << " of max_torque) at t = " << d.torque.t_s
      << " s; shortest cycle time within the servos " << d.min_cycle_time_s << " s\n";
}

}  // namespace

void registerWalkCommands(Registry& registry) {
  struct WalkOpts {
    std::string scenario, robot, out = "results_walk";
    bool no_figures = false, allow_unstable = false, json = false, no_feed_forward = false;
  };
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
    registry.select([&registry, o](Streams& s) {
      app::WalkInputs in;
      if (!o->scenario.empty()) {
        in.scenario = io::loadScenario(o->scenario);
        in.scenario_source = o->scenario;
      }
      if (!o->robot.empty()) {
        in.robot = io::loadWalkingRobot(o->robot, o->allow_unstable);
        in.robot_source = o->robot;
        in.robot_path = o->robot;
      }
      in.options.allow_unstable = o->allow_unstable;
      in.options.feed_forward = !o->no_feed_forward;
      for (const WalkExtension& extension : registry.walk_extensions) extension.check(in);
      const app::WalkOutcome outcome = app::computeWalk(in);
      if (outcome.walk.beyond_reach) {
        s.err << beyondReachLine(in, *outcome.walk.beyond_reach) << "\n";
        return kExitBadInput;
      }
      if (outcome.walk.beyond_servos) {
        s.err << beyondServosLine(in, *outcome.walk.beyond_servos) << "\n";
        return kExitBadInput;
      }
      std::optional<WalkAddition> addition;
      app::WalkExtras extras;
      for (const WalkExtension& extension : registry.walk_extensions) {
        extras.stale_names.insert(extras.stale_names.end(), extension.file_names.begin(),
                                  extension.file_names.end());
        if (!addition) addition = extension.run(in, outcome, !o->no_figures);
      }
      if (addition) {
        extras.walk_fields = addition->extras.walk_fields;
        extras.write = addition->extras.write;
      }
      const app::WrittenWalk written =
          app::writeWalk(in, outcome, o->out, !o->no_figures, registry.walk_animator, extras);
      if (o->json) {
        s.out << written.summary["walk"].dump(2) << "\n";
      } else {
        printWalk(s.out, in, outcome);
        if (addition)
          for (const std::string& line : addition->lines) s.out << line << "\n";
        s.out << "results in " << o->out << "/:\n";
        for (const std::string& f : written.files) s.out << "  " << f << "\n";
      }
      if (addition && addition->error_ptr && !addition->error_ptr->empty()) {
        s.err << *addition->error_ptr << "\n";
        return kExitFailure;
      }
      if (!o->no_figures && !written.figures.drawn) {
        s.err << "quadtrack walk: figures not drawn: " << written.figures.error << "\n";
        return kExitFailure;
      }
      if (!o->no_figures && registry.walk_animator && !written.animation.written) {
        s.err << "quadtrack walk: animation not written: " << written.animation.error << "\n";
        return kExitFailure;
      }
      return kExitOk;
    });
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
