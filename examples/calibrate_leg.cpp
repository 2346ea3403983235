// Calibrate a leg from measured foot positions with quadtrack::tune (Ceres):
// here the measurements are simulated from a leg that is off its drawing.
#include <cstdio>
#include <quadtrack/tune/leg_calibration.hpp>
#include <quadtrack/tune/measurements.hpp>

int main() {
  quadtrack::LegParams real_leg;  // the paper's drawing, then what was built
  real_leg.a_m = Eigen::Vector3d(0.0213, 0.0587, 0.1024);
  real_leg.theta_offset_rad = Eigen::Vector3d(0.03, -0.05, 0.02);
  quadtrack::tune::MeasurementSimParams rig;  // 300 samples, 0.3 mm noise
  rig.outlier_fraction = 0.05;                // a swapped marker now and then
  const auto data = quadtrack::tune::simulateMeasurements(real_leg, rig);

  const quadtrack::tune::CalibrationResult fit =
      quadtrack::tune::calibrateLeg(data.measurements, quadtrack::LegParams{});
  for (int i = 0; i < quadtrack::tune::kLegParameterCount; ++i)
    std::printf("%-6s %+.6f +- %.6f\n", quadtrack::tune::legParameterName(i), fit.estimate(i),
                fit.std_dev(i));
  std::printf("%zu outliers, RMS residual %.3f mm\n", fit.outliers.size(), fit.rms_m * 1e3);
  return fit.usable ? 0 : 1;
}
