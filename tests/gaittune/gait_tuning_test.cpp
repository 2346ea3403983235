#include "quadtrack/gaittune/gait_tuning.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/tune/checkpoint.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
using gaittune::GaitTuningParams;
namespace fs = std::filesystem;

namespace {

// Short walks keep each evaluation (three worlds, kinematic and MuJoCo) near a second.
constexpr int kWalkSteps = 3;
constexpr int kEvaluations = 8;

// Worlds without obstacles, each walked straight in another crab direction.
std::vector<tune::TuningWorld> worlds() {
  std::vector<tune::TuningWorld> out;
  const double goals[4][2] = {{0.3, 0.1}, {-0.2, 0.25}, {0.1, -0.3}, {-0.3, -0.1}};
  for (int k = 0; k < 4; ++k) {
    Scenario s;
    s.start_W = Eigen::Vector2d::Zero();
    s.goal_W = Eigen::Vector2d(goals[k][0], goals[k][1]);
    out.push_back({"world_" + std::to_string(k), s});
  }
  return out;
}

GaitTuningParams shortParams() {
  GaitTuningParams p;
  p.walk_steps = kWalkSteps;
  p.max_evaluations = kEvaluations;
  return p;
}

std::vector<WalkPlan> plans() {
  std::vector<WalkPlan> out;
  for (const tune::TuningWorld& w : worlds()) {
    const PlanResult r = plan(makeField(w.scenario), w.scenario.planner, w.scenario.start_W);
    std::vector<CrabStep> steps = discretizePath(r.path_W, w.scenario.step_r_m);
    steps.resize(kWalkSteps);
    out.push_back(WalkPlan{steps, steps.back().end_W, 0.02});
  }
  return out;
}

}  // namespace

TEST_CASE("tune gait walks faster than the robot file's gait, every constraint held on the held-out world, and resumes to the same gait") {
  const fs::path ckpt = test::scratchPath("gait_tuning_ckpt");
  fs::remove(ckpt);
  const RobotDescription robot = defaultRobot();
  const GaitTuningParams p = shortParams();
  const std::string job = gaittune::gaitTuningJob(worlds(), robot, physics::PhysicsParams{}, p);
  gaittune::GaitTuningResult first;
  {
    tune::EvaluationJournal journal(ckpt.string(), job);
    first = gaittune::tuneGait(worlds(), robot, physics::PhysicsParams{}, p, &journal);
  }
  MESSAGE("speed " << first.training_start.speed_m_s << " -> " << first.training_tuned.speed_m_s
                   << " m/s; cycle " << first.tuned.cycle_time_s << " s, duty " << first.tuned.duty_factor
                   << ", swing " << first.tuned.swing_height_m << " m; slip "
                   << first.training_tuned.max_mean_slip_m << " m");
  CHECK(first.evaluations == kEvaluations);
  CHECK(first.training.size() == 3);
  CHECK(first.holdout.size() == 1);
  CHECK_FALSE(first.kept_start);
  CHECK(first.training_tuned.speed_m_s > first.training_start.speed_m_s);
  CHECK(first.training_tuned.feasible());
  CHECK(first.holdout_tuned.feasible());
  CHECK(first.holdout_tuned.physics_walks == 1);
  CHECK(first.holdout_tuned.falls == 0);
  CHECK(first.holdout_tuned.max_mean_slip_m <= p.max_mean_slip_m);
  CHECK(first.holdout_tuned.speed_ratio <= 1.0);
  CHECK(first.holdout_tuned.min_margin_m >= robot.gait.min_margin_m);
  // Speed along the path is the crab steps' length over the walk's duration:
  // with the order and footholds fixed, a shorter cycle walks faster.
  CHECK(first.tuned.cycle_time_s < robot.gait.cycle_time_s);
  // Every tuned value within its bounds, and the body height one the legs stand at.
  const auto within = [](double v, const gaittune::Range& r) { return v >= r.min && v <= r.max; };
  RobotDescription tuned = robot;
  tuned.gait = first.tuned;
  CHECK(within(first.tuned.cycle_time_s, p.cycle_time_s));
  CHECK(within(first.tuned.duty_factor, p.duty_factor));
  CHECK(within(first.tuned.swing_height_m, p.swing_height_m));
  CHECK(within(walkBodyHeight(tuned), p.body_height_m));
  CHECK(within(first.tuned.sway_slack_m, p.sway_slack_m));
  CHECK(within(first.tuned.sway_spread, p.sway_spread));
  CHECK_NOTHROW(validate(tuned));
  CHECK(first.holdout_tuned.beyond_reach == 0);
  CHECK(first.holdout_tuned.torque_ratio <= 1.0);
  CHECK(first.holdout_tuned.stance_contact_losses == 0);

  tune::EvaluationJournal journal(ckpt.string(), job);
  CHECK(journal.loaded() == static_cast<std::size_t>(kEvaluations));
  const gaittune::GaitTuningResult again =
      gaittune::tuneGait(worlds(), robot, physics::PhysicsParams{}, p, &journal);
  CHECK(again.replayed == kEvaluations);
  CHECK(again.tuned.cycle_time_s == first.tuned.cycle_time_s);
  CHECK(again.tuned.duty_factor == first.tuned.duty_factor);
  CHECK(again.tuned.swing_height_m == first.tuned.swing_height_m);
  CHECK(again.tuned.body_height_m == first.tuned.body_height_m);
  CHECK(again.tuned.sway_slack_m == first.tuned.sway_slack_m);
  CHECK(again.tuned.sway_spread == first.tuned.sway_spread);
  CHECK(std::isnan(again.evaluations_per_s));  // nothing computed
  fs::remove(ckpt);
}

