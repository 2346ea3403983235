#pragma once
// Calibration data: simulated from a known leg (`simulate measurements`) and
// the CSV file both that command and `calibrate leg` use: q1,q2,q3,x,y,z
// (joint readings [rad], measured foot position in the hip frame [m]).

#include <cstdint>
#include <string>
#include <vector>

#include "quadtrack/leg/leg.hpp"
#include "quadtrack/tune/leg_calibration.hpp"

namespace quadtrack::tune {

struct MeasurementSimParams {
  int count = 300;                // rows
  double noise_m = 3e-4;          // per-axis Gaussian noise of the measured position [m]
  double outlier_fraction = 0.0;  // share of rows given a gross error, [0, 1)
  std::uint64_t seed = 1;

  /// Gross errors (a swapped marker, a stale frame) displace the measured
  /// position in a uniformly random direction by a length uniform in this range [m].
  static constexpr double kOutlierMin_m = 0.01;
  static constexpr double kOutlierMax_m = 0.05;

  /// The settings of `simulate measurements` (its flags).
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = MeasurementSimParams;
    a(field("count", &P::count).in(1, 1e7).expect("an integer in [1, 1e7]").flag("--count")
          .doc("number of measurements"));
    a(field("noise", &P::noise_m).unit("m").nonNegative().optional().flag("--noise")
          .doc("per-axis Gaussian noise of the positions"));
    a(field("outliers", &P::outlier_fraction).interval(0.0, 1.0, false, true).noun("a fraction")
          .optional().flag("--outliers").doc("share of rows given a gross error (1 to 5 cm)"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("random seed"));
  }
};

/// Throws ParamError keyed by the field ("count", "noise", "outliers").
void validate(const MeasurementSimParams& params);

struct SimulatedMeasurements {
  std::vector<LegMeasurement> measurements;
  std::vector<int> outliers;  // rows given a gross error, ascending
};

/// Joint readings uniform within the leg's limits; positions from eq. (9) at
/// reading + theta_offset, plus noise; round(fraction * count) rows, chosen at
/// random, get a gross error. The same seed gives the same data.
SimulatedMeasurements simulateMeasurements(const LegParams& leg,
                                           const MeasurementSimParams& params);

/// The CSV columns, in order.
const std::vector<std::string>& measurementColumns();
/// The CSV text (header and one row per measurement, numbers read back exactly).
std::string measurementsCsv(const std::vector<LegMeasurement>& measurements);
/// Reads such a file strictly (io::readNumericCsv); `lines` (if given) gets
/// each measurement's 1-based file line. Throws io::InputError.
std::vector<LegMeasurement> loadMeasurementsCsv(const std::string& path,
                                                std::vector<int>* lines = nullptr);

}  // namespace quadtrack::tune
