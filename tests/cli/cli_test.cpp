#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "support/cli_runner.hpp"
#include "support/scratch.hpp"
#include "support/test_data.hpp"

using quadtrack::test::cli;
using quadtrack::test::freshDir;
using quadtrack::test::oneLine;
using Outcome = quadtrack::test::CliOutcome;
namespace fs = std::filesystem;
using quadtrack::test::kData;
using quadtrack::test::kExamples;

namespace {
const std::string kShortWalk = kExamples + "/short_walk.yaml";
}  // namespace

TEST_CASE("plan --json prints one JSON object with the contract's fields and writes the CSVs") {
  const fs::path dir = freshDir("plan");
  const Outcome o = cli({"plan", "--scenario", kData + "/scenario_ok.yaml", "--out", dir.string(), "--json"});
  REQUIRE(o.code == 0);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["status"] == "reached");
  CHECK(j["iterations"].get<int>() > 100);
  CHECK(j["min_clearance"].get<double>() > 0.0);
  CHECK(j["final_distance"].get<double>() <= 0.01);
  CHECK(j["final_position"].size() == 2);
  CHECK(j["steps"].get<int>() > 500);
  CHECK(fs::exists(dir / "path.csv"));
  std::ifstream steps(dir / "steps.csv");
  std::string header;
  std::getline(steps, header);
  CHECK(header == "r,beta,x,y");
}

TEST_CASE("a plan that stalls is a result: exit 0 with its status") {
  const Outcome o = cli({"plan", "--scenario", kData + "/scenario_saddle.yaml", "--json"});
  CHECK(o.code == 0);
  CHECK(nlohmann::json::parse(o.out)["status"] == "saddle");
}

TEST_CASE("track --json reports settle time, monotone V and peak joint speed") {
  const Outcome o = cli({"track", "--leg", kData + "/leg_ok.yaml", "--beta", "0.5", "--r", "0.015", "--json"});
  REQUIRE(o.code == 0);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["converged"] == true);
  CHECK(j["v_monotone"] == true);
  CHECK(j["settle_time"].get<double>() == doctest::Approx(std::log(100.0) / 5).epsilon(3e-3));
  CHECK(j["max_joint_speed"].get<double>() > 0.0);
  const double dx = j["p_desired"][0].get<double>() - j["p_initial"][0].get<double>();
  CHECK(dx == doctest::Approx(0.015 * std::sin(0.5)));
}

