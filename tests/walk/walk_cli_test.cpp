#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/cli_runner.hpp"

using quadtrack::test::cli;
namespace test = quadtrack::test;
namespace fs = std::filesystem;

namespace {

const std::string kExamples = std::string(QUADTRACK_SOURCE_DIR) + "/examples/config/";
const std::string kShort = kExamples + "short_walk.yaml";

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The example robot with texts replaced, written to a scratch file.
std::string robotWith(const std::string& name,
                      const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = readText(kExamples + "robot.yaml");
  for (const auto& [from, to] : edits) {
    const auto pos = text.find(from);
    REQUIRE(pos != std::string::npos);
    text.replace(pos, from.size(), to);
  }
  const fs::path path = test::scratchPath(name + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST_CASE("walk --json prints exactly the documented fields, and summary.json holds the same") {
  const fs::path dir = test::freshDir("walk_json");
  const test::CliOutcome r =
      cli({"walk", "--scenario", kShort, "--out", dir.string(), "--no-figures", "--json"});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"body_path_length", "cycles", "duration",
                                         "final_distance", "first_unstable", "gait",
                                         "joint_limit_hits", "max_joint_speed",
                                         "max_joint_speed_time", "max_joint_torque",
                                         "max_joint_torque_time", "max_tracking_error",
                                         "min_margin_time", "min_stability_margin", "order_changes",
                                         "reached",
                                         "servos", "stable", "steps"});
  // Within the servos: the controller's commands and the plan's peak.
  CHECK(j["max_joint_speed"].get<double>() <= j["servos"]["max_speed"][0].get<double>() + 1e-12);
  CHECK(j["servos"]["planned_speed"]["ratio"].get<double>() <= 1.0);
  CHECK(j["servos"]["min_cycle_time"].get<double>() < j["gait"]["cycle_time"].get<double>());
  CHECK(j["max_joint_torque"].get<double>() <= j["servos"]["max_torque"][0].get<double>());
  std::vector<std::string> gait_keys;
  for (const auto& [k, v] : j["gait"].items()) gait_keys.push_back(k);
  CHECK(gait_keys ==
        std::vector<std::string>{"body_height", "cycle_time", "duty_factor", "gentle_start", "order", "step_length", "sway", "sway_slack", "sway_spread", "swing_height"});
  CHECK(j["reached"] == true);
  CHECK(j["stable"] == true);
  CHECK(j["first_unstable"].is_null());
  CHECK(j["gait"]["order"].size() == 4);
  CHECK(j["min_stability_margin"].get<double>() >= 0.02);
  const nlohmann::json summary = nlohmann::json::parse(readText(dir / "summary.json"));
  CHECK(summary["walk"] == j);
  for (const char* f : {"body.csv", "feet.csv", "joints.csv", "footholds.csv"})
    CHECK(fs::exists(dir / f));
  CHECK(readText(dir / "body.csv").rfind("t,com_x,com_y,com_z,stance,stance_count,margin\n", 0) == 0);
  CHECK(readText(dir / "feet.csv").rfind("t,front_left_target_W_x,", 0) == 0);
  CHECK_FALSE(fs::exists(dir / "walk.mp4"));
}

TEST_CASE("walk draws its figures and, with vision, the animation") {
  const fs::path dir = test::freshDir("walk_figures");
  const test::CliOutcome r = cli({"walk", "--scenario", kShort, "--out", dir.string()});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const nlohmann::json summary = nlohmann::json::parse(readText(dir / "summary.json"));
  CHECK(summary["figures"]["drawn"] == true);
  for (const char* f : {"walk_top_view.png", "walk_margin.png", "walk_tracking_error.png",
                        "walk_joints.png"})
    CHECK(fs::exists(dir / f));
  CHECK(summary["animation"]["written"].get<bool>() == fs::exists(dir / "walk.mp4"));
  if (fs::exists(dir / "walk.mp4")) {
    CHECK(summary["animation"]["seconds"].get<double>() >= 3.0);
    CHECK(fs::file_size(dir / "walk.mp4") > 10000);
  }
}

TEST_CASE("without pdot_d the walk's tracking error is larger") {
  const fs::path dir = test::freshDir("walk_ff");
  const auto run = [&](bool ff) {
    std::vector<std::string> args = {"walk", "--scenario", kShort, "--out", dir.string(),
                                      "--no-figures", "--json"};
    if (!ff) args.push_back("--no-feed-forward");
    const test::CliOutcome r = cli(args);
    REQUIRE(r.code == 0);
    return nlohmann::json::parse(r.out)["max_tracking_error"].get<double>();
  };
  const double with_ff = run(true), without = run(false);
  MESSAGE("max tracking error with pdot_d " << with_ff << " m, without " << without << " m");
  CHECK(with_ff * 1000 < without);
}

TEST_CASE("a duty factor of 0.5 is bad input unless --allow-unstable, which shows the negative margins") {
  const std::string robot = robotWith("duty_half", {{"duty_factor: 0.86", "duty_factor: 0.5"}});
  const std::string robot_no_sway = robotWith(
      "duty_half_no_sway", {{"duty_factor: 0.86", "duty_factor: 0.5"}, {"sway: true", "sway: false"}});
  const fs::path dir = test::freshDir("walk_unstable");
  const test::CliOutcome bad =
      cli({"walk", "--scenario", kShort, "--robot", robot_no_sway, "--out", dir.string()});
  CHECK(bad.code == 2);
  CHECK(test::oneLine(bad.err));
  CHECK(bad.err.find("key 'gait.duty_factor': expected a duty factor >= 0.75") != std::string::npos);
  CHECK(bad.err.find("--allow-unstable") != std::string::npos);
  const test::CliOutcome sway = cli({"walk", "--scenario", kShort, "--robot", robot, "--out",
                                     dir.string(), "--allow-unstable"});
  CHECK(sway.code == 2);
  CHECK(sway.err.find("key 'gait.sway'") != std::string::npos);
  const test::CliOutcome ok = cli({"walk", "--scenario", kShort, "--robot", robot_no_sway, "--out",
                                   dir.string(), "--allow-unstable", "--no-figures", "--json"});
  REQUIRE_MESSAGE(ok.code == 0, ok.err);
  const nlohmann::json j = nlohmann::json::parse(ok.out);
  CHECK(j["stable"] == false);
  CHECK(j["min_stability_margin"].get<double>() < 0.0);
  CHECK(j["first_unstable"]["margin"].get<double>() < 0.02);  // below gait.min_margin
  CHECK(j["first_unstable"].contains("leg"));
  CHECK(j["first_unstable"].contains("t"));
}

TEST_CASE("a crab step beyond a leg's envelope is one line naming leg, beta, r and r_max") {
  std::string text = readText(kShort);
  text.replace(text.find("steps: {r: 0.02}"), 16, "steps: {r: 0.20}");
  const fs::path scenario = test::scratchPath("long_steps.yaml");
  std::ofstream(scenario) << text;
  const test::CliOutcome r = cli({"walk", "--scenario", scenario.string(), "--out",
                                  test::freshDir("walk_reach").string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  for (const char* word : {"leg ", "beta = ", "r = ", "r_max = "})
    CHECK_MESSAGE(r.err.find(word) != std::string::npos, r.err);
  CHECK_FALSE(fs::exists(test::freshDir("walk_reach") / "summary.json"));
}

TEST_CASE("walk's file errors are one line with exit code 2") {
  const test::CliOutcome missing = cli({"walk", "--robot", "/nonexistent/robot.yaml", "--no-figures"});
  CHECK(missing.code == 2);
  CHECK(test::oneLine(missing.err));
  CHECK(missing.err.find("/nonexistent/robot.yaml") != std::string::npos);
  const std::string no_gait = robotWith("no_gait", {{"gait:", "gaits:"}});
  const test::CliOutcome unknown = cli({"walk", "--robot", no_gait, "--no-figures"});
  CHECK(unknown.code == 2);
  CHECK(test::oneLine(unknown.err));
}

TEST_CASE("walk refuses a gait faster than the servos: exit 2, one line naming the file and gait.cycle_time") {
  const fs::path dir = test::freshDir("walk_fast");
  const test::CliOutcome r = cli({"walk", "--scenario", kShort, "--robot",
                                  std::string(QUADTRACK_SOURCE_DIR) + "/tests/data/walk/robot_fast.yaml",
                                  "--out", dir.string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK(r.err.find("robot_fast.yaml: gait.cycle_time: expected a cycle time >= 1.91") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "summary.json"));
}

TEST_CASE("the robot file's step_length cuts the same path into its own crab steps, within reach and the servos") {
  const auto walk = [](const std::string& robot, const std::string& dir) {
    const test::CliOutcome r = cli({"walk", "--scenario", kShort, "--robot", robot, "--out",
                                    test::freshDir(dir).string(), "--no-figures", "--json"});
    REQUIRE_MESSAGE(r.code == 0, r.err);
    return nlohmann::json::parse(r.out);
  };
  const nlohmann::json base = walk(kExamples + "robot.yaml", "walk_step_base");
  // Twice the scenario's r at a cycle its longer swing fits the servos in.
  const std::string longer = robotWith("robot_step", {{"cycle_time: 2.2", "cycle_time: 3.0"},
                                                      {"  sway: true", "  step_length: 0.04\n  sway: true"}});
  const nlohmann::json j = walk(longer, "walk_step_long");
  CHECK(base["gait"]["step_length"] == 0.02);  // the scenario's r
  CHECK(j["gait"]["step_length"] == 0.04);
  // 0.214 m of path (the plan stops 1 cm from the goal): 11 steps of 2 cm,
  // 6 of 4 cm (the last of each the remainder).
  CHECK(base["steps"] == 11);
  CHECK(j["steps"] == 6);
  CHECK(j["reached"] == true);
  CHECK(j["stable"] == true);
  CHECK(j["servos"]["planned_speed"]["ratio"].get<double>() <= 1.0);
  CHECK(j["duration"].get<double>() < base["duration"].get<double>());
  const test::CliOutcome text = cli({"walk", "--scenario", kShort, "--robot", longer, "--out",
                                     test::freshDir("walk_step_text").string(), "--no-figures"});
  CHECK(text.out.find("6 crab steps of r = 0.04 m (gait.step_length; the scenario's r is 0.02 m)") !=
        std::string::npos);
  // A stride beyond the legs' reach: one line naming leg, beta, r and r_max, as a long scenario r.
  const std::string far = robotWith("robot_step_far", {{"cycle_time: 2.2", "cycle_time: 20"},
                                                       {"  sway: true", "  step_length: 0.2\n  sway: true"}});
  const test::CliOutcome r = cli({"walk", "--scenario", kShort, "--robot", far, "--out",
                                  test::freshDir("walk_step_far").string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK_MESSAGE(r.err.find("r_max = ") != std::string::npos, r.err);
  // Not a length: exit 2 naming the key.
  const std::string zero = robotWith("robot_step_zero", {{"  sway: true", "  step_length: 0\n  sway: true"}});
  const test::CliOutcome z = cli({"walk", "--scenario", kShort, "--robot", zero, "--out",
                                  test::freshDir("walk_step_zero").string(), "--no-figures"});
  CHECK(z.code == 2);
  CHECK_MESSAGE(z.err.find("gait.step_length") != std::string::npos, z.err);
}
