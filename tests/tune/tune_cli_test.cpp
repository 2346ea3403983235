// The command-line contract of calibrate leg, simulate measurements, scenarios
// generate, tune planner and tune controller (docs/commands/tune.md), bad input included.

#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "support/cli_runner.hpp"
#include "support/process.hpp"
#include "support/test_data.hpp"

using nlohmann::json;
using quadtrack::test::checkBadInput;
using quadtrack::test::cli;
using quadtrack::test::contains;
using quadtrack::test::oneLine;
using Outcome = quadtrack::test::CliOutcome;
namespace fs = std::filesystem;
using quadtrack::test::kData;
using quadtrack::test::kLeg;
using quadtrack::test::madeDir;
using quadtrack::test::slurpFile;
using quadtrack::test::writeFile;

namespace {

// A folder of generated worlds.
fs::path worlds(const std::string& name, int count, int seed) {
  const fs::path dir = madeDir("tune_" + name);
  const Outcome o = cli({"scenarios", "generate", "--count", std::to_string(count), "--seed",
                         std::to_string(seed), "--out", (dir / "worlds").string()});
  REQUIRE(o.code == 0);
  return dir / "worlds";
}

int records(const fs::path& checkpoint) {
  std::ifstream in(checkpoint);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += line.rfind("x ", 0) == 0 ? 1 : 0;
  return n;
}

}  // namespace

TEST_CASE(
    "simulate measurements then calibrate leg: the JSON contract, the outliers and a leg YAML that "
    "loads") {
  const fs::path dir = madeDir("tune_calibrate");
  const std::string csv = (dir / "m.csv").string(), out = (dir / "cal.yaml").string();
  Outcome o = cli({"simulate", "measurements", "--leg", kLeg, "--count", "300", "--noise", "0.0003",
                   "--outliers", "0.05", "--seed", "7", "--out", csv, "--json"});
  REQUIRE(o.code == 0);
  const json sim = json::parse(o.out);
  CHECK(sim["outliers"].size() == 15);
  CHECK(slurpFile(csv).rfind("q1,q2,q3,x,y,z\n", 0) == 0);

  o = cli({"calibrate", "leg", "--measurements", csv, "--init", kLeg, "--out", out, "--json"});
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  for (const char* key : {"a", "theta_offset", "std", "rms", "outliers", "warnings"})
    CHECK_MESSAGE(j.contains(key), key);
  CHECK(j["a"].size() == 3);
  CHECK(j["theta_offset"].size() == 3);
  CHECK(j["std"]["a"].size() == 3);
  CHECK(j["std"]["theta_offset"].size() == 3);
  CHECK(j["outliers"] == sim["outliers"]);
  CHECK(j["warnings"].empty());
  CHECK(j["rms"].get<double>() == doctest::Approx(0.0003 * std::sqrt(3.0)).epsilon(0.15));
  for (int i = 0; i < 3; ++i) {
    CHECK(std::abs(j["a"][i].get<double>() -
                   std::vector<double>{0.02, 0.06, 0.10}[static_cast<std::size_t>(i)]) < 1e-4);
    CHECK(j["std"]["a"][i].get<double>() > 0.0);
  }
  const quadtrack::io::LegConfig cal = quadtrack::io::loadLegConfig(out);
  CHECK(cal.leg.a_m(1) == j["a"][1].get<double>());
  CHECK(cal.leg.theta_offset_rad(2) == j["theta_offset"][2].get<double>());
  CHECK(cli({"track", "--leg", out, "--json"}).code == 0);

  o = cli({"calibrate", "leg", "--measurements", csv, "--init", kLeg});
  CHECK(o.code == 0);
  CHECK(contains(o.out, "15 outliers"));
  CHECK(contains(o.out, "delta3"));
}