TEST_CASE("the worlds' outcomes are the same on one and on two threads") {
  const std::vector<WalkPlan> ps = plans();
  const RobotDescription robot = defaultRobot();
  const auto one = gaittune::walkWorlds(ps, robot, physics::PhysicsParams{}, shortParams(), 1);
  const auto two = gaittune::walkWorlds(ps, robot, physics::PhysicsParams{}, shortParams(), 2);
  REQUIRE(one.size() == two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    CHECK(one[i].physics);
    CHECK(one[i].speed_m_s == two[i].speed_m_s);
    CHECK(one[i].mean_slip_m == two[i].mean_slip_m);
    CHECK(one[i].min_contact_margin_m == two[i].min_contact_margin_m);
    CHECK(one[i].constraint == two[i].constraint);
  }
}

TEST_CASE("a gait beyond the servos breaks a constraint and is not walked under MuJoCo") {
  RobotDescription robot = defaultRobot();
  robot.gait.cycle_time_s = 1.0;  // planned joint speed about 2.2 / 1.78 of the servos'
  const auto out = gaittune::walkWorlds({plans().front()}, robot, physics::PhysicsParams{}, shortParams(), 1);
  REQUIRE(out.size() == 1);
  CHECK(out[0].speed_ratio > 1.0);
  CHECK(out[0].constraint == doctest::Approx(out[0].speed_ratio - 1.0));
  CHECK_FALSE(out[0].physics);
  // The set's slip is unknown, not 0: no world was walked under MuJoCo.
  CHECK(std::isnan(gaittune::summarize(out).mean_slip_m));
}

TEST_CASE("tune gait's bad parameters name the field") {
  const auto key = [](const GaitTuningParams& p) {
    try {
      gaittune::tuneGait(worlds(), defaultRobot(), physics::PhysicsParams{}, p, nullptr);
    } catch (const ParamError& e) {
      return e.key();
    }
    return std::string("none");
  };
  GaitTuningParams p = shortParams();
  p.cycle_time_s = {0.5, 2.0};  // the robot's 2.2 s outside
  CHECK(key(p) == "cycle_time");
  p = shortParams();
  p.duty_factor = {0.7, 0.9};  // two feet up below 3/4
  CHECK(key(p) == "duty_factor");
  p = shortParams();
  p.walk_steps = 0;
  CHECK(key(p) == "walk_steps");
  p = shortParams();
  p.max_mean_slip_m = 0.0;
  CHECK(key(p) == "max_mean_slip");
  p = shortParams();
  p.body_height_m = {0.06, 0.07};  // the default robot stands at 0.0576 m
  CHECK(key(p) == "body_height");
  p = shortParams();
  p.sway_spread = {0.0, 1.5};
  CHECK(key(p) == "sway_spread");
  p = shortParams();
  p.sway_slack_m = {0.003, 0.01};  // the default 0.002 m outside
  CHECK(key(p) == "sway_slack");
}

TEST_CASE("the tuned robot file is the input with the gait's tuned values changed") {
  const std::string path = std::string(QUADTRACK_SOURCE_DIR) + "/examples/config/robot.yaml";
  const std::string text = io::readInputFile(path, "a robot file");
  GaitParams g = defaultRobot().gait;
  g.cycle_time_s = 1.8123456789012345;
  g.duty_factor = 0.8712345;
  g.swing_height_m = 0.0151;
  g.body_height_m = 0.0523456789;
  g.sway_slack_m = 0.0037;
  g.sway_spread = 0.8125;
  const fs::path out = test::scratchPath("tuned_robot.yaml");
  io::writeFileAtomic(out.string(), gaittune::tunedRobotYaml(text, path, g));
  const RobotDescription tuned = io::loadWalkingRobot(out.string());
  const RobotDescription original = io::loadWalkingRobot(path);
  CHECK(tuned.gait.cycle_time_s == g.cycle_time_s);
  CHECK(tuned.gait.duty_factor == g.duty_factor);
  CHECK(tuned.gait.swing_height_m == g.swing_height_m);
  CHECK(tuned.gait.body_height_m == g.body_height_m);
  CHECK(tuned.gait.sway_slack_m == g.sway_slack_m);
  CHECK(tuned.gait.sway_spread == g.sway_spread);
  CHECK(tuned.gait.min_margin_m == original.gait.min_margin_m);
  CHECK(tuned.gait.sway == original.gait.sway);
  REQUIRE(tuned.robot.legs.size() == original.robot.legs.size());
  for (std::size_t i = 0; i < tuned.robot.legs.size(); ++i) {
    CHECK(tuned.robot.legs[i].name == original.robot.legs[i].name);
    CHECK(tuned.robot.legs[i].p_BH_m == original.robot.legs[i].p_BH_m);
    CHECK(tuned.robot.legs[i].leg.home_rad == original.robot.legs[i].leg.home_rad);
  }
  CHECK(tuned.robot.servos.max_speed_rad_s == original.robot.servos.max_speed_rad_s);
  CHECK(tuned.controller.K == original.controller.K);
  fs::remove(out);
  CHECK_THROWS_AS(gaittune::tunedRobotYaml("leg: {a: [1, 2, 3]}\n", "L.yaml", g), io::InputError);
}
