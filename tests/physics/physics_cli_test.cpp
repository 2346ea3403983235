// quadtrack export mjcf and walk --physics through the command line.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/cli_runner.hpp"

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
  CHECK(j["actuators"] == 24);
  CHECK(j["hinge_joints"] == 12);
  CHECK(j["total_mass"].get<double>() == doctest::Approx(1.5 + 4 * (0.03 + 0.05 + 0.06 + 0.005)));
  const std::string xml = readAll(out);
  CHECK(xml.find("kp=\"15\"") != std::string::npos);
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