TEST_CASE(
    "calibrate leg: data that cannot determine a parameter give a warning and null std, not a "
    "number") {
  const fs::path dir = madeDir("tune_degenerate");
  std::string text = "q1,q2,q3,x,y,z\n";
  // Joint 3 never moves; positions from eq. (9) of the paper leg.
  for (int i = 0; i < 40; ++i) {
    const double q1 = -1.0 + 0.05 * i, q2 = -1.2 + 0.06 * i, q3 = -1.0;
    const double reach = 0.02 + 0.10 * std::cos(q2 + q3) + 0.06 * std::cos(q2);
    std::ostringstream row;
    row.precision(17);
    row << q1 << "," << q2 << "," << q3 << "," << std::cos(q1) * reach << ","
        << std::sin(q1) * reach << "," << -0.10 * std::sin(q2 + q3) - 0.06 * std::sin(q2) << "\n";
    text += row.str();
  }
  writeFile(dir / "m.csv", text);
  const Outcome o = cli(
      {"calibrate", "leg", "--measurements", (dir / "m.csv").string(), "--init", kLeg, "--json"});
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  REQUIRE(j["warnings"].size() >= 2);
  CHECK(contains(j["warnings"][0].get<std::string>(), "all readings of joint 3 are equal"));
  int nulls = 0;
  for (const json& v : j["std"]["a"]) nulls += v.is_null() ? 1 : 0;
  for (const json& v : j["std"]["theta_offset"]) nulls += v.is_null() ? 1 : 0;
  CHECK(nulls == 2);
  CHECK(contains(o.err, "warning: "));
}

TEST_CASE("calibrate leg: bad measurement files exit 2 with one line naming the file") {
  const fs::path dir = madeDir("tune_badcsv");
  writeFile(dir / "empty.csv", "");
  writeFile(dir / "nan.csv", "q1,q2,q3,x,y,z\n0,0.5,-1,0.1,0,0.02\n0,0.5,nan,0.1,0,0.02\n");
  std::string five = "q1,q2,q3,x,y,z\n";
  for (int i = 0; i < 5; ++i) five += "0," + std::to_string(0.1 * i) + ",-1,0.1,0,0.02\n";
  writeFile(dir / "five.csv", five);
  writeFile(dir / "header.csv", "q1,q2,q3,x,y\n0,0,0,0,0\n");
  const auto run = [&](const std::string& file) {
    return cli({"calibrate", "leg", "--measurements", (dir / file).string(), "--init", kLeg,
                "--out", (dir / "never.yaml").string()});
  };
  Outcome o = run("empty.csv");
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(contains(o.err, "empty.csv"));
  o = run("missing.csv");
  CHECK(o.code == 2);
  CHECK(contains(o.err, "missing.csv: cannot read file"));
  o = run("nan.csv");
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(contains(o.err, "nan.csv:3: key 'q3': expected a finite number, found 'nan'"));
  o = run("five.csv");
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(contains(o.err, "five.csv: key 'measurements': expected at least 6 rows"));
  CHECK(contains(o.err, "found 5 rows"));
  o = run("header.csv");
  CHECK(o.code == 2);
  CHECK(contains(o.err, "header"));
  CHECK(!fs::exists(dir / "never.yaml"));

  checkBadInput(cli({"calibrate", "leg", "--measurements", (dir / "five.csv").string(), "--init",
                     kLeg, "--loss", "l1"}),
                "huber, cauchy, none");
  checkBadInput(cli({"calibrate", "leg", "--measurements", (dir / "five.csv").string(), "--init",
                     "/no/leg.yaml"}),
                "/no/leg.yaml");
  checkBadInput(cli({"simulate", "measurements", "--leg", kLeg, "--outliers", "1.5", "--out",
                     (dir / "x.csv").string()}),
                "--outliers");
}

TEST_CASE("scenarios generate writes loadable worlds in the core's scenario format") {
  const fs::path dir = madeDir("tune_generate");
  Outcome o = cli({"scenarios", "generate", "--count", "4", "--seed", "3", "--obstacles", "2:5",
                   "--out", (dir / "w").string(), "--json"});
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  REQUIRE(j["worlds"].size() == 4);
  for (const json& w : j["worlds"]) {
    const std::string file = w["file"];
    CHECK(fs::exists(file));
    CHECK(w["obstacles"].get<int>() >= 2);
    CHECK(w["obstacles"].get<int>() <= 5);
    CHECK(w["across_line"].get<int>() >= 1);
    CHECK(cli({"plan", "--scenario", file, "--json"}).code == 0);
    CHECK(quadtrack::io::toYaml(quadtrack::io::loadScenario(file)) == slurpFile(file));
  }
  // A smaller set written over a larger one leaves only its own worlds.
  o = cli({"scenarios", "generate", "--count", "2", "--seed", "3", "--out", (dir / "w").string()});
  REQUIRE(o.code == 0);
  CHECK(fs::exists(dir / "w" / "world_0001.yaml"));
  CHECK(!fs::exists(dir / "w" / "world_0002.yaml"));
  for (const char* bad : {"5:2", "3", "a:b", "1.5:3"}) {
    checkBadInput(cli({"scenarios", "generate", "--count", "2", "--obstacles", bad, "--out",
                       (dir / "x").string()}),
                  "--obstacles");
  }
}

