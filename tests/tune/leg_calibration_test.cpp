#include "quadtrack/tune/leg_calibration.hpp"

#include <ceres/cost_function.h>
#include <doctest/doctest.h>

#include <Eigen/LU>
#include <algorithm>
#include <memory>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/tune/foot_residual.hpp"
#include "quadtrack/tune/measurements.hpp"
#include "support/finite_diff.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// A leg that is not its drawing: every length and offset off the paper's.
LegParams trueLeg() {
  LegParams leg = paper::leg();
  leg.a_m = Eigen::Vector3d(0.0213, 0.0587, 0.1024);
  leg.theta_offset_rad = Eigen::Vector3d(0.03, -0.05, 0.02);
  return leg;
}

Vector6d parameters(const LegParams& leg) {
  return (Vector6d() << leg.a_m, leg.theta_offset_rad).finished();
}

SimulatedMeasurements simulatedData(std::uint64_t seed) {
  MeasurementSimParams sim;
  sim.count = 300;
  sim.noise_m = 3e-4;
  sim.outlier_fraction = 0.05;
  sim.seed = seed;
  return simulateMeasurements(trueLeg(), sim);
}

// docs/CONTRIBUTING.md, "Tests" (tune_tests): within 0.1 mm and 2 mrad.
constexpr double kLengthTolerance_m = 1e-4;
constexpr double kOffsetTolerance_rad = 2e-3;

}  // namespace

TEST_CASE(
    "calibration recovers a known leg within 0.1 mm and 2 mrad from 300 samples at 0.3 mm noise "
    "with 5 % outliers") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const SimulatedMeasurements data = simulatedData(seed);
    const CalibrationResult r = calibrateLeg(data.measurements, paper::leg());
    CHECK(r.usable);
    CHECK(r.converged);
    CHECK(r.warnings.empty());
    const Vector6d error = r.estimate - parameters(trueLeg());
    CHECK(error.head<3>().cwiseAbs().maxCoeff() < kLengthTolerance_m);
    CHECK(error.tail<3>().cwiseAbs().maxCoeff() < kOffsetTolerance_rad);
    CHECK(r.leg.a_m.isApprox(r.estimate.head<3>()));
    CHECK(r.leg.home_rad == paper::leg().home_rad);  // the rest of the starting leg is kept
    CHECK(r.noise_sigma_m == doctest::Approx(3e-4).epsilon(0.15));
  }
}

TEST_CASE("the measurements flagged as outliers are exactly those given gross errors") {
  const SimulatedMeasurements data = simulatedData(11);
  const CalibrationResult r = calibrateLeg(data.measurements, paper::leg());
  CHECK(r.outliers == data.outliers);
  CHECK(r.inliers() == 300 - 15);
  CHECK(r.outlier_threshold_m < MeasurementSimParams::kOutlierMin_m);
}

TEST_CASE(
    "reported standard deviations and correlations agree with the errors over repeated seeds") {
  // Over seeds, e^T C^-1 e is chi-square with 6 dof (mean 6) when the covariance
  // C is right, and each (e_i / std_i)^2 has mean 1.
  constexpr int kSeeds = 40;
  double mahalanobis = 0.0;
  Vector6d z2 = Vector6d::Zero();
  for (int seed = 100; seed < 100 + kSeeds; ++seed) {
    const CalibrationResult r =
        calibrateLeg(simulatedData(static_cast<std::uint64_t>(seed)).measurements, paper::leg());
    const Vector6d e = r.estimate - parameters(trueLeg());
    const Eigen::Matrix<double, 6, 6> C =
        r.std_dev.asDiagonal() * r.correlation * r.std_dev.asDiagonal();
    mahalanobis += e.dot(C.inverse() * e) / kSeeds;
    z2 += e.cwiseQuotient(r.std_dev).cwiseAbs2() / kSeeds;
  }
  // Mean of 40 chi2(6) draws: 6 +- 0.55 (one sigma); chi2(40)/40: 1 +- 0.22.
  CHECK(mahalanobis > 6.0 - 4 * 0.55);
  CHECK(mahalanobis < 6.0 + 4 * 0.55);
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    CHECK(z2(i) > 1.0 - 3 * 0.22);
    CHECK(z2(i) < 1.0 + 4 * 0.22);
  }
}

TEST_CASE(
    "residual derivatives from Create() and CreateNumeric() match central differences of the "
    "functor") {
  const LegParams leg = trueLeg();
  const Eigen::Vector3d q(0.3, 0.6, -1.9);
  const Eigen::Vector3d p_measured =
      footPositionDh<double>(leg.a_m, q) + Eigen::Vector3d(1e-3, -2e-3, 5e-4);
  const Vector6d x = (Vector6d() << 0.02, 0.06, 0.1, 0.01, -0.02, 0.03).finished();
  const FootResidual functor(q, p_measured);
  const auto residual = [&](const Vector6d& v) {
    Eigen::Vector3d r;
    functor(v.data(), r.data());
    return r;
  };
  const Eigen::Matrix<double, 3, 6> fd = test::centralJacobian<3, 6>(residual, x);
  constexpr double kTolerance = 1e-8;  // central differences at step sqrt(eps) on O(0.1) values
  for (auto create : {&FootResidual::Create, &FootResidual::CreateNumeric}) {
    const std::unique_ptr<ceres::CostFunction> cost(create(q, p_measured));
    REQUIRE(cost->num_residuals() == 3);
    Eigen::Vector3d r;
    Eigen::Matrix<double, 3, 6, Eigen::RowMajor> J;
    const double* params[] = {x.data()};
    double* jacobians[] = {J.data()};
    REQUIRE(cost->Evaluate(params, r.data(), jacobians));
    CHECK((r - residual(x)).norm() < 1e-15);
    CHECK((J - fd).cwiseAbs().maxCoeff() < kTolerance);
  }
  // Residual = measured - FK: d r / d a = -d p / d a, e.g. d r_z / d a3 = sin(theta2 + theta3).
  CHECK(fd(2, 2) == doctest::Approx(std::sin(q(1) + x(4) + q(2) + x(5))).epsilon(1e-7));
}

