#include "quadtrack/gaittune/gait_tuning.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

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

std::vector<gaittune::TuningWalk> plans() {
  std::vector<gaittune::TuningWalk> out;
  for (const tune::TuningWorld& w : worlds()) {
    const PlanResult r = plan(makeField(w.scenario), w.scenario.planner, w.scenario.start_W);
    out.push_back(gaittune::TuningWalk{r.path_W, w.scenario.step_r_m, 0.02, kWalkSteps});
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
  // A point asked for twice (COBYLA starts at the cycle search's best) is recorded once.
  CHECK(journal.loaded() == static_cast<std::size_t>(kEvaluations - first.replayed));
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
  const std::vector<gaittune::TuningWalk> ps = plans();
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

namespace {

// A gait problem without walks: shape s walks at cycle T when T >= servo[s]
// (its servos) and T >= slip[s] (the slip bound), each violation linear in
// 1/T as the measured slip is (docs/commands/tune.md#gait-tuning).
struct ModelGaits {
  std::vector<double> servo, slip;
  tune::Evaluation at(const std::vector<double>& x) const {
    const auto s = static_cast<std::size_t>(std::lround(x[1]));
    return {-1.0 / x[0], std::max(servo[s] / x[0] - 1.0, slip[s] / x[0] - 1.0)};
  }
};

}  // namespace

TEST_CASE("the cycle search finds the fastest feasible cycle of the model's shapes within its budget") {
  // Shape index in x[1]; the fastest for the servos (0) is not the fastest
  // for the slip: shape 2 walks at 1.4 s, the others at 1.5 s or slower.
  const ModelGaits model{{1.1, 1.3, 1.2, 1.5, 1.25, 2.6}, {1.8, 1.6, 1.4, 1.3, 1.7, 1.0}};
  std::vector<std::vector<double>> shapes;
  for (std::size_t s = 0; s < model.servo.size(); ++s) shapes.push_back({2.2, double(s), 0, 0, 0, 0});
  const std::vector<double> lower{0.8, 0, 0, 0, 0, 0}, upper{3, 5, 1, 1, 1, 1};
  const auto run = [&](int budget, std::vector<std::vector<double>>* asked) {
    const tune::StageEvaluator evaluate = [&](const std::vector<double>& x) -> std::optional<tune::Evaluation> {
      if (static_cast<int>(asked->size()) >= budget) return std::nullopt;
      asked->push_back(x);
      return model.at(x);
    };
    const gaittune::ServoCycleOf servo = [&](const std::vector<double>& x) {
      return model.servo[static_cast<std::size_t>(std::lround(x[1]))];
    };
    return gaittune::cycleSearch(shapes, model.servo, lower, upper, 2.2, budget, evaluate, servo);
  };
  std::vector<std::vector<double>> asked;
  const std::string words = run(28, &asked);
  MESSAGE(words << " in " << asked.size() << " evaluations");
  double best = 1e9, best_shape = -1;
  for (const auto& x : asked)
    if (model.at(x).constraint <= 0.0 && x[0] < best) best = x[0], best_shape = x[1];
  CHECK(best_shape == 2);
  CHECK(best >= 1.4);
  CHECK(best <= 1.4 * 1.01);
  CHECK(asked.size() <= 28);
  CHECK(words.find("fastest feasible cycle") != std::string::npos);
  // Five shapes are within the servos at the probe cycle sqrt(1.1 * 2.2) s.
  CHECK(words.find("5 of the 5 within the servos at 1.556 s") != std::string::npos);
  // The same inputs, the same points (MPI ranks run it side by side).
  std::vector<std::vector<double>> again;
  CHECK(run(28, &again) == words);
  CHECK(again == asked);
  // A small budget still ends with a feasible point faster than the start.
  std::vector<std::vector<double>> few;
  run(4, &few);
  CHECK(few.size() == 4);
  bool faster = false;
  for (const auto& x : few) faster = faster || (model.at(x).constraint <= 0.0 && x[0] < 2.2);
  CHECK(faster);
}

TEST_CASE("the shape design keeps the start first, lies within the bounds and follows the seed") {
  const std::vector<double> x{2.2, 0.86, 0.02, 0.0576, 0.002, 0.0};
  const GaitTuningParams p;
  const std::vector<double> lower{p.cycle_time_s.min, p.duty_factor.min, p.swing_height_m.min,
                                  p.body_height_m.min, p.sway_slack_m.min, p.sway_spread.min};
  const std::vector<double> upper{p.cycle_time_s.max, p.duty_factor.max, p.swing_height_m.max,
                                  p.body_height_m.max, p.sway_slack_m.max, p.sway_spread.max};
  const auto a = gaittune::shapeDesign(x, lower, upper, 32, 1);
  REQUIRE(a.size() == 32);
  CHECK(a[0] == x);
  for (const auto& s : a) {
    CHECK(s[0] == x[0]);
    for (std::size_t d = 1; d < 6; ++d) {
      CHECK(s[d] >= lower[d]);
      CHECK(s[d] <= upper[d]);
    }
  }
  CHECK(gaittune::shapeDesign(x, lower, upper, 32, 1) == a);
  CHECK(gaittune::shapeDesign(x, lower, upper, 32, 2) != a);
  // A low-discrepancy design: every fifth of every value's range is visited.
  for (std::size_t d = 1; d < 6; ++d)
    for (int bin = 0; bin < 5; ++bin) {
      int n = 0;
      for (std::size_t i = 1; i < a.size(); ++i)
        n += std::floor(5 * (a[i][d] - lower[d]) / (upper[d] - lower[d])) == bin;
      CHECK(n >= 4);
    }
}

TEST_CASE("a shape's servo-limited cycle is the walk's shortest cycle within the servos, at any cycle") {
  const std::vector<gaittune::TuningWalk> ps = plans();
  const RobotDescription robot = defaultRobot();
  const std::vector<double> x{2.2, 0.84, 0.012, walkBodyHeight(robot), 0.002, 0.5};
  std::vector<double> slower = x;
  slower[0] = 2.9;
  const std::vector<double> one = gaittune::servoCycles({x, slower}, ps, robot, 1);
  const std::vector<double> two = gaittune::servoCycles({x, slower}, ps, robot, 2);
  CHECK(one == two);
  // The planned rates scale as 1/T: the same shape's limit at 2.2 s and 2.9 s
  // differs only by where the 5 ms samples fall.
  CHECK(one[1] == doctest::Approx(one[0]).epsilon(0.01));
  double walked = 0.0;
  RobotDescription d = robot;
  d.gait.duty_factor = x[1];
  d.gait.swing_height_m = x[2];
  d.gait.sway_spread = x[5];
  for (const gaittune::TuningWalk& w : ps)
    walked = std::max(walked, simulateWalk(d, gaittune::walkPlanOf(w, d)).servo_demand.min_cycle_time_s);
  CHECK(one[0] == walked);
  // Beyond reach at any cycle: a swing apex the legs cannot lift to.
  std::vector<double> high = x;
  high[2] = 0.2;
  CHECK(std::isinf(gaittune::servoCycles({high}, ps, robot, 1)[0]));
}

TEST_CASE("a longer step length cuts the same path into longer crab steps and walks it faster at the same pace of cycles") {
  const gaittune::TuningWalk w = plans().front();  // straight, 0.32 m
  RobotDescription robot = defaultRobot();
  const WalkPlan base = gaittune::walkPlanOf(w, robot);
  REQUIRE(base.steps.size() == kWalkSteps);
  robot.gait.step_length_m = 2.0 * w.step_r_m;
  const WalkPlan longer = gaittune::walkPlanOf(w, robot);
  REQUIRE(longer.steps.size() == kWalkSteps);
  for (std::size_t i = 0; i < longer.steps.size(); ++i) {
    CHECK(longer.steps[i].r_m == doctest::Approx(2.0 * w.step_r_m));
    CHECK(longer.steps[i].beta_rad == doctest::Approx(base.steps[i].beta_rad));
  }
  // The same path, twice as far along it.
  CHECK((longer.goal_W - longer.steps.front().start_W).norm() ==
        doctest::Approx(2.0 * (base.goal_W - base.steps.front().start_W).norm()));
  // Walked at a cycle within the servos for the longer swing, every constraint
  // held: the speed is the steps' length over the walk's duration.
  robot.gait.cycle_time_s = 3.0;
  const auto out = gaittune::walkWorlds({w}, robot, physics::PhysicsParams{}, shortParams(), 1);
  REQUIRE(out.size() == 1);
  const auto def = gaittune::walkWorlds({w}, defaultRobot(), physics::PhysicsParams{}, shortParams(), 1);
  MESSAGE("speed " << def[0].speed_m_s << " -> " << out[0].speed_m_s << " m/s; slip " << out[0].mean_slip_m
                   << " m; joint speed / servo " << out[0].speed_ratio << "; violation " << out[0].constraint);
  CHECK_FALSE(out[0].beyond_reach);
  CHECK(out[0].physics);
  CHECK(out[0].constraint <= 0.0);
  CHECK(out[0].speed_m_s > 1.3 * def[0].speed_m_s);
  // Far beyond the legs' reach: refused before MuJoCo, not walked.
  robot.gait.step_length_m = 0.3;
  robot.gait.cycle_time_s = 20.0;
  const auto far = gaittune::walkWorlds({w}, robot, physics::PhysicsParams{}, shortParams(), 1);
  CHECK(far[0].beyond_reach);
  CHECK_FALSE(far[0].physics);
  CHECK(far[0].constraint == 1.0);
}

TEST_CASE("with --step-length the tuner tunes the stride from the worlds' r, and resumes to the same gait") {
  const fs::path ckpt = test::scratchPath("gait_tuning_step_ckpt");
  fs::remove(ckpt);
  const RobotDescription robot = defaultRobot();
  GaitTuningParams p = shortParams();
  p.step_length_m = gaittune::Range{0.02, 0.05};
  p.cycle_time_s = gaittune::Range{0.8, 4.0};  // a longer step wants a longer cycle
  const std::string job = gaittune::gaitTuningJob(worlds(), robot, physics::PhysicsParams{}, p);
  CHECK(job != gaittune::gaitTuningJob(worlds(), robot, physics::PhysicsParams{}, shortParams()));
  gaittune::GaitTuningResult first;
  {
    tune::EvaluationJournal journal(ckpt.string(), job);
    first = gaittune::tuneGait(worlds(), robot, physics::PhysicsParams{}, p, &journal);
  }
  MESSAGE("speed " << first.holdout_start.speed_m_s << " -> " << first.holdout_tuned.speed_m_s
                   << " m/s held out; step " << first.tuned.step_length_m.value_or(0.0) << " m, cycle "
                   << first.tuned.cycle_time_s << " s; kept " << first.kept_start << "; "
                   << first.stages.front());
  REQUIRE(first.tuned.step_length_m.has_value());
  const double step = *first.tuned.step_length_m;
  REQUIRE(first.worlds_step_r_m.has_value());
  CHECK(*first.worlds_step_r_m == 0.02);
  CHECK_FALSE(first.start.step_length_m.has_value());
  CHECK(step >= 0.02);
  CHECK(step <= 0.05);
  CHECK_FALSE(first.kept_start);
  CHECK(first.training_tuned.feasible());
  CHECK(first.holdout_tuned.feasible());
  CHECK(first.holdout_tuned.beyond_reach == 0);
  CHECK(first.holdout_tuned.speed_m_s > first.holdout_start.speed_m_s);
  gaittune::GaitTuningSummary summary{first, p, "built-in", ""};
  const nlohmann::json j = summary.toJson();
  CHECK(j["tuned"]["gait"]["step_length"] == step);
  CHECK(j["start"]["gait"]["step_length"] == 0.02);
  CHECK(j["bounds"]["step_length"] == nlohmann::json{0.02, 0.05});
  CHECK(summary.fullReport().find("step length 0.02 m") != std::string::npos);

  tune::EvaluationJournal journal(ckpt.string(), job);
  const gaittune::GaitTuningResult again =
      gaittune::tuneGait(worlds(), robot, physics::PhysicsParams{}, p, &journal);
  CHECK(again.replayed == again.evaluations);
  CHECK(again.tuned.step_length_m == first.tuned.step_length_m);
  CHECK(again.tuned.cycle_time_s == first.tuned.cycle_time_s);
  CHECK(again.holdout_tuned.speed_m_s == first.holdout_tuned.speed_m_s);
  fs::remove(ckpt);

  // Bounds that do not hold the start's step, and worlds of two r without a
  // gait.step_length to start from, are bad input naming the bounds.
  const auto key = [&](const GaitTuningParams& q, const std::vector<tune::TuningWorld>& ws) {
    try {
      gaittune::tuneGait(ws, robot, physics::PhysicsParams{}, q, nullptr);
    } catch (const ParamError& e) {
      return e.key();
    }
    return std::string("none");
  };
  GaitTuningParams q = p;
  q.step_length_m = gaittune::Range{0.03, 0.05};
  CHECK(key(q, worlds()) == "step_length");
  std::vector<tune::TuningWorld> mixed = worlds();
  mixed[1].scenario.step_r_m = 0.025;
  CHECK(key(p, mixed) == "step_length");
  q.step_length_m = gaittune::Range{0.05, 0.03};
  CHECK(key(q, worlds()) == "step_length");
}

TEST_CASE("the shape design with the step length keeps the other five values of the six-value design") {
  const GaitTuningParams p;
  const std::vector<double> x6{2.2, 0.86, 0.02, 0.0576, 0.002, 0.0};
  std::vector<double> lower{p.cycle_time_s.min, p.duty_factor.min, p.swing_height_m.min,
                            p.body_height_m.min, p.sway_slack_m.min, p.sway_spread.min};
  std::vector<double> upper{p.cycle_time_s.max, p.duty_factor.max, p.swing_height_m.max,
                            p.body_height_m.max, p.sway_slack_m.max, p.sway_spread.max};
  const auto six = gaittune::shapeDesign(x6, lower, upper, 32, 1);
  std::vector<double> x7 = x6;
  x7.push_back(0.02);
  lower.push_back(0.01);
  upper.push_back(0.06);
  const auto seven = gaittune::shapeDesign(x7, lower, upper, 32, 1);
  REQUIRE(seven.size() == six.size());
  CHECK(seven[0] == x7);
  int bins[5] = {0, 0, 0, 0, 0};
  for (std::size_t i = 1; i < seven.size(); ++i) {
    CHECK(std::vector<double>(seven[i].begin(), seven[i].begin() + 6) == six[i]);
    CHECK(seven[i][6] >= 0.01);
    CHECK(seven[i][6] <= 0.06);
    ++bins[static_cast<int>(std::floor(5 * (seven[i][6] - 0.01) / 0.05))];
  }
  for (int n : bins) CHECK(n >= 4);
}

TEST_CASE("with the step length the cycle search compares shapes by speed, step over cycle, not by cycle") {
  // Shape s (index in x[1]) of step x[6] walks at T when T >= servo[s] and
  // T >= slip[s]; the fastest is shape 2 (0.03 m in 1.4 s), not the shortest
  // cycle (shape 4, 0.02 m in 1.3 s) nor the longest step (shape 3).
  const std::vector<double> step{0.02, 0.04, 0.03, 0.05, 0.02}, servo{1.1, 2.0, 1.3, 2.6, 1.0},
      slip{1.8, 2.2, 1.4, 2.5, 1.3};
  std::vector<std::vector<double>> shapes;
  for (std::size_t s = 0; s < step.size(); ++s) shapes.push_back({2.2, double(s), 0, 0, 0, 0, step[s]});
  const std::vector<double> lower{0.8, 0, 0, 0, 0, 0, 0.02}, upper{4, 5, 1, 1, 1, 1, 0.05};
  std::vector<std::vector<double>> asked;
  const tune::StageEvaluator evaluate = [&](const std::vector<double>& x) -> std::optional<tune::Evaluation> {
    if (asked.size() >= 28) return std::nullopt;
    asked.push_back(x);
    const auto s = static_cast<std::size_t>(std::lround(x[1]));
    return tune::Evaluation{-x[6] / x[0], std::max(servo[s] / x[0] - 1.0, slip[s] / x[0] - 1.0)};
  };
  // Coordinate moves are of values 1..6: the model's shape index stays an index.
  const gaittune::ServoCycleOf servo_of = [&](const std::vector<double>& x) {
    const double s = x[1];
    return s == std::round(s) && x[6] == step[static_cast<std::size_t>(s)] ? servo[static_cast<std::size_t>(s)]
                                                                           : 1e9;
  };
  const std::string words = gaittune::cycleSearch(shapes, servo, lower, upper, 2.2, 28, evaluate, servo_of);
  MESSAGE(words << " in " << asked.size() << " evaluations");
  double best = 0.0, best_shape = -1;
  for (const auto& x : asked) {
    CHECK(x[0] >= lower[0]);
    CHECK(x[0] <= upper[0]);
    const auto s = static_cast<std::size_t>(std::lround(x[1]));
    const bool feasible = x[0] >= servo[s] && x[0] >= slip[s];
    if (feasible && x[6] / x[0] > best) best = x[6] / x[0], best_shape = x[1];
  }
  CHECK(best_shape == 2);
  CHECK(best >= 0.03 / 1.4 / 1.01);
  CHECK(words.find("cycles at a step length of 0.02 m") != std::string::npos);
}

TEST_CASE("with a servo margin the tuning walks keep that share of the servos in reserve: the constraint and the servo-limited cycle") {
  const std::vector<gaittune::TuningWalk> ps = plans();
  RobotDescription robot = defaultRobot();
  robot.gait.cycle_time_s = 1.0;  // beyond the servos: nothing walked under MuJoCo
  GaitTuningParams p = shortParams();
  p.servo_margin = 0.1;
  const auto out = gaittune::walkWorlds({ps.front()}, robot, physics::PhysicsParams{}, p, 1);
  REQUIRE(out.size() == 1);
  // The ratio reported is against the servos; the constraint against 0.9 of them.
  CHECK(out[0].constraint == doctest::Approx(out[0].speed_ratio / 0.9 - 1.0));
  const std::vector<double> x{2.2, 0.84, 0.012, walkBodyHeight(robot), 0.002, 0.5};
  const double full = gaittune::servoCycles({x}, ps, robot, 1).at(0);
  const double kept = gaittune::servoCycles({x}, ps, robot, 1, 0.1).at(0);
  CHECK(std::isfinite(full));
  CHECK(kept == doctest::Approx(full / 0.9).epsilon(1e-12));
  // A margin is a parameter of the job: validated, and in the fingerprint.
  p.servo_margin = 0.5;
  CHECK_THROWS_WITH_AS(gaittune::validate(p), doctest::Contains("servo_margin"), ParamError);
  GaitTuningParams none = shortParams();
  p.servo_margin = 0.1;
  CHECK(gaittune::gaitTuningJob(worlds(), robot, physics::PhysicsParams{}, none) !=
        gaittune::gaitTuningJob(worlds(), robot, physics::PhysicsParams{}, p));
  physics::PhysicsParams ellipse;
  ellipse.friction_cone = physics::FrictionCone::kElliptic;
  CHECK(gaittune::gaitTuningJob(worlds(), robot, physics::PhysicsParams{}, none) !=
        gaittune::gaitTuningJob(worlds(), robot, ellipse, none));
}

TEST_CASE("with --steady-slip the slip constraint is over the steady stances: each foot's first and last left out") {
  const std::vector<gaittune::TuningWalk> ps = plans();
  const RobotDescription robot = defaultRobot();
  GaitTuningParams p = shortParams();
  const auto all = gaittune::walkWorlds({ps.front()}, robot, physics::PhysicsParams{}, p, 1);
  REQUIRE(all.size() == 1);
  REQUIRE(all[0].physics);
  const double mean = all[0].mean_slip_m, steady = all[0].steady_slip_m;
  REQUIRE(std::isfinite(steady));
  MESSAGE("mean slip per stance " << mean << " m, steady stances " << steady << " m");
  // The standing stances slip least: the steady ones' mean is above the walk's.
  CHECK(steady > mean);
  // A bound between the two: held over every stance, broken over the steady ones.
  p.max_mean_slip_m = 0.5 * (mean + steady);
  const auto loose = gaittune::walkWorlds({ps.front()}, robot, physics::PhysicsParams{}, p, 1);
  p.steady_slip = true;
  const auto strict = gaittune::walkWorlds({ps.front()}, robot, physics::PhysicsParams{}, p, 1);
  CHECK(loose[0].constraint < 0.0);
  CHECK(strict[0].constraint == doctest::Approx((steady - p.max_mean_slip_m) / p.max_mean_slip_m));
  CHECK(strict[0].constraint > 0.0);
  const gaittune::GaitSetStats s = gaittune::summarize(strict);
  CHECK(s.steady_slip_m == steady);
  CHECK(s.max_steady_slip_m == steady);
}