TEST_CASE("scenarios generate takes its folder before the work: a busy folder is refused before a world is drawn") {
  const fs::path dir = madeDir("tune_generate_busy");
  const std::string out = (dir / "w").string();
  // Settings that pass validation but admit no world: the generator would
  // fail only after trying (exit 2 naming --obstacles).
  const std::vector<std::string> args = {"scenarios", "generate", "--count", "1", "--obstacles", "200:200",
                                         "--clearance", "1", "--out", out};
  checkBadInput(cli(args), "--obstacles");
  {
    const quadtrack::io::OutputLock held(out, "quadtrack test");
    const Outcome o = cli(args);
    checkBadInput(o, "in use by another quadtrack job");
    CHECK_FALSE(contains(o.err, "--obstacles"));
  }
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE(
    "tune planner --json: the contract's fields, and a tuned planner section that plan --planner "
    "loads") {
  const fs::path w = worlds("planner", 12, 4);
  const fs::path out = w.parent_path() / "tuned.yaml";
  const Outcome o = cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                         "--max-evals", "30", "--jobs", "2", "--out", out.string(), "--json"});
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  for (const char* key : {"eta", "zeta", "q_star"}) CHECK(j["params"][key].get<double>() > 0.0);
  CHECK(j["params"]["inflation"].is_null());  // gradient worlds: the gains alone are tuned
  CHECK(j["params"]["walk_clearance"].is_null());
  for (const json* s :
       {&j["before"], &j["after"], &j["holdout"]["before"], &j["holdout"]["after"]}) {
    for (const char* key :
         {"success_rate", "failures", "mean_clearance", "worst_clearance", "length_ratio"})
      CHECK_MESSAGE(s->contains(key), key);
    CHECK((*s)["failures"].contains("local_minimum"));
    CHECK((*s)["failures"].contains("too_close"));
    // The Wilson interval holds the rate.
    REQUIRE((*s)["success_ci95"].size() == 2);
    CHECK((*s)["success_ci95"][0].get<double>() <= (*s)["success_rate"].get<double>());
    CHECK((*s)["success_ci95"][1].get<double>() >= (*s)["success_rate"].get<double>());
  }
  // The objective's plans: 9 tuning worlds and 4 copies of each, 0.3 m by default.
  CHECK(j["perturbation"]["size"] == 0.3);
  CHECK(j["perturbation"]["copies"] == 36);
  CHECK(j["perturbation"]["after"]["worlds"] == 45);
  CHECK(j["worst_success_clearance"].get<double>() >= 0.1);
  // Three held-out worlds say nothing: the result warns.
  bool small_holdout = false;
  for (const json& w : j["warnings"])
    small_holdout |= contains(w.get<std::string>(), "3 worlds held out");
  CHECK(small_holdout);
  CHECK(contains(o.err, "tune planner: warning: 3 worlds held out"));
  CHECK(j["before"]["worlds"] == 9);
  CHECK(j["holdout"]["before"]["worlds"] == 3);
  CHECK(j["evaluations"].get<int>() <= 30);
  CHECK(j["evaluations"].get<int>() >= 1);
  CHECK(contains(o.err, "tune planner: "));
  CHECK(contains(o.err, "evaluations"));

  const quadtrack::io::PlannerConfig tuned = quadtrack::io::loadPlannerConfig(out.string());
  CHECK(tuned.field.eta == j["params"]["eta"].get<double>());
  CHECK(j["planner"]["q_star"] == j["params"]["q_star"]);
  CHECK(j["planner"]["max_iterations"].get<int>() == tuned.planner.max_iterations);
  const std::string world = (w / "world_0000.yaml").string();
  const Outcome plan = cli({"plan", "--scenario", world, "--planner", out.string(), "--json"});
  CHECK(plan.code == 0);
  CHECK(cli({"plan", "--scenario", world, "--planner", world}).code ==
        2);  // a scenario is not a planner file

  const Outcome human = cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                             "--max-evals", "10"});
  CHECK(human.code == 0);
  CHECK(contains(human.out, "Table I"));
  CHECK(contains(human.out, "success rate"));
  CHECK(contains(human.out, "planner: {eta: "));
}

