#include "quadtrack/io/files.hpp"

#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
namespace fs = std::filesystem;

using quadtrack::test::madeDir;
using quadtrack::test::slurpFile;

TEST_CASE("atomic writes replace the file whole and leave no temporary behind") {
  const fs::path dir = madeDir("files_test_atomic");
  const std::string target = (dir / "out.csv").string();
  io::writeFileAtomic(target, "old\n");
  io::writeFileAtomic(target, "new content\n");
  CHECK(slurpFile(target) == "new content\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  CHECK(entries == 1);
  CHECK_THROWS_AS(io::writeFileAtomic((dir / "missing" / "x.csv").string(), "x"), io::InputError);
}

TEST_CASE("an output folder that is a file is bad input") {
  const fs::path dir = madeDir("files_test_notdir");
  io::writeFileAtomic((dir / "f").string(), "x");
  CHECK_THROWS_WITH_AS(io::ensureDirectory((dir / "f").string()),
                       doctest::Contains("not a folder"), io::InputError);
}

TEST_CASE("numeric CSV reading checks header, row length and every number") {
  const fs::path dir = madeDir("files_test_csv");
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
  const fs::path dir = madeDir("files_test_steps");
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

TEST_CASE("a results folder is written beside the old one and swapped in whole on commit") {
  const fs::path dir = madeDir("files_test_result_folder");
  const std::string R = (dir / "R").string();
  {
    io::ResultFolder first(R, "quadtrack test");
    io::writeFileAtomic(first.file("a.csv"), "one\n");
    CHECK_FALSE(fs::exists(dir / "R"));  // nothing under the final name before the commit
    first.commit();
  }
  CHECK(slurpFile(dir / "R" / "a.csv") == "one\n");
  CHECK(slurpFile(dir / "R" / io::kResultMarker) == "quadtrack test\na.csv\n");
  {
    io::ResultFolder abandoned(R, "quadtrack test");
    io::writeFileAtomic(abandoned.file("b.csv"), "two\n");
  }  // destroyed without commit: an error or an exception on the way
  CHECK(slurpFile(dir / "R" / "a.csv") == "one\n");
  CHECK_FALSE(fs::exists(dir / "R" / "b.csv"));
  {
    io::ResultFolder second(R, "quadtrack test");
    io::writeFileAtomic(second.file("b.csv"), "two\n");
    second.commit();
  }
  CHECK_FALSE(fs::exists(dir / "R" / "a.csv"));  // replaced whole
  CHECK(slurpFile(dir / "R" / "b.csv") == "two\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  CHECK(entries == 1);  // no staging folder left beside it
  CHECK_THROWS_WITH_AS(io::ResultFolder(R, "quadtrack other"),
                       doctest::Contains("holds the result of 'quadtrack test'"), io::InputError);
  std::ofstream(dir / "R" / "notes.txt") << "mine";
  CHECK_THROWS_WITH_AS(io::ResultFolder(R, "quadtrack test"),
                       doctest::Contains("holds notes.txt, which 'quadtrack test' did not write"),
                       io::InputError);
}

TEST_CASE("what a killed job left beside a result is removed by the next job, not what a live one writes") {
  const fs::path dir = madeDir("files_test_leftovers");
  constexpr const char* kDeadPid = "999999999";  // above Linux's pid_max
  fs::create_directories(dir / (std::string(".R.quadtrack-") + kDeadPid + "-abc"));
  std::ofstream(dir / (std::string(".f.csv.tmp-") + kDeadPid + "-abc")) << "torn";
  const std::string live = ".R.quadtrack-" + std::to_string(::getppid()) + "-xyz";
  fs::create_directories(dir / live);
  io::ResultFolder folder((dir / "R").string(), "quadtrack test");
  folder.commit();
  io::writeFileAtomic((dir / "f.csv").string(), "whole\n");
  CHECK_FALSE(fs::exists(dir / (std::string(".R.quadtrack-") + kDeadPid + "-abc")));
  CHECK_FALSE(fs::exists(dir / (std::string(".f.csv.tmp-") + kDeadPid + "-abc")));
  CHECK(fs::exists(dir / live));
}

TEST_CASE("outputs are compared with inputs by device and inode, folders included") {
  const fs::path dir = madeDir("files_test_apart");
  io::writeFileAtomic((dir / "in.csv").string(), "x\n");
  fs::create_hard_link(dir / "in.csv", dir / "link.csv");
  fs::create_directories(dir / "worlds");
  CHECK_THROWS_WITH_AS(io::requireApart({{"--in", (dir / "in.csv").string()}},
                                        {{"--out", (dir / "link.csv").string()}}),
                       doctest::Contains("--out is the same file as the input --in"),
                       io::InputError);
  CHECK_THROWS_WITH_AS(io::requireApart({{"--scenarios", (dir / "worlds").string()}},
                                        {{"--checkpoint", (dir / "worlds" / "new.ck").string()}}),
                       doctest::Contains("inside the input folder --scenarios"), io::InputError);
  CHECK_THROWS_WITH_AS(io::requireApart({{"--in", (dir / "in.csv").string()}},
                                        {{"--out", dir.string()}}),
                       doctest::Contains("is inside the output folder --out"), io::InputError);
  CHECK_NOTHROW(io::requireApart({{"--in", (dir / "in.csv").string()}, {"--none", ""}},
                                 {{"--out", (dir / "other.csv").string()}}));
}

TEST_CASE("input files are read only when regular and at most 64 MiB") {
  const fs::path dir = madeDir("files_test_input_files");
  io::writeFileAtomic((dir / "ok.yaml").string(), "a: 1\n");
  CHECK(io::readInputFile((dir / "ok.yaml").string(), "a YAML file") == "a: 1\n");
  CHECK_THROWS_WITH_AS(io::readInputFile((dir / "missing").string(), "a YAML file"),
                       doctest::Contains("cannot read file: No such file"), io::InputError);
  CHECK_THROWS_WITH_AS(io::readInputFile(dir.string(), "a YAML file"),
                       doctest::Contains("expected a YAML file, found a folder"), io::InputError);
  CHECK_THROWS_WITH_AS(io::readInputFile("/dev/zero", "a CSV file"),
                       doctest::Contains("expected a CSV file, found a character device"),
                       io::InputError);
  { std::ofstream(dir / "big.csv") << "x"; }
  fs::resize_file(dir / "big.csv", io::kMaxInputFileBytes + 1);  // sparse
  CHECK_THROWS_WITH_AS(io::readInputFile((dir / "big.csv").string(), "a CSV file"),
                       doctest::Contains("at most 64.0 MiB"), io::InputError);
}