TEST_CASE("noise-free data give the true leg to round-off and no outliers") {
  MeasurementSimParams sim;
  sim.count = 50;
  sim.noise_m = 0.0;
  const CalibrationResult r =
      calibrateLeg(simulateMeasurements(trueLeg(), sim).measurements, paper::leg());
  CHECK(r.outliers.empty());
  CHECK((r.estimate - parameters(trueLeg())).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(r.rms_m < 1e-9);
}

TEST_CASE(
    "a joint whose readings are all equal: the combination it hides is warned about, held at the "
    "start, and has no std") {
  SimulatedMeasurements data = simulatedData(5);
  for (LegMeasurement& m : data.measurements) {
    m.q_rad(2) = -1.0;  // joint 3 never moves
    m.p_HF_m = footPositionDh<double>(trueLeg().a_m, m.q_rad + trueLeg().theta_offset_rad);
  }
  const CalibrationResult r = calibrateLeg(data.measurements, paper::leg());
  int held = 0;
  for (int i = 0; i < 6; ++i) {
    if (r.determined[static_cast<std::size_t>(i)]) {
      CHECK(std::isfinite(r.std_dev(i)));
    } else {
      ++held;
      CHECK(std::isnan(r.std_dev(i)));
      CHECK(r.estimate(i) == parameters(paper::leg())(i));
    }
  }
  // With theta3 fixed, the planar pair a2, a3, delta2, delta3 shows two numbers (the
  // complex a2 + a3 e^{i theta3} up to the phase delta2): two are undetermined.
  CHECK(held == 2);
  REQUIRE(r.warnings.size() >= 2);
  CHECK(r.warnings[0].find("all readings of joint 3 are equal") != std::string::npos);
  CHECK(r.warnings[0].find("held at its starting value") != std::string::npos);
  // What the data do determine is still right: a1 and delta1.
  CHECK(std::abs(r.estimate(0) - trueLeg().a_m(0)) < 1e-9);
  CHECK(std::abs(r.estimate(3) - trueLeg().theta_offset_rad(0)) < 1e-9);
}

TEST_CASE("with joint 2 fixed one parameter is undetermined, with joint 1 fixed none") {
  // Joint 2 fixed: the foot circles about a2 e^{i theta2} in the leg plane, whose
  // two coordinates cannot give a1, a2 and delta2. Joint 1 fixed: its offset still
  // shows in the bearing atan2(y, x) of every foot position.
  for (int joint : {0, 1}) {
    SimulatedMeasurements data = simulatedData(6);
    for (LegMeasurement& m : data.measurements) {
      m.q_rad(joint) = 0.4;
      m.p_HF_m = footPositionDh<double>(trueLeg().a_m, m.q_rad + trueLeg().theta_offset_rad);
    }
    const CalibrationResult r = calibrateLeg(data.measurements, paper::leg());
    const int held = static_cast<int>(std::count(r.determined.begin(), r.determined.end(), false));
    CAPTURE(joint);
    CHECK(held == joint);
    if (joint == 0) CHECK((r.estimate - parameters(trueLeg())).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("too few or non-finite measurements are errors naming the measurements") {
  const SimulatedMeasurements data = simulatedData(1);
  std::vector<LegMeasurement> five(data.measurements.begin(), data.measurements.begin() + 5);
  CHECK_THROWS_WITH_AS(calibrateLeg(five, paper::leg()),
                       doctest::Contains("key 'measurements': expected at least 6 rows"),
                       ParamError);
  std::vector<LegMeasurement> bad(data.measurements.begin(), data.measurements.begin() + 10);
  bad[4].p_HF_m.x() = std::nan("");
  CHECK_THROWS_WITH_AS(calibrateLeg(bad, paper::leg()), doctest::Contains("measurements[4]"),
                       ParamError);
  CalibrationOptions options;
  options.loss_scale_m = -1.0;
  CHECK_THROWS_WITH_AS(calibrateLeg(data.measurements, paper::leg(), options),
                       doctest::Contains("key 'loss_scale'"), ParamError);
  CHECK_THROWS_AS(lossFromName("l1"), ParamError);
}

TEST_CASE("every robust loss and numeric differentiation reach the same fit") {
  const SimulatedMeasurements data = simulatedData(21);
  const CalibrationResult reference = calibrateLeg(data.measurements, paper::leg());
  for (RobustLoss loss : {RobustLoss::kCauchy, RobustLoss::kNone}) {
    CalibrationOptions options;
    options.loss = loss;
    const CalibrationResult r = calibrateLeg(data.measurements, paper::leg(), options);
    CAPTURE(std::string(lossName(loss)));
    CHECK(r.outliers == reference.outliers);
    // The same least-squares pass on the same inliers, to Ceres' tolerances
    // (far below the standard deviations, about 2e-5).
    CHECK((r.estimate - reference.estimate).cwiseAbs().maxCoeff() < 1e-7);
  }
  CalibrationOptions numeric;
  numeric.differentiation = Differentiation::kNumeric;
  const CalibrationResult r = calibrateLeg(data.measurements, paper::leg(), numeric);
  CHECK(r.outliers == reference.outliers);
  CHECK((r.estimate - reference.estimate).cwiseAbs().maxCoeff() < 1e-7);
}
