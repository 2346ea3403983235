#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "support/cli_runner.hpp"

using quadtrack::test::cli;
using quadtrack::test::freshDir;
using Outcome = quadtrack::test::CliOutcome;
namespace fs = std::filesystem;

namespace {
const std::string kData = QUADTRACK_TEST_DATA_DIR;
const std::string kLeg = kData + "/leg_ok.yaml";
const std::string kRobot = kData + "/verify/robot.yaml";
const std::string kPatch = kData + "/verify/leg_patch.yaml";

// Bad input: exit 2 and one line on stderr containing `what`.
void checkBadInput(const std::vector<std::string>& args, const std::string& what) {
  quadtrack::test::checkBadInput(cli(args), what);
}
}  // namespace

TEST_CASE("reach --json prints the envelope contract and --out writes CSV, JSON and the polar plot") {
  const fs::path dir = freshDir("envelope");
  const Outcome o = cli({"reach", "--leg", kLeg, "--directions", "12", "--out", dir.string(), "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  REQUIRE(j["envelope"].size() == 12);
  CHECK(j["envelope"][0]["beta"].get<double>() == 0.0);
  CHECK(j["envelope"][3]["r_max"].get<double>() > 0.05);
  CHECK(j["envelope"][3]["status"] == "Solve_Succeeded");
  CHECK(j["min_r_max"].get<double>() == doctest::Approx(0.0624264).epsilon(1e-4));
  CHECK(j["argmin_beta"].get<double>() == doctest::Approx(3 * M_PI / 2));
  CHECK(j["solver"]["iterations"].get<int>() > 0);
  CHECK(j["solver"]["failures"] == 0);
  for (const char* f : {"reach.csv", "reach.json", "reach_envelope.png", "plot/reach_envelope.gp"})
    CHECK_MESSAGE(fs::exists(dir / f), f);
  CHECK(fs::file_size(dir / "reach_envelope.png") > 10000);
  std::ifstream csv(dir / "reach.csv");
  std::string header;
  std::getline(csv, header);
  CHECK(header == "beta,r_max,leg,iterations,warm_start,status");
  std::ifstream saved(dir / "reach.json");
  CHECK(nlohmann::json::parse(saved) == j);
}

TEST_CASE("reach --point says whether a point is reachable and gives the nearest reachable one") {
  Outcome o = cli({"reach", "--leg", kLeg, "--point", "0.1,0.02,0.05", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["reachable"] == true);
  CHECK(j["q"].size() == 3);
  CHECK(j["distance"].get<double>() < 1e-7);
  o = cli({"reach", "--leg", kLeg, "--point", "0.5,0,0", "--json"});
  REQUIRE(o.code == 0);
  j = nlohmann::json::parse(o.out);
  CHECK(j["reachable"] == false);
  CHECK_FALSE(j.contains("q"));
  CHECK(j["nearest"][0].get<double>() == doctest::Approx(0.18).epsilon(1e-6));
  CHECK(j["distance"].get<double>() == doctest::Approx(0.32).epsilon(1e-6));
}

TEST_CASE("reach --check reports steps beyond the envelope and exits 0 either way") {
  const fs::path dir = freshDir("check");
  const Outcome o = cli({"reach", "--leg", kLeg, "--check", kData + "/verify/steps_mixed.csv",
                         "--directions", "8", "--out", dir.string(), "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["steps"] == 3);
  CHECK(j["violations"] == 1);
  CHECK(j["worst"]["index"] == 1);
  CHECK(j["worst"]["line"] == 3);
  CHECK(j["worst"]["margin"].get<double>() < 0.0);
  CHECK(j["worst"]["r"].get<double>() == doctest::Approx(0.2));
  CHECK(fs::exists(dir / "check.csv"));
  CHECK(fs::exists(dir / "reach_envelope.png"));
}

TEST_CASE("reach --robot takes each leg in its hip frame and the envelope names the limiting leg") {
  const Outcome o = cli({"reach", "--robot", kRobot, "--directions", "8", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  REQUIRE(j["legs"].size() == 4);
  CHECK(j["legs"][0]["name"] == "front_left");
  CHECK(j["envelope"][0].contains("leg"));
  double min_over_legs = 1.0;
  for (const auto& leg : j["legs"]) min_over_legs = std::min(min_over_legs, leg["min_r_max"].get<double>());
  CHECK(j["min_r_max"].get<double>() == doctest::Approx(min_over_legs));
}

TEST_CASE("verify lyapunov --json reports the verdict, the counterexample and the checked states") {
  Outcome o = cli({"verify", "lyapunov", "--leg", kLeg, "--samples", "2000", "--starts", "4", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "violated");  // at the joint limits
  CHECK(j["counterexample"]["cause"] == "joint_limit");
  CHECK(j["counterexample"]["V_after"].get<double>() >= j["counterexample"]["V_before"].get<double>());
  for (const char* k : {"q", "target", "e", "V_before", "V_after"}) CHECK(j["counterexample"].contains(k));
  CHECK(j["checked"]["samples"] == 2000);
  CHECK(j["checked"]["starts"] == 4);
  CHECK(j["max_dt"].is_null());
  CHECK(j["worst_decrease_ratio"].get<double>() >= 1.0);

  o = cli({"verify", "lyapunov", "--leg", kLeg, "--samples", "2000", "--starts", "4", "--sigma-min",
           "0.01", "--exclude-clamped", "--json"});
  REQUIRE(o.code == 0);
  j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "holds");
  CHECK(j["counterexample"].is_null());
  CHECK(j["worst_decrease_ratio"].get<double>() < 1.0);
}

TEST_CASE("verify lyapunov --find-max-dt gives the largest dt for which V decreased") {
  const Outcome o = cli({"verify", "lyapunov", "--leg", kData + "/verify/leg_euler.yaml", "--samples",
                         "500", "--starts", "4", "--sigma-min", "0.01", "--exclude-clamped",
                         "--find-max-dt", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "holds");
  CHECK(j["max_dt"].get<double>() > 0.001);
  CHECK(j["max_dt"].get<double>() < 0.4);  // below the linear bound 2 / k of explicit Euler
  CHECK(j["max_dt_search"]["violation"]["cause"] == "integration");
}

TEST_CASE("verify descent --json reports that U decreases and the alpha bound") {
  const Outcome o = cli({"verify", "descent", "--scenario", kData + "/scenario_ok.yaml", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["decreasing"] == true);
  CHECK(j["violations"] == 0);
  CHECK(j["first_violation"].is_null());
  CHECK(j["alpha_max"].get<double>() > j["alpha"].get<double>());
  CHECK(j["alpha_max_unshortened"].get<double>() > 0.0);
}

TEST_CASE("bad input to reach and verify exits 2 with one line naming the file, key or flag") {
  checkBadInput({"reach", "--leg", kData + "/verify/leg_home_outside.yaml"}, "leg.home[1]");
  checkBadInput({"reach", "--leg", kData + "/verify/leg_limits_reversed.yaml"},
                "leg.joint_limits[1]");
  checkBadInput({"verify", "lyapunov", "--leg", kData + "/verify/leg_non_spd.yaml"}, "controller.K");
  checkBadInput({"reach", "--leg", kLeg, "--directions", "0"}, "--directions");
  checkBadInput({"reach", "--leg", kLeg, "--point", "1,2"}, "--point");
  checkBadInput({"reach", "--leg", kLeg, "--point", "1,2,x"}, "--point");
  checkBadInput({"reach", "--leg", kLeg, "--point", "1,2,3,4"}, "--point");
  checkBadInput({"reach", "--leg", kLeg, "--check", kData + "/verify/steps_bad_number.csv"},
                "steps_bad_number.csv:3: key 'beta'");
  checkBadInput({"reach", "--leg", kLeg, "--check", kData + "/verify/steps_negative_r.csv"},
                "steps_negative_r.csv:3: key 'r'");
  checkBadInput({"reach", "--leg", kLeg, "--check", kData + "/verify/steps_short_row.csv"},
                "steps_short_row.csv:3");
  checkBadInput({"reach", "--leg", kLeg, "--check", "/no/such/steps.csv"}, "/no/such/steps.csv");
  checkBadInput({"reach", "--leg", kLeg, "--sigma-min", "0.05"}, "--sigma-min");
  checkBadInput({"reach", "--leg", kLeg, "--sigma-min", "-1"}, "--sigma-min");
  checkBadInput({"reach"}, "--leg");
  checkBadInput({"reach", "--leg", kLeg, "--robot", kRobot}, "excludes");
  checkBadInput({"reach", "--robot", kRobot, "--point", "0.1,0,0"}, "--point");
  // A leg file given as a robot: the robot file now has a controller section of its own
  // (walk), so what is missing is the hips.
  checkBadInput({"reach", "--robot", kLeg}, "key 'hips'");
  checkBadInput({"verify", "lyapunov", "--leg", kLeg, "--samples", "0"}, "--samples");
  checkBadInput({"verify", "lyapunov", "--leg", kLeg, "--dt", "-0.001"}, "--dt");
  checkBadInput({"verify", "lyapunov", "--leg", kLeg, "--radius", "nan"}, "--radius");
  checkBadInput({"verify", "descent", "--scenario", "/no/such/S.yaml"}, "/no/such/S.yaml");
  checkBadInput({"verify"}, "subcommand is required");
}

TEST_CASE("verify lyapunov --certify --json gives the verdict, the claim and the boxes, --certificate re-checks") {
  const fs::path dir = freshDir("certify");
  fs::create_directories(dir);
  const std::string cert = (dir / "patch.cert").string();
  Outcome o = cli({"verify", "lyapunov", "--leg", kPatch, "--certify", "--sigma-min", "0.01",
                   "--exclude-clamped", "--margin", "0.009", "--certificate", cert, "--jobs", "2",
                   "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "certified");
  CHECK(j["claim"]["margin"].get<double>() == 0.009);
  CHECK(j["claim"]["exclude_clamped"] == true);
  CHECK(j["claim"]["dt"].get<double>() == 0.001);
  CHECK(j["boxes"]["proved"].get<long>() > 1);
  CHECK(j["boxes"]["undecided"] == 0);
  CHECK(j["proved_volume_fraction"].get<double>() == doctest::Approx(1.0));
  CHECK(j["worst_proved_bound"].get<double>() < 0.991);
  CHECK(j["counterexample"].is_null());
  CHECK(j["certified_max_dt"].is_null());
  CHECK(j["falsified_max_dt"].is_null());
  CHECK(j["time"].get<double>() >= 0.0);
  REQUIRE(fs::exists(cert));

  o = cli({"verify", "check-certificate", "--leg", kPatch, "--certificate", cert, "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json c = nlohmann::json::parse(o.out);
  CHECK(c["valid"] == true);
  CHECK(c["proved"] == j["boxes"]["proved"]);
  CHECK(c["worst_bound"] == j["worst_proved_bound"]);
  o = cli({"verify", "check-certificate", "--leg", kPatch, "--certificate", cert});
  CHECK(o.code == 0);
  CHECK(o.out.find("verify check-certificate: valid") == 0);
  // On two threads: the same report, byte for byte.
  const Outcome two = cli({"verify", "check-certificate", "--leg", kPatch, "--certificate", cert, "--jobs", "2"});
  CHECK(two.code == 0);
  CHECK(two.out == o.out);
  checkBadInput({"verify", "check-certificate", "--leg", kPatch, "--certificate", cert, "--jobs", "300"},
                "--jobs");

  // The old flag name still works, with the same result.
  o = cli({"verify", "lyapunov", "--leg", kPatch, "--certify", "--sigma-min", "0.01",
           "--exclude-clamped", "--margin", "0.009", "--threads", "1", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  CHECK(nlohmann::json::parse(o.out)["boxes"] == j["boxes"]);

  // Tampered: a leaf's bound lowered.
  std::ifstream in(cert);
  std::stringstream text;
  text << in.rdbuf();
  std::string t = text.str();
  const std::size_t leaf = t.find("\np 0.99");
  REQUIRE(leaf != std::string::npos);
  t.replace(leaf + 1, 8, "p 0.5000");
  const std::string bad = (dir / "tampered.cert").string();
  std::ofstream(bad) << t;
  checkBadInput({"verify", "check-certificate", "--leg", kPatch, "--certificate", bad},
                "below the enclosure");
  checkBadInput({"verify", "check-certificate", "--leg", kData + "/verify/leg_patch_other.yaml",
                 "--certificate", cert},
                "another controller: controller.K");
  checkBadInput({"verify", "check-certificate", "--leg", kPatch, "--certificate", kPatch},
                "first line");
  checkBadInput({"verify", "check-certificate", "--leg", kPatch, "--certificate", "/no/such.cert"},
                "/no/such.cert");
}

TEST_CASE("verify lyapunov --certify refutes explicit Euler with dt lambda_max(K) > 2 and says unknown on a spent budget") {
  Outcome o = cli({"verify", "lyapunov", "--leg", kData + "/verify/leg_patch_euler.yaml", "--certify",
                   "--dt", "0.5", "--sigma-min", "0.01", "--exclude-clamped", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "refuted");
  CHECK(j["counterexample"]["ratio"].get<double>() > 1.0);
  CHECK(j["counterexample"]["ratio_lower_bound"].get<double>() > 1.0);
  o = cli({"verify", "lyapunov", "--leg", kPatch, "--certify", "--margin", "0.0099", "--max-boxes",
           "50", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "unknown");
  CHECK(j["boxes"]["total"] == 50);
  CHECK(j["boxes"]["undecided_boxes"].size() > 0);
  CHECK(j["proved_volume_fraction"].get<double>() < 1.0);
  const fs::path none = freshDir("unknown_cert");
  fs::create_directories(none);
  o = cli({"verify", "lyapunov", "--leg", kPatch, "--certify", "--margin", "0.0099", "--max-boxes",
           "50", "--certificate", (none / "x.cert").string()});
  CHECK(o.code == 0);
  CHECK(o.err.find("no certificate written: the verdict is unknown") != std::string::npos);
}

TEST_CASE("bad --certify input exits 2 naming the flag") {
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--radius", "0"}, "--radius");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--margin", "1"}, "--margin");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--margin", "-0.1"}, "--margin");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--sigma-min", "0.5"},
                "the region is empty");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--max-boxes", "0"},
                "--max-boxes");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--time-limit", "0"},
                "--time-limit");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--jobs", "300"}, "--jobs");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--margin", "0.1"}, "--margin");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--jobs", "-1"}, "--jobs");
  // The rotation symmetry needs exclude_clamped (a clamp of the first joint does not commute with it).
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--rotation-symmetry"},
                "--rotation-symmetry");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--rotation-symmetry"}, "--rotation-symmetry");
}

TEST_CASE("verify lyapunov --target-speed: the certificate states the moving target and re-checks, bad speeds exit 2") {
  const fs::path dir = freshDir("moving");
  fs::create_directories(dir);
  const std::string cert = (dir / "moving.cert").string();
  Outcome o = cli({"verify", "lyapunov", "--leg", kPatch, "--certify", "--sigma-min", "0.01",
                   "--exclude-clamped", "--target-speed", "0.1", "--error-min", "0.008",
                   "--certificate", cert, "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["verdict"] == "certified");
  CHECK(j["claim"]["target_speed"].get<double>() == 0.1);
  CHECK(j["claim"]["error_min"].get<double>() == 0.008);
  CHECK(j["claim"]["statement"].get<std::string>().find("|v| <= 0.1 m/s") != std::string::npos);
  o = cli({"verify", "check-certificate", "--leg", kPatch, "--certificate", cert, "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  const nlohmann::json c = nlohmann::json::parse(o.out);
  CHECK(c["claim"] == j["claim"]);
  CHECK(c["proved"] == j["boxes"]["proved"]);
  // The falsifier: the same annulus when stated, the second-order e_min when not.
  o = cli({"verify", "lyapunov", "--leg", kPatch, "--sigma-min", "0.01", "--exclude-clamped",
           "--target-speed", "0.1", "--error-min", "0.008", "--samples", "2000", "--starts", "2",
           "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  nlohmann::json f = nlohmann::json::parse(o.out);
  CHECK(f["region"]["error_min"] == j["claim"]["error_min"]);
  CHECK(f["verdict"] == "holds");
  o = cli({"verify", "lyapunov", "--leg", kPatch, "--sigma-min", "0.01", "--exclude-clamped",
           "--target-speed", "0.1", "--samples", "2000", "--starts", "2", "--json"});
  REQUIRE_MESSAGE(o.code == 0, o.err);
  f = nlohmann::json::parse(o.out);
  CHECK(f["region"]["error_min"].get<double>() == doctest::Approx(0.0031316).epsilon(1e-3));
  CHECK(f["region"]["target_speed"].get<double>() == 0.1);
  CHECK(f["verdict"] == "holds");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--target-speed", "-1"}, "--target-speed");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--sigma-min", "0.01",
                 "--target-speed", "0.1", "--error-min", "0"},
                "--error-min");
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--certify", "--target-speed", "0.1"},
                "--error-min");  // sigma_min 0: no second-order bound
  checkBadInput({"verify", "lyapunov", "--leg", kPatch, "--error-min", "0.03"}, "--error-min");
}
