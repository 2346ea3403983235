#include "quadtrack/tune/measurements.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;
namespace fs = std::filesystem;

TEST_CASE(
    "simulated measurements lie on eq. (9) at reading + offset within the noise, readings within "
    "the limits") {
  LegParams leg = paper::leg();
  leg.theta_offset_rad = Eigen::Vector3d(0.1, -0.2, 0.05);
  MeasurementSimParams sim;
  sim.count = 2000;
  sim.noise_m = 1e-3;
  const SimulatedMeasurements data = simulateMeasurements(leg, sim);
  REQUIRE(data.measurements.size() == 2000);
  CHECK(data.outliers.empty());
  double sum2 = 0.0;
  for (const LegMeasurement& m : data.measurements) {
    CHECK(withinLimits(leg, m.q_rad));
    sum2 += (m.p_HF_m - footPosition(leg, m.q_rad)).squaredNorm();
  }
  // Per-axis standard deviation of the residuals: the noise (3 * 2000 draws, 2 % accuracy).
  CHECK(std::sqrt(sum2 / (3 * 2000)) == doctest::Approx(1e-3).epsilon(0.05));
}

TEST_CASE(
    "the requested share of rows gets a gross error of 1 to 5 cm, the same rows for the same "
    "seed") {
  MeasurementSimParams sim;
  sim.count = 200;
  sim.noise_m = 0.0;
  sim.outlier_fraction = 0.1;
  sim.seed = 9;
  const SimulatedMeasurements a = simulateMeasurements(paper::leg(), sim);
  const SimulatedMeasurements b = simulateMeasurements(paper::leg(), sim);
  REQUIRE(a.outliers.size() == 20);
  CHECK(a.outliers == b.outliers);
  CHECK(std::is_sorted(a.outliers.begin(), a.outliers.end()));
  for (std::size_t i = 0; i < a.measurements.size(); ++i) {
    const double error =
        (a.measurements[i].p_HF_m - footPosition(paper::leg(), a.measurements[i].q_rad)).norm();
    const bool outlier =
        std::find(a.outliers.begin(), a.outliers.end(), static_cast<int>(i)) != a.outliers.end();
    if (outlier) {
      CHECK(error >= MeasurementSimParams::kOutlierMin_m - 1e-12);
      CHECK(error <= MeasurementSimParams::kOutlierMax_m + 1e-12);
    } else {
      CHECK(error < 1e-15);
    }
    CHECK(a.measurements[i].p_HF_m == b.measurements[i].p_HF_m);
  }
  sim.seed = 10;
  CHECK(simulateMeasurements(paper::leg(), sim).outliers != a.outliers);
}

TEST_CASE("the measurement CSV reads back exactly, with file lines") {
  MeasurementSimParams sim;
  sim.count = 7;
  const SimulatedMeasurements data = simulateMeasurements(paper::leg(), sim);
  const fs::path file = quadtrack::test::scratchPath("measurements_roundtrip.csv");
  io::writeFileAtomic(file.string(), measurementsCsv(data.measurements));
  std::vector<int> lines;
  const std::vector<LegMeasurement> back = loadMeasurementsCsv(file.string(), &lines);
  REQUIRE(back.size() == 7);
  for (std::size_t i = 0; i < back.size(); ++i) {
    CHECK(back[i].q_rad == data.measurements[i].q_rad);
    CHECK(back[i].p_HF_m == data.measurements[i].p_HF_m);
    CHECK(lines[i] == static_cast<int>(i) + 2);
  }
}

TEST_CASE("invalid simulation settings are ParamErrors naming the field") {
  MeasurementSimParams sim;
  sim.count = 0;
  CHECK_THROWS_WITH_AS(validate(sim), doctest::Contains("key 'count'"), ParamError);
  sim = {};
  sim.noise_m = -1e-3;
  CHECK_THROWS_WITH_AS(validate(sim), doctest::Contains("key 'noise'"), ParamError);
  sim = {};
  sim.outlier_fraction = 1.0;
  CHECK_THROWS_WITH_AS(validate(sim), doctest::Contains("key 'outliers'"), ParamError);
}
