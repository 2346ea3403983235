// quadtrack bench planners: the table, the JSON and bad input.

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "support/cli_runner.hpp"
#include "support/test_data.hpp"

using namespace quadtrack::test;

TEST_CASE("bench planners --json compares every method on the same worlds") {
  const CliOutcome r = cli({"bench", "planners", "--scenarios", kData + "/scenario_saddle.yaml",
                            "--scenarios", kData + "/scenario_ok.yaml", "--json"});
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j["worlds"] == 2);
  REQUIRE(j["methods"].size() == 5);
  const nlohmann::json& gradient = j["methods"][0];
  CHECK(gradient["name"] == "gradient");
  CHECK(gradient["statuses"][0] == "saddle");  // the disc straight ahead
  for (const nlohmann::json& m : j["methods"]) {
    CHECK(m["worlds"] == 2);
    CHECK(m["successes"].get<int>() <= m["reached"].get<int>());
    CHECK(m["mean_time_per_plan"].get<double>() >= 0.0);
  }
  CHECK(j["methods"][4]["name"] == "navigation");
  CHECK(j["methods"][4]["successes"] == 2);
  CHECK(j["figure_world"] == kData + "/scenario_saddle.yaml");  // where gradient fails
}

TEST_CASE("bench planners --out writes the table and the figure") {
  const std::filesystem::path dir = freshDir("bench_planners");
  const CliOutcome r = cli({"bench", "planners", "--scenarios", kData + "/scenario_saddle.yaml",
                            "--out", dir.string()});
  REQUIRE(r.code == 0);
  CHECK(r.out.find("navigation") != std::string::npos);
  CHECK(std::filesystem::exists(dir / "planners.csv"));
  CHECK(std::filesystem::exists(dir / "planner_paths.png"));
}

TEST_CASE("bench planners bad input is one line and exit 2") {
  CliOutcome r = cli({"bench", "planners", "--scenarios", kData + "/missing.yaml"});
  CHECK(r.code == 2);
  CHECK(oneLine(r.err));
  r = cli({"bench", "planners", "--scenarios", kData + "/scenario_ok.yaml", "--figure-world", "3"});
  CHECK(r.code == 2);
  CHECK(r.err.find("--figure-world") != std::string::npos);
  r = cli({"bench", "planners", "--scenarios", kData + "/scenario_ok.yaml", "--min-clearance", "-1"});
  CHECK(r.code == 2);
  CHECK(r.err.find("--min-clearance") != std::string::npos);
  // The flags come from the settings' field descriptions; -1 is no longer "automatic".
  r = cli({"bench", "planners", "--scenarios", kData + "/scenario_ok.yaml", "--figure-world", "-1"});
  CHECK(r.code == 2);
  CHECK(r.err == "quadtrack: key '--figure-world': expected an integer >= 0, found -1\n");
}
