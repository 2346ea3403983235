#include "quadtrack/io/files.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
namespace fs = std::filesystem;

namespace {
fs::path freshDir(const std::string& name) {
  const fs::path dir = quadtrack::test::scratchPath("files_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST_CASE("atomic writes replace the file whole and leave no temporary behind") {
  const fs::path dir = freshDir("atomic");
  const std::string target = (dir / "out.csv").string();
  io::writeFileAtomic(target, "old\n");
  io::writeFileAtomic(target, "new content\n");
  CHECK(slurp(target) == "new content\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  CHECK(entries == 1);
  CHECK_THROWS_AS(io::writeFileAtomic((dir / "missing" / "x.csv").string(), "x"), io::InputError);
}

TEST_CASE("an output folder that is a file is bad input") {
  const fs::path dir = freshDir("notdir");
  io::writeFileAtomic((dir / "f").string(), "x");
  CHECK_THROWS_WITH_AS(io::ensureDirectory((dir / "f").string()),
                       doctest::Contains("not a folder"), io::InputError);
}

TEST_CASE("numeric CSV reading checks header, row length and every number") {
  const fs::path dir = freshDir("csv");
  const auto write = [&dir](const std::string& text) {
    const std::string path = (dir / "t.csv").string();
    io::writeFileAtomic(path, text);
    return path;
  };
  const std::vector<std::string> cols = {"r", "beta", "x", "y"};
  const io::NumericCsv ok = io::readNumericCsv(write("r,beta,x,y\n0.02, 0.78,1,2\n\n0.01,0,1,2.5\n"), cols);
  CHECK(ok.rows.size() == 2);
  CHECK(ok.rows[1][3] == 2.5);
  CHECK(ok.lines[1] == 4);
  CHECK_THROWS_WITH_AS(io::readNumericCsv(write("r,beta,x\n1,2,3\n"), cols),
                       doctest::Contains("t.csv:1: key 'header'"), io::InputError);
  CHECK_THROWS_WITH_AS(io::readNumericCsv(write("r,beta,x,y\n1,2,3\n"), cols),
                       doctest::Contains(":2: key 'row': expected 4 comma-separated numbers, found 3 cells"),
                       io::InputError);
  CHECK_THROWS_WITH_AS(io::readNumericCsv(write("r,beta,x,y\n1,nan,3,4\n"), cols),
                       doctest::Contains(":2: key 'beta': expected a finite number, found 'nan'"),
                       io::InputError);
  CHECK_THROWS_WITH_AS(io::readNumericCsv(write("r,beta,x,y\n1,2x,3,4\n"), cols),
                       doctest::Contains("found '2x'"), io::InputError);
  CHECK_THROWS_WITH_AS(io::readNumericCsv(write("r,beta,x,y\n"), cols),
                       doctest::Contains("found none"), io::InputError);
  CHECK_THROWS_WITH_AS(io::readNumericCsv(write(""), cols), doctest::Contains("empty file"),
                       io::InputError);
}

TEST_CASE("steps.csv written by the results layer reads back exactly") {
  const std::vector<CrabStep> steps = {
      CrabStep{0.02, 0.7853981633974483, Eigen::Vector2d(0, 0), Eigen::Vector2d(0.1 + 1e-17, 1.0 / 3.0)}};
  const fs::path dir = freshDir("steps");
  const std::string path = (dir / "steps.csv").string();
  io::writeFileAtomic(path, io::stepsCsv(steps));
  const io::NumericCsv back = io::readNumericCsv(path, {"r", "beta", "x", "y"});
  CHECK(back.rows[0][1] == steps[0].beta_rad);
  CHECK(back.rows[0][3] == steps[0].end_W.y());
}

TEST_CASE("plan JSON carries the contract's fields and infinity becomes null") {
  PlanResult r;
  r.status = PlanStatus::kSaddle;
  r.min_clearance_m = std::numeric_limits<double>::infinity();
  r.critical_eigenvalues = Eigen::Vector2d(-1, 2);
  const nlohmann::json j = io::planJson(r, 7);
  for (const char* key : {"status", "iterations", "path_length", "min_clearance", "final_position",
                          "final_distance", "steps"})
    CHECK(j.contains(key));
  CHECK(j["status"] == "saddle");
  CHECK(j["min_clearance"].is_null());
  CHECK(j["steps"] == 7);
  CHECK(j["critical_eigenvalues"][0] == -1.0);
}
