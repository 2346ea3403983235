#pragma once
// Scenario and leg YAML files (README "File formats"), SI units. Unknown or
// missing keys, wrong counts, NaN/inf and out-of-domain values are InputErrors.

#include <optional>
#include <string>
#include <vector>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::io {

/// The leg YAML's two sections.
struct LegConfig {
  LegParams leg;
  ControllerParams controller;

  template <typename Archive>
  static void Describe(Archive& a) {
    a(fields::field(kLegSection, &LegConfig::leg).doc("the leg of eq. (9)"));
    a(fields::field(kControllerSection, &LegConfig::controller)
          .doc("the tracking controller of eqs. (12)-(18)"));
  }
};

/// The planner section of a scenario YAML on its own (`planner: {eta, zeta,
/// q_star, d_goal_star, alpha, epsilon, max_iterations, goal_tolerance,
/// max_step}`), as `tune planner --out` writes it and `plan --planner` reads it.
struct PlannerConfig {
  FieldParams field;
  PlannerParams planner;

  template <typename Archive>
  static void Describe(Archive& a) {
    a(fields::group<PlannerConfig>(kPlannerSection,
                                   "the potential's gains and the planner's settings",
                                   fields::flatten(&PlannerConfig::field),
                                   fields::flatten(&PlannerConfig::planner)));
  }
};

/// The robot file's sections that other layers read (quadtrack::physics'
/// PhysicsParams, quadtrack::net's LinkParams): their keys' prefix.
inline constexpr const char kPhysicsSection[] = "physics";
inline constexpr const char kLinkSection[] = "link";

/// The robot file (docs/commands/walk.md#the-robot-file): a leg shared by the
/// hips that have none of their own, the robot, its gait and controller, and
/// the sections of physics and net.
struct RobotFile {
  std::optional<LegParams> leg;
  RobotDescription description;

  template <typename Archive>
  static void Describe(Archive& a) {
    a(fields::field(kLegSection, &RobotFile::leg).optional()
          .doc("shared by every hip without a leg of its own"));
    a(fields::flatten(&RobotFile::description));
    a(fields::external(kPhysicsSection,
                       "walk --physics mujoco and export mjcf (docs/commands/physics.md)"));
    a(fields::external(kLinkSection, "serve and sim: how the robot and the server talk "
                                     "(docs/commands/serve.md#robot-file)"));
  }
};

Scenario loadScenario(const std::string& path);

/// The scenario files a path names: a file itself, or every *.yaml / *.yml of
/// a folder, sorted by name. Throws InputError naming the path for an
/// unreadable folder or one without scenarios.
std::vector<std::string> scenarioFiles(const std::string& path);
Scenario parseScenario(const std::string& yaml_text, const std::string& source);
/// Keyword arguments (docs/python.md, "Keyword arguments"): the text's keys
/// read over `base`, checked as a file's; a key the text leaves out keeps
/// base's value, even one a file must give.
Scenario parseScenarioOver(const Scenario& base, const std::string& yaml_text, const std::string& source);

LegConfig loadLegConfig(const std::string& path);
LegConfig parseLegConfig(const std::string& yaml_text, const std::string& source);
LegConfig parseLegConfigOver(const LegConfig& base, const std::string& yaml_text, const std::string& source);

/// The robot YAML (docs/commands/walk.md): `hips`, each {name, position [m]
/// in the body frame, yaw [rad], mounting (z_up, the default, or z_down),
/// leg (optional, else the top-level `leg` shared by all hips)}, and the
/// optional `body`, `gait` and `controller` sections that `walk` needs
/// (read and checked here when present).
RobotParams loadRobotConfig(const std::string& path);
RobotParams parseRobotConfig(const std::string& yaml_text, const std::string& source);

/// The robot YAML for `walk`: body, gait and controller are required, and the
/// robot must stand and walk: validate(RobotDescription, allow_unstable).
RobotDescription loadWalkingRobot(const std::string& path, bool allow_unstable = false);
RobotDescription parseWalkingRobot(const std::string& yaml_text, const std::string& source,
                                   bool allow_unstable = false);

PlannerConfig loadPlannerConfig(const std::string& path);
PlannerConfig parsePlannerConfig(const std::string& yaml_text, const std::string& source);
PlannerConfig parsePlannerConfigOver(const PlannerConfig& base, const std::string& yaml_text,
                                     const std::string& source);

/// Writes a file that load*() reads back to the same values (every double
/// printed round-trip exact).
std::string toYaml(const Scenario& scenario);
std::string toYaml(const LegConfig& config);
std::string toYaml(const PlannerConfig& config);
/// The robot file of a walking robot: every hip with its own leg, and body,
/// servos, gait and controller (no physics or link section: their layers write those).
std::string toYaml(const RobotDescription& description);

}  // namespace quadtrack::io