TEST_CASE("tune planner: bad inputs exit 2 with one line naming the file, flag or valid choices") {
  const fs::path w = worlds("planner_bad", 3, 5);
  const fs::path empty = madeDir("tune_planner_empty");
  Outcome o = cli({"tune", "planner", "--scenarios", empty.string(), "--min-clearance", "0.1"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(contains(o.err,
                 empty.string() + ": expected scenario files (*.yaml) in this folder, found none"));

  writeFile(w / "world_0003.yaml", "start: [0, 0]\ngoal: [1, 1]\nobstacles: []\nplanner: {eta: nan}\n");
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1"}),
                "world_0003.yaml");
  fs::remove(w / "world_0003.yaml");

  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                     "--eta", "2:1"}),
                "key '--eta': expected MIN:MAX with 0 < MIN < MAX, found 2:1");
  o = cli(
      {"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1", "--q-star", "1:1"});
  CHECK(o.code == 2);
  CHECK(contains(o.err, "--q-star"));
  o = cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1", "--algorithm",
           "GN_FOO"});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(contains(o.err, "GN_DIRECT_L"));
  CHECK(contains(o.err, "LN_SBPLX"));
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "-1"}),
                "--min-clearance");
  o = cli({"tune", "planner", "--scenarios", w.string()});
  CHECK(o.code == 2);
  for (const char* bad : {"-0.1", "nan", "2"}) {
    checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                       "--perturbation", bad}),
                  "key '--perturbation': expected a length in [0, 1] m");
  }
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                     "--inflation", "0.3:0.1"}),
                "key '--inflation': expected MIN:MAX with 0 <= MIN < MAX <= 2 m");
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                     "--walk-clearance", "0:nan"}),
                "--walk-clearance");
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                     "--perturbed-copies", "-1"}),
                "--perturbed-copies");

  const fs::path ck = w.parent_path() / "ck";
  CHECK(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1", "--max-evals",
             "3", "--checkpoint", ck.string()})
            .code == 0);
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.2",
                     "--max-evals", "3", "--checkpoint", ck.string()}),
                "checkpoint of a different job");

  // An --out that cannot be written is found before the job, not after it.
  o = cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1", "--out",
           (w / "world_0000.yaml" / "t.yaml").string()});
  CHECK(o.code == 2);
  CHECK(oneLine(o.err));
  CHECK(contains(o.err, "world_0000.yaml is not a folder"));
  CHECK(o.out.empty());

  // Refused by the tuner itself (a zeta range the worlds' descent cannot use):
  // no checkpoint is left to refuse the corrected rerun.
  const fs::path ck2 = w.parent_path() / "ck2";
  checkBadInput(cli({"tune", "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
                     "--zeta", "0.01:1", "--checkpoint", ck2.string()}),
                "--zeta");
  CHECK_FALSE(fs::exists(ck2));
}

