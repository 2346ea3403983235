#include "quadtrack/tune/checkpoint.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "quadtrack/io/input_error.hpp"
#include "support/scratch.hpp"

using quadtrack::io::InputError;
using quadtrack::tune::EvaluationJournal;
namespace fs = std::filesystem;

namespace {
fs::path freshFile(const std::string& name) {
  const fs::path f = quadtrack::test::scratchPath("checkpoint_test_" + name);
  fs::remove(f);
  return f;
}
}  // namespace

TEST_CASE("a journal reopened for the same job finds every record with its exact values") {
  const fs::path f = freshFile("roundtrip");
  const std::vector<double> x1 = {0.1, -std::log(3.0), 1e-300}, x2 = {M_PI, 2.0, -0.0};
  {
    EvaluationJournal j(f.string(), "job A");
    CHECK(j.loaded() == 0);
    CHECK(!j.find(x1));
    j.record(x1, {1.0 / 3.0, -2.5});
    j.record(x2, {std::nextafter(1.0, 2.0), INFINITY});
    CHECK(j.find(x1)->at(0) == 1.0 / 3.0);
  }
  EvaluationJournal j(f.string(), "job A");
  CHECK(j.loaded() == 2);
  REQUIRE(j.find(x2));
  CHECK(j.find(x2)->at(0) == std::nextafter(1.0, 2.0));
  CHECK(std::isinf(j.find(x2)->at(1)));
  CHECK(j.find(x1)->at(1) == -2.5);
  CHECK(!j.find({0.1, -std::log(3.0), 2e-300}));
}

TEST_CASE("a torn last record (a job killed mid-write) is dropped and overwritten") {
  const fs::path f = freshFile("torn");
  {
    EvaluationJournal j(f.string(), "job");
    j.record({1.0}, {2.0, 0.0});
  }
  std::ofstream(f, std::ios::app) << "x 0x1p+1 = 0x1.8p";  // no newline: torn
  {
    EvaluationJournal j(f.string(), "job");
    CHECK(j.loaded() == 1);
    j.record({3.0}, {4.0, 0.0});
  }
  EvaluationJournal j(f.string(), "job");
  CHECK(j.loaded() == 2);
  CHECK(j.find({3.0})->at(0) == 4.0);
}

TEST_CASE("a checkpoint of another job, another file or a corrupt record is an input error") {
  const fs::path f = freshFile("other");
  { EvaluationJournal j(f.string(), "job A"); }
  CHECK_THROWS_WITH_AS(EvaluationJournal(f.string(), "job B"),
                       doctest::Contains("checkpoint of a different job"), InputError);
  const fs::path g = freshFile("notone");
  std::ofstream(g) << "hello\n";
  CHECK_THROWS_WITH_AS(EvaluationJournal(g.string(), "job"),
                       doctest::Contains("expected a quadtrack tune checkpoint"), InputError);
  { EvaluationJournal j(f.string(), "job A"); }
  std::ofstream(f, std::ios::app) << "x 0x1p+1 = zz\n";
  CHECK_THROWS_WITH_AS(EvaluationJournal(f.string(), "job A"), doctest::Contains("line 3"),
                       InputError);
  CHECK_THROWS_AS(EvaluationJournal("/no/such/dir/ck", "job"), InputError);
}
