// quadtrack export mjcf and walk --physics through the command line.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/cli_runner.hpp"
#include "support/process.hpp"

using namespace quadtrack;


namespace {
const std::string kData = QUADTRACK_TEST_DATA_DIR;
std::string readAll(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("export mjcf writes the model MuJoCo loads, with the robot file's gains") {
  const auto dir = test::freshDir("export_mjcf");
  std::filesystem::create_directories(dir);
  const auto out = (dir / "robot.xml").string();
  const test::CliOutcome r = test::cli({"export", "mjcf", "--robot", kData + "/physics/robot_physics.yaml", "--out", out, "--json"});
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j["actuators"] == 12);  // one servo per joint
  CHECK(j["hinge_joints"] == 12);
  CHECK(j["total_mass"].get<double>() == doctest::Approx(1.5 + 4 * (0.03 + 0.05 + 0.06 + 0.005)));
  const std::string xml = readAll(out);
  // One servo per joint: gain kp, bias -kp q - kv qdot, torque within servos.max_torque.
  CHECK(xml.find("gainprm=\"15\" biastype=\"affine\" biasprm=\"0 -15 -0.25\"") != std::string::npos);
  CHECK(xml.find("forcerange=\"-0.92182") != std::string::npos);  // the default servos: 9.4 kgf cm
  CHECK(xml.find("limited=\"true\"") != std::string::npos);
  CHECK(xml.find("friction=\"0.9 ") != std::string::npos);
}

TEST_CASE("export mjcf: a gain <= 0 is bad input naming the file and key, and nothing is written") {
  const auto dir = test::freshDir("export_mjcf_bad");
  std::filesystem::create_directories(dir);
  const auto robot = (dir / "robot.yaml").string();
  std::string text = readAll(kData + "/physics/robot_physics.yaml");
  text.replace(text.find("kp: 15"), 6, "kp: 0");
  std::ofstream(robot) << text;
  const auto out = (dir / "robot.xml").string();
  const test::CliOutcome r = test::cli({"export", "mjcf", "--robot", robot, "--out", out});
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK(r.err.find("physics.kp") != std::string::npos);
  CHECK(r.err.find("robot.yaml") != std::string::npos);
  CHECK(!std::filesystem::exists(out));
}

TEST_CASE("walk --physics mujoco: the short walk does not fall, keeps a positive contact margin, reports slip") {
  const auto dir = test::freshDir("walk_physics");
  const test::CliOutcome r = test::cli({"walk", "--scenario", kData + "/physics/short.yaml", "--robot",
                                        kData + "/physics/robot_physics.yaml", "--physics", "mujoco", "--out",
                                        dir.string(), "--no-figures", "--json"});
  REQUIRE(r.code == 0);
  const nlohmann::json p = nlohmann::json::parse(r.out)["physics"];
  CHECK(p["engine"] == "mujoco");
  CHECK(p["fell"] == false);
  CHECK(p["min_contact_margin"].get<double>() > 0.0);
  // a stance foot may unload while the body sways away from it (0 N is a result, not an error)
  CHECK(p["min_stance_normal_force"].get<double>() >= 0.0);
  CHECK(p["min_stance_normal_force"].get<double>() < 1.96 * 9.81 / 3);
  // The 0 N are brief losses of contact of a foot about to swing (already
  // unloaded by the sway), not a lifting foot still counted in stance: each
  // stance's first loss is within 0.1 s of that foot's lift-off (a 2 s cycle,
  // 1.7 s of stance), and none lasts a swing's 20 ms bounce gap.
  CHECK(p["stance_contact_losses"].get<int>() >= 0);
  if (p["stance_contact_losses"].get<int>() > 0) {
    REQUIRE(p["stance_contact_loss_lead"].is_number());
    CHECK(p["stance_contact_loss_lead"].get<double>() < 0.1);
    CHECK(p["longest_stance_contact_loss"].get<double>() < 0.02);
    CHECK(p["stance_contact_loss_time"].get<double>() >= p["longest_stance_contact_loss"].get<double>());
  }
  CHECK(p["max_foot_slip"].get<double>() > 0.0);
  CHECK(p["max_foot_slip"].get<double>() < 0.01);
  CHECK(p["mean_foot_slip"].get<double>() <= p["max_foot_slip"].get<double>());
  CHECK(p["path_deviation"].get<double>() < 0.05);
  CHECK(p["max_roll"].get<double>() < 0.05);
  CHECK(std::filesystem::exists(dir / "physics.csv"));
  CHECK(std::filesystem::exists(dir / "slip.csv"));
  const nlohmann::json summary = nlohmann::json::parse(readAll(dir / "summary.json"));
  CHECK(summary["walk"]["physics"] == p);
}

TEST_CASE("walk --physics: an engine other than mujoco, a closed loop without a camera are bad input") {
  const auto dir = test::freshDir("walk_physics_bad");
  test::CliOutcome r = test::cli({"walk", "--physics", "bullet", "--out", dir.string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK(r.err.find("--physics") != std::string::npos);
  r = test::cli({"walk", "--closed-loop", "--out", dir.string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(r.err.find("--camera") != std::string::npos);
  r = test::cli({"walk", "--physics", "mujoco", "--frame-rate", "0", "--out", dir.string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(r.err.find("--frame-rate") != std::string::npos);
  r = test::cli({"walk", "--physics", "mujoco", "--replan-every", "0", "--out", dir.string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(r.err.find("--replan-every") != std::string::npos);
  // A gait beyond the servos is refused under physics as on paper (one check).
  r = test::cli({"walk", "--physics", "mujoco", "--scenario", kData + "/../../examples/config/short_walk.yaml",
                 "--robot", kData + "/walk/robot_fast.yaml", "--out", dir.string(), "--no-figures"});
  CHECK(r.code == 2);
  CHECK(test::oneLine(r.err));
  CHECK(r.err.find("gait.cycle_time") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "summary.json"));
}

TEST_CASE("walk --physics on a robot file too stiff for MuJoCo's step: exit 2 naming the file and its physics, one line, nothing written") {
  // Every value within its range (the field descriptions), together a servo
  // MuJoCo's explicit step cannot integrate: the divergence guard
  // (physics/simulation.cpp) ends the walk at its first bad step.
  const auto dir = test::madeDir("walk_too_stiff");
  const std::string robot = kData + "/physics/robot_too_stiff.yaml";
  const test::ProcessOutcome r =
      test::runQuadtrack({"walk", "--scenario", kData + "/cli/tiny_walk.yaml", "--robot", robot, "--physics",
                          "mujoco", "--no-figures", "--json", "--out", (dir / "D").string()});
  CHECK(r.code == 2);
  CHECK_MESSAGE(test::oneLine(r.err), r.err);  // MuJoCo's own warning is not printed besides
  CHECK_MESSAGE(r.err.find(robot + ": key 'physics': expected masses, servo gains") == 0, r.err);
  CHECK_MESSAGE(r.err.find("found a simulation that diverged at t = ") != std::string::npos, r.err);
  CHECK(r.out.empty());  // no flood, no partial JSON
  CHECK(std::filesystem::is_empty(dir));  // no folder, no staging folder, no lock left
}