TEST_CASE(
    "tune planner killed with SIGKILL and started again resumes from its checkpoint and ends as an "
    "uninterrupted run") {
  const fs::path w = worlds("resume", 30, 8);
  const fs::path dir = w.parent_path();
  const fs::path ck = dir / "job.ck", out = dir / "tuned.yaml", out_ref = dir / "tuned_ref.yaml";
  const std::vector<std::string> common = {
      "tune",        "planner", "--scenarios", w.string(), "--min-clearance", "0.1",
      "--max-evals", "300",     "--seed",      "3",        "--json"};
  std::vector<std::string> reference_args = common;
  reference_args.insert(reference_args.end(), {"--out", out_ref.string()});
  const Outcome reference = cli(reference_args);
  REQUIRE(reference.code == 0);
  const json expected = json::parse(reference.out);

  // The job in its own process, killed once it has recorded some evaluations.
  std::vector<std::string> job = common;
  job.insert(job.end(), {"--jobs", "2", "--checkpoint", ck.string(), "--out", out.string()});
  const pid_t pid = quadtrack::test::spawnQuadtrack(job, quadtrack::test::SpawnOptions{});
  REQUIRE(pid > 0);
  constexpr int kKillAfter = 10;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (records(ck) < kKillAfter && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  REQUIRE(kill(pid, SIGKILL) == 0);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFSIGNALED(status));  // killed, not finished
  const int recorded = records(ck);
  CHECK(recorded >= kKillAfter);
  CHECK(recorded < expected["evaluations"].get<int>());
  CHECK(!fs::exists(out));  // results are written whole at the end, or not at all

  const Outcome resumed = cli(job);
  REQUIRE(resumed.code == 0);
  CHECK(contains(resumed.err, "resuming from " + ck.string()));
  CHECK(json::parse(resumed.out) == expected);
  CHECK(slurpFile(out) == slurpFile(out_ref));
}

TEST_CASE(
    "tune controller --json: K, settle times and peak joint speeds per direction, and a leg YAML "
    "that loads") {
  const fs::path dir = madeDir("tune_controller");
  const fs::path out = dir / "tuned_leg.yaml";
  std::vector<std::string> args = {"tune", "controller", "--leg", kLeg, "--max-joint-speed", "3"};
  args.insert(args.end(), {"--directions", "4", "--out", out.string(), "--checkpoint",
                           (dir / "ck").string(), "--json"});
  const Outcome o = cli(args);
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  // Run again: every evaluation comes from the checkpoint, the result is the same.
  const Outcome again = cli(args);
  REQUIRE(again.code == 0);
  CHECK(contains(again.err, "resuming from"));
  CHECK(contains(again.err, "from the checkpoint"));
  CHECK(json::parse(again.out) == j);
  REQUIRE(j["K"].size() == 3);
  CHECK(j["K"][0].size() == 3);
  REQUIRE(j["directions"].size() == 4);
  for (const json& d : j["directions"]) {
    CHECK(d["settle_time"].get<double>() > 0.0);
    CHECK(d["peak_joint_speed"].get<double>() <= 3.0);
    CHECK(d.contains("beta"));
  }
  CHECK(j["feasible"] == true);
  CHECK(j["worst_settle_time"].get<double>() < j["before"]["worst_settle_time"].get<double>());
  const quadtrack::io::LegConfig tuned = quadtrack::io::loadLegConfig(out.string());
  CHECK(tuned.controller.K(1, 1) == j["K"][1][1].get<double>());
  CHECK(tuned.controller.max_joint_speed_rad_s == 3.0);
  const Outcome track = cli({"track", "--leg", out.string(), "--json"});
  REQUIRE(track.code == 0);
  CHECK(json::parse(track.out)["speed_limit_hit"] == false);

  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--max-joint-speed", "0"},
        {"--max-joint-speed", "3", "--form", "dense"},
        {"--max-joint-speed", "3", "--algorithm", "GN_DIRECT_L"},
        {"--max-joint-speed", "3", "--directions", "0"},
        {"--max-joint-speed", "3", "--gain-bounds", "5:1"},
        {"--max-joint-speed", "0.001"}}) {
    std::vector<std::string> args = {"tune", "controller", "--leg", kLeg};
    args.insert(args.end(), bad.begin(), bad.end());
    const Outcome b = cli(args);
    CAPTURE(bad[bad.size() - 1]);
    CHECK(b.code == 2);
    CHECK(oneLine(b.err));
  }
  // A step beyond the leg's reach is blamed on the step, not on the speed limit.
  const Outcome far = cli({"tune", "controller", "--leg", kLeg, "--max-joint-speed", "3", "--r", "1"});
  CHECK(far.code == 2);
  CHECK(contains(far.err, "key '--r': expected a step length the leg reaches"));
}
