#pragma once
// Leg calibration (docs/commands/tune.md): fit the link lengths a1..a3 and the
// joint zero offsets delta1..delta3 of eq. (9) to measured foot positions with
// Ceres: a robust first pass, outliers flagged from a robust noise estimate, a
// least-squares pass on the inliers, and the covariance of that pass.
// Parameters the data cannot determine are held at their starting values and
// reported, instead of printing a meaningless number.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "quadtrack/leg/leg.hpp"
#include "quadtrack/common/fields.hpp"
#include "quadtrack/tune/foot_residual.hpp"

namespace quadtrack::tune {

/// One row of a calibration data set: joint readings and where the foot was
/// measured (motion capture, ceiling camera), in the hip frame H.
struct LegMeasurement {
  Eigen::Vector3d q_rad = Eigen::Vector3d::Zero();   // joint readings
  Eigen::Vector3d p_HF_m = Eigen::Vector3d::Zero();  // measured foot position [m]
};

enum class RobustLoss { kHuber, kCauchy, kNone };
inline constexpr std::array<fields::EnumName<RobustLoss>, 3> kRobustLossNames{{
    {RobustLoss::kHuber, "huber"}, {RobustLoss::kCauchy, "cauchy"}, {RobustLoss::kNone, "none"}}};
constexpr const auto& enumNames(RobustLoss) { return kRobustLossNames; }
/// Its name in kRobustLossNames.
const char* lossName(RobustLoss loss);
/// Throws ParamError("loss", ...) for an unknown name.
RobustLoss lossFromName(const std::string& name);

enum class Differentiation { kAutomatic, kNumeric };
inline constexpr std::array<fields::EnumName<Differentiation>, 2> kDifferentiationNames{{
    {Differentiation::kAutomatic, "automatic"}, {Differentiation::kNumeric, "numeric"}}};
constexpr const auto& enumNames(Differentiation) { return kDifferentiationNames; }

struct CalibrationOptions {
  RobustLoss loss = RobustLoss::kHuber;  // of the first pass
  /// Residual length where the robust loss departs from least squares [m]:
  /// larger than the noise, smaller than a gross error (a swapped marker).
  double loss_scale_m = 0.01;
  /// Measurements whose residual is longer than this are outliers [m]; 0 =
  /// automatic: kOutlierSigmas times the robust per-axis noise estimate
  /// (median residual length / kChi3Median), at least kMinOutlierThreshold_m.
  double outlier_threshold_m = 0.0;
  Differentiation differentiation = Differentiation::kAutomatic;
  int max_iterations = 100;  // per Ceres pass

  /// sqrt of the chi-square (3 dof) quantile at 1 - 1e-5: an inlier with
  /// Gaussian noise is flagged with probability 1e-5.
  static constexpr double kOutlierSigmas = 5.0894;
  /// Median of the chi distribution with 3 dof: median |r| = kChi3Median sigma.
  static constexpr double kChi3Median = 1.5382;
  /// No rig resolves below a micrometre; keeps noise-free data from flagging round-off.
  static constexpr double kMinOutlierThreshold_m = 1e-6;

  /// The settings of `calibrate leg` (its flags).
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = CalibrationOptions;
    a(field("loss", &P::loss).optional().flag("--loss").doc("robust loss of the first pass"));
    a(field("loss_scale", &P::loss_scale_m).unit("m").positive().optional().flag("--loss-scale")
          .doc("residual length where the robust loss departs from least squares"));
    a(field("outlier_threshold", &P::outlier_threshold_m).unit("m").nonNegative().optional()
          .flag("--outlier-threshold")
          .doc("residual length above which a measurement is an outlier; 0: automatic"));
    a(field("differentiation", &P::differentiation).optional()
          .doc("Ceres' derivatives of the residual: automatic or numeric"));
    a(field("max_iterations", &P::max_iterations).in(1, 1e9).expect("at least 1").optional()
          .doc("Ceres iterations per pass"));
  }
};

/// Throws ParamError keyed by the field ("loss_scale", "outlier_threshold",
/// "max_iterations") for values out of range.
void validate(const CalibrationOptions& options);

struct CalibrationResult {
  /// The starting leg with a and theta_offset replaced by the fit.
  LegParams leg;
  /// [a1, a2, a3, delta1, delta2, delta3] (m, rad); offsets wrapped to (-pi, pi].
  Eigen::Matrix<double, 6, 1> estimate = Eigen::Matrix<double, 6, 1>::Zero();
  /// False for a parameter the data cannot determine (held at its starting value).
  std::array<bool, 6> determined{};
  /// Standard deviations (covariance of the least-squares pass scaled by the
  /// residual variance); NaN where not determined.
  Eigen::Matrix<double, 6, 1> std_dev = Eigen::Matrix<double, 6, 1>::Zero();
  /// Correlation coefficients; NaN in rows and columns of undetermined parameters.
  Eigen::Matrix<double, 6, 6> correlation = Eigen::Matrix<double, 6, 6>::Zero();
  double rms_m = 0.0;                // RMS of the inliers' residual lengths |p_measured - FK|
  double noise_sigma_m = 0.0;        // per-axis noise estimated from the inliers' residuals
  double outlier_threshold_m = 0.0;  // the threshold used
  std::vector<int> outliers;         // indices into the measurements, ascending
  std::vector<std::string> warnings;
  int measurements = 0;
  int iterations = 0;       // Ceres iterations over all passes
  bool converged = false;   // every pass ended in Ceres' CONVERGENCE
  bool usable = false;      // Ceres' IsSolutionUsable() for the last pass
  std::string termination;  // Ceres' message for the last pass

  int inliers() const { return measurements - static_cast<int>(outliers.size()); }
};

/// Names of the fitted parameters as docs/commands/tune.md prints them: "a1", ..., "delta3".
const char* legParameterName(int index);

/// Fits a and theta_offset starting from `init` (whose limits and home are kept).
/// Throws ParamError for an invalid init or options, and ("measurements") for
/// fewer measurements than fitted parameters or non-finite values.
CalibrationResult calibrateLeg(const std::vector<LegMeasurement>& measurements,
                               const LegParams& init, const CalibrationOptions& options = {});

}  // namespace quadtrack::tune
