// walk --camera [--closed-loop]: the three runs of docs/commands/physics.md
// ("quadtrack walk --camera C.yaml [--closed-loop]") on a short scenario.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/cli_runner.hpp"

using namespace quadtrack;

namespace {
const std::string kData = QUADTRACK_TEST_DATA_DIR;
const std::string kCamera = kData + "/../../examples/config/ceiling_camera.yaml";
constexpr double kGoalTol_m = 0.02;
constexpr double kClearance_m = 0.1;

nlohmann::json closedLoop(const std::string& scenario, const std::string& name) {
  const auto dir = test::freshDir(name);
  const test::CliOutcome r = test::cli({"walk", "--scenario", kData + "/physics/" + scenario, "--robot",
                                        kData + "/physics/robot_physics.yaml", "--physics", "mujoco", "--camera",
                                        kCamera, "--closed-loop", "--noise", "2", "--seed", "1", "--out",
                                        dir.string(), "--no-figures", "--json"});
  REQUIRE(r.code == 0);
  return nlohmann::json::parse(r.out);
}

// walk --closed-loop into `dir` on an empty world from `start` to `goal`
// (YAML points), its scenario written beside `dir`.
test::CliOutcome closedLoopFrom(const std::filesystem::path& dir, const std::string& start,
                                const std::string& goal) {
  std::filesystem::create_directories(dir.parent_path());
  const std::string scenario = test::writeFile(
      dir.parent_path() / (dir.filename().string() + "_scenario.yaml"),
      "start: " + start + "\ngoal: " + goal + "\nobstacles: []\n"
      "planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, alpha: 0.01, epsilon: 1.0e-3, "
      "max_iterations: 200000, goal_tolerance: 0.01, max_step: 0.05}\nsteps: {r: 0.02}\n");
  return test::cli({"walk", "--scenario", scenario, "--robot", kData + "/physics/robot_physics.yaml", "--camera",
                    kCamera, "--closed-loop", "--out", dir.string(), "--no-figures"});
}
}  // namespace

TEST_CASE("under physics with 2 grey levels of noise the closed loop ends within 2 cm, the open loop farther") {
  const nlohmann::json walk = closedLoop("short.yaml", "closed_loop");
  const nlohmann::json& c = walk["closed_loop"];
  CHECK(c["reached"] == true);
  CHECK(c["final_distance"].get<double>() < kGoalTol_m);
  CHECK(c["open_loop_final_distance"].get<double>() > c["final_distance"].get<double>());
  CHECK(c["replans"].get<int>() >= 1);
  CHECK(c["frames"].get<int>() > 30 * 40);  // 30 Hz over a walk of more than 40 s
  CHECK(c["max_estimation_error"].get<double>() < 0.01);
  CHECK(c["mean_estimation_error"].get<double>() <= c["max_estimation_error"].get<double>());
  CHECK(c["missed_frames"] == 0);
  CHECK(walk["physics"]["fell"] == false);
}

TEST_CASE("with an obstacle crossing the path the closed loop keeps 0.1 m clearance and reaches the goal") {
  const nlohmann::json walk = closedLoop("moving_obstacle.yaml", "closed_loop_moving");
  const nlohmann::json& c = walk["closed_loop"];
  CHECK(c["reached"] == true);
  CHECK(c["final_distance"].get<double>() < kGoalTol_m);
  REQUIRE(c["clearances"].size() == 1);
  CHECK(c["clearances"][0]["moving"] == true);
  CHECK(c["clearances"][0]["min_clearance"].get<double>() >= kClearance_m);
}

TEST_CASE("a camera that does not see the start is bad input naming --camera") {
  const auto dir = test::freshDir("closed_loop_unseen");
  const test::CliOutcome r = closedLoopFrom(dir, "[-30, 2]", "[-29.7, 2.3]");
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK(r.err.find("--camera") != std::string::npos);
  CHECK(r.err.find("start") != std::string::npos);
}

TEST_CASE("a frame rate no camera has is bad input naming --frame-rate, before any walk") {
  const auto dir = test::freshDir("closed_loop_frame_rate");
  for (const char* rate : {"1e9", "1e300", "0.001", "1e-9"}) {
    const test::CliOutcome r =
        test::cli({"walk", "--scenario", kData + "/../../examples/config/short_walk.yaml", "--robot",
                   kData + "/physics/robot_physics.yaml", "--camera", kCamera, "--closed-loop",
                   "--frame-rate", rate, "--out", dir.string(), "--no-figures"});
    CHECK(r.code == 2);
    CHECK(test::oneLine(r.err));
    CHECK_MESSAGE(r.err.find("'--frame-rate': expected a frame rate in [1, 1000] Hz") != std::string::npos, r.err);
  }
  CHECK_FALSE(std::filesystem::exists(dir));
}

TEST_CASE("a goal the camera does not see is bad input naming --camera, found before the walk") {
  const auto dir = test::freshDir("closed_loop_goal_unseen");
  const test::CliOutcome r = closedLoopFrom(dir, "[0, 0]", "[40, 0]");
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK_MESSAGE(r.err.find("key '--camera': expected a camera that sees the goal") != std::string::npos, r.err);
  CHECK_FALSE(std::filesystem::exists(dir));
}
