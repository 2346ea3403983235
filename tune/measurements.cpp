#include "quadtrack/tune/measurements.hpp"
#include "quadtrack/common/random.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"

namespace quadtrack::tune {

void validate(const MeasurementSimParams& params) { fields::validate(params, ""); }

SimulatedMeasurements simulateMeasurements(const LegParams& leg,
                                           const MeasurementSimParams& params) {
  validate(leg);
  validate(params);
  std::mt19937_64 rng(params.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  SimulatedMeasurements out;
  out.measurements.resize(static_cast<std::size_t>(params.count));
  for (LegMeasurement& m : out.measurements) {
    for (int j = 0; j < 3; ++j)
      m.q_rad(j) = leg.q_min_rad(j) + unit(rng) * (leg.q_max_rad(j) - leg.q_min_rad(j));
    const Eigen::Vector3d theta = m.q_rad + leg.theta_offset_rad;
    m.p_HF_m = footPositionDh<double>(leg.a_m, theta);
    for (int i = 0; i < 3; ++i) m.p_HF_m(i) += params.noise_m * noise(rng);
  }

  const int n_outliers =
      static_cast<int>(std::lround(params.outlier_fraction * static_cast<double>(params.count)));
  std::vector<int> rows(static_cast<std::size_t>(params.count));
  std::iota(rows.begin(), rows.end(), 0);
  std::shuffle(rows.begin(), rows.end(), rng);
  out.outliers.assign(rows.begin(), rows.begin() + n_outliers);
  std::sort(out.outliers.begin(), out.outliers.end());
  for (int r : out.outliers) {
    Eigen::Vector3d direction;
    do {
      direction = drawVector<3>(noise, rng);
    } while (direction.norm() < 1e-6);
    const double length =
        MeasurementSimParams::kOutlierMin_m +
        unit(rng) * (MeasurementSimParams::kOutlierMax_m - MeasurementSimParams::kOutlierMin_m);
    out.measurements[static_cast<std::size_t>(r)].p_HF_m += length * direction.normalized();
  }
  return out;
}

const std::vector<std::string>& measurementColumns() {
  static const std::vector<std::string> kColumns = {"q1", "q2", "q3", "x", "y", "z"};
  return kColumns;
}

std::string measurementsCsv(const std::vector<LegMeasurement>& measurements) {
  std::string csv = "q1,q2,q3,x,y,z\n";
  for (const LegMeasurement& m : measurements) {
    for (int i = 0; i < 3; ++i) csv += io::exactNumber(m.q_rad(i)) + ",";
    for (int i = 0; i < 3; ++i) csv += io::exactNumber(m.p_HF_m(i)) + (i < 2 ? "," : "\n");
  }
  return csv;
}

std::vector<LegMeasurement> loadMeasurementsCsv(const std::string& path, std::vector<int>* lines) {
  const io::NumericCsv table = io::readNumericCsv(path, measurementColumns());
  if (lines != nullptr) *lines = table.lines;
  std::vector<LegMeasurement> out;
  out.reserve(table.rows.size());
  for (const std::vector<double>& row : table.rows) {
    LegMeasurement m;
    m.q_rad = Eigen::Vector3d(row[0], row[1], row[2]);
    m.p_HF_m = Eigen::Vector3d(row[3], row[4], row[5]);
    out.push_back(m);
  }
  return out;
}

}  // namespace quadtrack::tune