TEST_CASE("bad input exits with code 2 and one line naming the file or flag") {
  Outcome o = cli({"plan", "--scenario", "/no/such/S.yaml"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(o.err.find("/no/such/S.yaml") != std::string::npos);
  o = cli({"track", "--leg", kData + "/leg_ok.yaml", "--r", "-0.01"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(o.err.find("--r") != std::string::npos);
  o = cli({"track", "--leg", kData + "/leg_ok.yaml", "--beta", "nan"});
  CHECK(o.code == 2);
  o = cli({"plan", "--scenari", "x.yaml"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  o = cli({"fly"});
  CHECK(o.code == 2);
  CHECK(o.err.find("quadtrack: expected a command (run, plan, track") == 0);
  CHECK(o.err.find("found 'fly'") != std::string::npos);
  o = cli({"track", "--leg", kData + "/leg_ok.yaml", "--r", "abc"});
  CHECK(o.code == 2);
  CHECK(o.err == "quadtrack track: option '--r': expected a number, found 'abc' (see --help)\n");
  o = cli({});
  CHECK(o.code == 2);
  o = cli({"run", "--scenario", kData + "/leg_ok.yaml", "--no-figures"});
  CHECK(o.code == 2);
  CHECK(o.err.find("unknown key 'leg'") != std::string::npos);
}

TEST_CASE("values the option parser would let through are bad input naming the flag") {
  Outcome o = cli({"plan", "--scenario", kData + "/scenario_ok.yaml", "--out", ""});
  CHECK(o.code == 2);
  CHECK(o.err == "quadtrack plan: option '--out': expected a path or text, found '' (see --help)\n");
#ifdef QUADTRACK_WITH_TUNE  // the integer options are tune's
  o = cli({"scenarios", "generate", "--count", "1", "--seed", "-1", "--out", "w"});
  CHECK(o.code == 2);
  CHECK(o.err.find("option '--seed': expected an integer >= 0, found '-1'") != std::string::npos);
  o = cli({"scenarios", "generate", "--count", "1.5", "--out", "w"});
  CHECK(o.code == 2);
  CHECK(o.err.find("option '--count': expected an integer, found '1.5'") != std::string::npos);
#endif
}

TEST_CASE("a folder or a binary file given as YAML is named for what it is, on one printable line") {
  Outcome o = cli({"plan", "--scenario", kData});
  CHECK(o.code == 2);
  CHECK(o.err == kData + ": expected a YAML file, found a folder\n");
  const fs::path dir = freshDir("binary_yaml");
  fs::create_directories(dir);
  std::ofstream(dir / "S.yaml", std::ios::binary) << "a: \"\\\x10\"\n";
  o = cli({"plan", "--scenario", (dir / "S.yaml").string()});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(o.err.find("malformed YAML") != std::string::npos);
  for (const char c : o.err) CHECK((static_cast<unsigned char>(c) >= 0x20 || c == '\n'));
}

TEST_CASE("track says when its target is beyond the leg's reach") {
  Outcome o = cli({"track", "--leg", kData + "/leg_ok.yaml", "--r", "5", "--json"});
  CHECK(o.code == 0);
  CHECK(nlohmann::json::parse(o.out)["target_reachable"] == false);
  CHECK(o.err.find("beyond the leg's reach") != std::string::npos);
  o = cli({"track", "--leg", kData + "/leg_ok.yaml", "--json"});
  CHECK(nlohmann::json::parse(o.out)["target_reachable"] == true);
  CHECK(o.err.empty());
}

TEST_CASE("run --no-figures writes the CSVs and summary.json with plan and track") {
  const fs::path dir = freshDir("run");
  const Outcome o = cli({"run", "--out", dir.string(), "--no-figures", "--no-walk"});
  REQUIRE(o.code == 0);
  for (const char* f : {"path.csv", "steps.csv", "leg_step.csv", "summary.json"})
    CHECK(fs::exists(dir / f));
  std::ifstream in(dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  CHECK(s["plan"]["status"] == "reached");
  CHECK(s["track"]["converged"] == true);
  CHECK(s["track"]["settle_time"].get<double>() < 2.0);
  CHECK(s["paper_checks"].size() >= 6);
  CHECK(o.out.find("DISAGREES table3.p_e0") != std::string::npos);
  CHECK(o.out.find("summary.json") != std::string::npos);
}

TEST_CASE("run walks the robot along the planned path: the walk's files, its summary and its lines") {
  const fs::path dir = freshDir("run_walk");
  const Outcome o = cli({"run", "--scenario", kShortWalk, "--out",
                         dir.string(), "--no-figures"});
  REQUIRE(o.code == 0);
  for (const char* f : {"body.csv", "feet.csv", "joints.csv", "footholds.csv", "summary.json"})
    CHECK_MESSAGE(fs::exists(dir / f), f);
  std::ifstream in(dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  // The walk is walk's: the same plan (the run's), reached and stable.
  CHECK(s["walk"]["reached"] == true);
  CHECK(s["walk"]["stable"] == true);
  CHECK(s["walk"]["steps"].get<std::size_t>() == s["plan"]["steps"].get<std::size_t>());
  CHECK(s["inputs"]["robot"] == "built-in: default robot (Tables II/III leg, X layout)");
  CHECK(s["animation"]["written"] == false);
  CHECK(o.out.find("walk:  reached the goal") != std::string::npos);
  const Outcome walk = cli({"walk", "--scenario", kShortWalk, "--out",
                            (dir.string() + "_w"), "--no-figures", "--json"});
  REQUIRE(walk.code == 0);
  nlohmann::json w = nlohmann::json::parse(walk.out);
  CHECK(w == s["walk"]);

  // --no-walk: none of it, and the summary says no robot walked.
  REQUIRE(cli({"run", "--scenario", kShortWalk, "--out", dir.string(),
               "--no-figures", "--no-walk"}).code == 0);
  CHECK_FALSE(fs::exists(dir / "body.csv"));
  std::ifstream again(dir / "summary.json");
  const nlohmann::json n = nlohmann::json::parse(again);
  CHECK(n["inputs"]["robot"].is_null());
  CHECK_FALSE(n.contains("walk"));
}

TEST_CASE("run refuses a robot whose walk is beyond its servos, naming the key, and writes nothing") {
  const fs::path dir = freshDir("run_servos");
  const Outcome o = cli({"run", "--scenario", kShortWalk, "--robot",
                         kData + "/walk/robot_fast.yaml", "--out", dir.string(), "--no-figures"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(o.err.find("gait.cycle_time") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "summary.json"));
  const Outcome both = cli({"run", "--robot", kExamples + "/robot.yaml", "--no-walk",
                            "--out", dir.string()});
  CHECK(both.code == 2);
  CHECK(both.err.find("--robot") != std::string::npos);
}

TEST_CASE("a run replaces an earlier run whole: its figures and plot data do not survive a run that draws none") {
  const fs::path dir = freshDir("stale");
  REQUIRE(cli({"run", "--out", dir.string(), "--no-walk"}).code == 0);
  REQUIRE(fs::exists(dir / "fig5_path.png"));
  REQUIRE(cli({"run", "--out", dir.string(), "--no-figures", "--no-walk"}).code == 0);
  for (const char* old : {"fig5_path.png", "plot/field_grid.dat", "plot/figures.gp", "plot"})
    CHECK_FALSE_MESSAGE(fs::exists(dir / old), old);
  std::ifstream in(dir / "summary.json");
  CHECK(nlohmann::json::parse(in)["figures"]["drawn"] == false);
}

TEST_CASE("run refuses a folder holding files it did not write, and leaves them as they were") {
  const fs::path dir = freshDir("foreign");
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine";
  const Outcome o = cli({"run", "--out", dir.string(), "--no-figures", "--no-walk"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(o.err.find("not empty") != std::string::npos);
  CHECK(fs::exists(dir / "notes.txt"));
  CHECK_FALSE(fs::exists(dir / "summary.json"));
}

TEST_CASE("run into a path that is a file is bad input and leaves nothing behind") {
  const fs::path dir = freshDir("runfile");
  fs::create_directories(dir);
  std::ofstream(dir / "occupied") << "x";
  const Outcome o = cli({"run", "--out", (dir / "occupied").string(), "--no-figures", "--no-walk"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
}

TEST_CASE("quadtrack run draws the six figures of the paper with gnuplot") {
  const fs::path dir = freshDir("figures");
  const std::string command = std::string(QUADTRACK_BINARY) + " run --no-walk --out " + dir.string() +
                              " > " + quadtrack::test::scratchPath("run.log").string();
  REQUIRE(std::system(command.c_str()) == 0);
  for (const char* f : {"fig5_path.png", "fig6_field.png", "fig7_steps.png", "fig8_foot_step.png",
                        "fig9_joint_angles.png", "fig10_error.png"}) {
    CHECK_MESSAGE(fs::exists(dir / f), f);
    CHECK(fs::file_size(dir / f) > 10000);
  }
  std::ifstream in(dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  CHECK(s["figures"]["drawn"] == true);

  // The kept script redraws the figures by hand, from anywhere, after the
  // results folder has moved, under their final names.
  const fs::path moved = freshDir("figures_moved");
  fs::rename(dir, moved);
  fs::remove(moved / "fig5_path.png");
  const std::string redraw = "cd / && gnuplot " + (moved / "plot" / "figures.gp").string();
  REQUIRE(std::system(redraw.c_str()) == 0);
  CHECK(fs::file_size(moved / "fig5_path.png") > 10000);
  for (const auto& entry : fs::directory_iterator(moved))
    CHECK_MESSAGE(entry.path().extension() != ".partial", entry.path().string());
}

TEST_CASE("a results folder holds one command's result: plan and track refuse a run's folder") {
  const fs::path dir = freshDir("stale_plan");
  REQUIRE(cli({"run", "--out", dir.string(), "--no-figures", "--no-walk"}).code == 0);
  const std::uintmax_t summary_size = fs::file_size(dir / "summary.json");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"track", "--leg", kData + "/leg_ok.yaml", "--out", dir.string()},
        std::vector<std::string>{"plan", "--scenario", kData + "/scenario_ok.yaml", "--out",
                                 dir.string()}}) {
    const Outcome o = cli(args);
    CHECK(o.code == 2);
    CHECK(oneLine(o.err));
    CHECK(o.err.find("holds the result of 'quadtrack run'") != std::string::npos);
  }
  CHECK(fs::file_size(dir / "summary.json") == summary_size);
  CHECK(fs::exists(dir / "leg_step.csv"));
  // Its own command replaces it whole.
  const fs::path plan_dir = freshDir("plan_again");
  for (int k = 0; k < 2; ++k)
    REQUIRE(cli({"plan", "--scenario", kData + "/scenario_ok.yaml", "--out", plan_dir.string()})
                .code == 0);
  CHECK(fs::file_size(plan_dir / "steps.csv") > 2);
  CHECK_FALSE(fs::exists(plan_dir / "summary.json"));
}
