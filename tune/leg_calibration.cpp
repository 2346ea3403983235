#include "quadtrack/tune/leg_calibration.hpp"

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/tune/foot_residual.hpp"

namespace quadtrack::tune {

ceres::CostFunction* FootResidual::Create(const Eigen::Vector3d& q_rad,
                                          const Eigen::Vector3d& p_HF_m) {
  return new ceres::AutoDiffCostFunction<FootResidual, 3, kLegParameterCount>(
      new FootResidual(q_rad, p_HF_m));
}

ceres::CostFunction* FootResidual::CreateNumeric(const Eigen::Vector3d& q_rad,
                                                 const Eigen::Vector3d& p_HF_m) {
  return new ceres::NumericDiffCostFunction<FootResidual, ceres::CENTRAL, 3, kLegParameterCount>(
      new FootResidual(q_rad, p_HF_m));
}

const char* lossName(RobustLoss loss) { return fields::nameOf(loss); }

RobustLoss lossFromName(const std::string& name) {
  if (const std::optional<RobustLoss> loss = fields::parseName<RobustLoss>(name)) return *loss;
  throw ParamError(fields::keyOf(&CalibrationOptions::loss),
                   "one of " + fields::joinNames<RobustLoss>(), "'" + name + "'");
}

const char* legParameterName(int index) {
  static const char* const kNames[kLegParameterCount] = {"a1",     "a2",     "a3",
                                                         "delta1", "delta2", "delta3"};
  return kNames[index];
}

void validate(const CalibrationOptions& options) { fields::validate(options, ""); }

namespace {

using Vector6d = Eigen::Matrix<double, kLegParameterCount, 1>;
using Free = std::array<bool, kLegParameterCount>;

// A null direction of the column-scaled Jacobian whose smallest singular value
// is below this fraction of the largest is a combination no measurement sees.
constexpr double kRankTolerance = 1e-6;
// Components of a null direction at least this large name the parameters involved.
constexpr double kParticipation = 0.1;
constexpr double kEqualReadings_rad = 1e-9;
constexpr int kFewInliers = 20;
constexpr double kManyOutliers = 0.25;  // share of the data
constexpr int kMaxOutlierRounds = 4;
constexpr double kPoorRelativeStd = 0.1;  // std(a_i) / a_i
constexpr double kPoorOffsetStd_rad = 0.05;


double residualLength(const LegMeasurement& m, const Vector6d& x) {
  Eigen::Vector3d r;
  FootResidual(m.q_rad, m.p_HF_m)(x.data(), r.data());
  return r.norm();
}

// The stacked 3n x 6 Jacobian d r / d x over `rows`, by dual numbers.
Eigen::MatrixXd stackedJacobian(const std::vector<LegMeasurement>& ms, const std::vector<int>& rows,
                                const Vector6d& x) {
  using Jet = ceres::Jet<double, kLegParameterCount>;
  Jet leg[kLegParameterCount];
  for (int i = 0; i < kLegParameterCount; ++i) leg[i] = Jet(x(i), i);
  Eigen::MatrixXd J(3 * static_cast<Eigen::Index>(rows.size()), kLegParameterCount);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const LegMeasurement& m = ms[static_cast<std::size_t>(rows[k])];
    Jet r[3];
    FootResidual(m.q_rad, m.p_HF_m)(leg, r);
    for (int i = 0; i < 3; ++i) J.row(3 * static_cast<Eigen::Index>(k) + i) = r[i].v.transpose();
  }
  return J;
}

struct Fixing {
  int parameter = 0;          // held at its starting value
  std::vector<int> involved;  // the combination that the data do not see
};

// Combinations of the free parameters that no measurement sees (null directions
// of the column-scaled Jacobian) and, for each, the free parameter contributing
// most, which is then held. Repeats until the free parameters are determined.
std::vector<Fixing> undeterminedParameters(const Eigen::MatrixXd& J, Free* free) {
  std::vector<Fixing> fixings;
  for (;;) {
    std::vector<int> cols;
    for (int i = 0; i < kLegParameterCount; ++i) {
      if ((*free)[static_cast<std::size_t>(i)]) cols.push_back(i);
    }
    if (cols.empty()) break;
    Eigen::MatrixXd scaled(J.rows(), static_cast<Eigen::Index>(cols.size()));
    std::optional<int> dead;  // a parameter that moves no foot position at all
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const double norm = J.col(cols[c]).norm();
      if (!(norm > 0.0)) dead = cols[c];
      scaled.col(static_cast<Eigen::Index>(c)) = J.col(cols[c]) / norm;
    }
    if (dead) {
      fixings.push_back({*dead, {*dead}});
      (*free)[static_cast<std::size_t>(*dead)] = false;
      continue;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinV);
    const Eigen::VectorXd& s = svd.singularValues();
    if (s(s.size() - 1) > kRankTolerance * s(0)) break;
    const Eigen::VectorXd v = svd.matrixV().col(s.size() - 1);
    Eigen::Index best = 0;
    v.cwiseAbs().maxCoeff(&best);
    Fixing f;
    f.parameter = cols[static_cast<std::size_t>(best)];
    for (Eigen::Index c = 0; c < v.size(); ++c) {
      if (std::abs(v(c)) >= kParticipation) f.involved.push_back(cols[static_cast<std::size_t>(c)]);
    }
    fixings.push_back(f);
    (*free)[static_cast<std::size_t>(f.parameter)] = false;
  }
  return fixings;
}

// "all readings of joint 3 are equal (q3 = -2.35619 rad)" for each such joint.
std::string readingsHint(const std::vector<LegMeasurement>& ms, const std::vector<int>& rows) {
  std::string hint;
  for (int j = 0; j < 3; ++j) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int r : rows) {
      lo = std::min(lo, ms[static_cast<std::size_t>(r)].q_rad(j));
      hi = std::max(hi, ms[static_cast<std::size_t>(r)].q_rad(j));
    }
    if (hi - lo <= kEqualReadings_rad) {
      hint += "; all readings of joint " + std::to_string(j + 1) + " are equal (q" +
              std::to_string(j + 1) + " = " + formatSignificant(lo) + " rad)";
    }
  }
  return hint;
}

std::string describeFixing(const Fixing& f, const Vector6d& start, const std::string& hint) {
  std::string names;
  for (std::size_t i = 0; i < f.involved.size(); ++i) {
    names += (i == 0 ? "" : (i + 1 == f.involved.size() ? " and " : ", "));
    names += legParameterName(f.involved[i]);
  }
  const bool length = f.parameter < 3;
  std::string what =
      f.involved.size() == 1
          ? names + " is not determined by these measurements (it moves no foot position)"
          : names +
                " cannot be told apart by these measurements (changing them "
                "together in one combination moves no foot position)";
  return what + ": " + legParameterName(f.parameter) + " held at its starting value " +
         formatSignificant(start(f.parameter)) + (length ? " m" : " rad") + ", no standard deviation" + hint;
}

std::unique_ptr<ceres::LossFunction> makeLoss(const CalibrationOptions& options) {
  switch (options.loss) {
    case RobustLoss::kHuber:
      return std::make_unique<ceres::HuberLoss>(options.loss_scale_m);
    case RobustLoss::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(options.loss_scale_m);
    case RobustLoss::kNone:
      return nullptr;
  }
  return nullptr;
}

std::unique_ptr<ceres::Problem> buildProblem(const std::vector<LegMeasurement>& ms,
                                             const std::vector<int>& rows, double* x,
                                             const Free& free, ceres::LossFunction* loss,
                                             Differentiation differentiation) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  auto problem = std::make_unique<ceres::Problem>(po);
  for (int r : rows) {
    const LegMeasurement& m = ms[static_cast<std::size_t>(r)];
    problem->AddResidualBlock(differentiation == Differentiation::kAutomatic
                                  ? FootResidual::Create(m.q_rad, m.p_HF_m)
                                  : FootResidual::CreateNumeric(m.q_rad, m.p_HF_m),
                              loss, x);
  }
  std::vector<int> fixed;
  for (int i = 0; i < kLegParameterCount; ++i) {
    if (!free[static_cast<std::size_t>(i)]) fixed.push_back(i);
  }
  if (static_cast<int>(fixed.size()) == kLegParameterCount) {
    problem->SetParameterBlockConstant(x);
  } else if (!fixed.empty()) {
    problem->SetManifold(x, new ceres::SubsetManifold(kLegParameterCount, fixed));
  }
  return problem;
}

ceres::Solver::Summary solve(ceres::Problem* problem, const CalibrationOptions& options) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem, &summary);
  return summary;
}

double median(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
}

// The given threshold, or kOutlierSigmas times the per-axis noise estimated
// robustly from the median residual length.
double outlierThreshold(const std::vector<double>& lengths, const CalibrationOptions& options) {
  if (options.outlier_threshold_m > 0.0) return options.outlier_threshold_m;
  return std::max(
      CalibrationOptions::kOutlierSigmas * median(lengths) / CalibrationOptions::kChi3Median,
      CalibrationOptions::kMinOutlierThreshold_m);
}

// Standard deviations and correlations of the free parameters from the
// least-squares problem's covariance, (J^T J)^-1 scaled by the residual variance.
bool fillCovariance(ceres::Problem* problem, const double* x, const Free& free, double variance,
                    CalibrationResult* result) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> cov;
  const std::vector<std::pair<const double*, const double*>> blocks = {{x, x}};
  if (!covariance.Compute(blocks, problem) || !covariance.GetCovarianceBlock(x, x, cov.data()))
    return false;
  cov *= variance;
  for (int i = 0; i < kLegParameterCount; ++i) {
    if (!free[static_cast<std::size_t>(i)]) continue;
    result->std_dev(i) = std::sqrt(cov(i, i));
    for (int j = 0; j < kLegParameterCount; ++j) {
      if (free[static_cast<std::size_t>(j)])
        result->correlation(i, j) = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
    }
  }
  return true;
}

// Warnings about what the numbers cannot show: poorly determined parameters,
// few inliers, many outliers, no convergence, a mirrored leg.
void addQualityWarnings(const Vector6d& x, CalibrationResult* r) {
  for (int i = 0; i < kLegParameterCount; ++i) {
    const double sd = r->std_dev(i);
    if (std::isnan(sd)) continue;
    const bool length = i < 3;
    if ((length && sd > kPoorRelativeStd * std::abs(x(i))) ||
        (!length && sd > kPoorOffsetStd_rad)) {
      r->warnings.push_back(std::string(legParameterName(i)) +
                            " is poorly determined by these measurements (std " + formatSignificant(sd) +
                            (length ? " m" : " rad") + "): vary the joints over a wider range");
    }
  }
  if (r->inliers() < kFewInliers) {
    r->warnings.push_back("only " + std::to_string(r->inliers()) +
                          " inlier measurements: too few for reliable standard deviations "
                          "and outlier flags");
  }
  if (static_cast<double>(r->outliers.size()) > kManyOutliers * r->measurements) {
    r->warnings.push_back(std::to_string(r->outliers.size()) + " of " +
                          std::to_string(r->measurements) +
                          " measurements are outliers: check the data and --init");
  }
  if (!r->converged) {
    r->warnings.push_back("Ceres did not converge (" + r->termination +
                          "): the fit may be inaccurate");
  }
  for (int i = 0; i < 3; ++i) {
    if (!(x(i) > 0.0)) {
      r->usable = false;
      r->warnings.push_back(std::string("the fitted ") + legParameterName(i) + " = " + formatSignificant(x(i)) +
                            " m is not a link length (the fit reached a mirrored leg): "
                            "start from a closer --init");
    }
  }
}

}  // namespace

CalibrationResult calibrateLeg(const std::vector<LegMeasurement>& ms, const LegParams& init,
                               const CalibrationOptions& options) {
  validate(init);
  validate(options);
  const int n = static_cast<int>(ms.size());
  if (n < kLegParameterCount) {
    throw ParamError("measurements",
                     "at least 6 rows (no fewer than the fitted parameters a1..a3, delta1..delta3)",
                     std::to_string(n) + (n == 1 ? " row" : " rows"));
  }
  for (int i = 0; i < n; ++i) {
    const LegMeasurement& m = ms[static_cast<std::size_t>(i)];
    if (!m.q_rad.allFinite() || !m.p_HF_m.allFinite())
      throw ParamError("measurements[" + std::to_string(i) + "]", "finite readings and positions",
                       "NaN or inf");
  }

  CalibrationResult result;
  result.measurements = n;
  Vector6d x;
  x << init.a_m, init.theta_offset_rad;
  const Vector6d start = x;
  Free free;
  free.fill(true);
  std::vector<int> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), 0);

  const auto holdUndetermined = [&](const std::vector<int>& rows) {
    for (const Fixing& f : undeterminedParameters(stackedJacobian(ms, rows, x), &free)) {
      x(f.parameter) = start(f.parameter);
      result.warnings.push_back(describeFixing(f, start, readingsHint(ms, rows)));
    }
  };
  bool converged = true;
  const auto record = [&](const ceres::Solver::Summary& summary) {
    result.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    converged = converged && summary.termination_type == ceres::CONVERGENCE;
    result.usable = summary.IsSolutionUsable();
    result.termination = ceres::TerminationTypeToString(summary.termination_type);
  };

  // Pass 1: every measurement, robust loss (gross errors have bounded pull).
  holdUndetermined(all);
  {
    const std::unique_ptr<ceres::LossFunction> loss = makeLoss(options);
    const auto problem = buildProblem(ms, all, x.data(), free, loss.get(), options.differentiation);
    record(solve(problem.get(), options));
  }

  // Flag outliers at the current fit, refit the inliers by plain least squares,
  // and repeat until the flagged set no longer changes.
  std::unique_ptr<ceres::Problem> problem;
  std::vector<int> outliers, inliers;
  std::vector<double> lengths(static_cast<std::size_t>(n));
  for (int round = 0;; ++round) {
    for (int i = 0; i < n; ++i)
      lengths[static_cast<std::size_t>(i)] = residualLength(ms[static_cast<std::size_t>(i)], x);
    const double threshold = outlierThreshold(lengths, options);
    std::vector<int> flagged, kept;
    for (int i = 0; i < n; ++i)
      (lengths[static_cast<std::size_t>(i)] > threshold ? flagged : kept).push_back(i);
    if (problem && flagged == outliers) break;
    if (round == kMaxOutlierRounds) {
      result.warnings.push_back("the set of outliers did not settle after " +
                                std::to_string(kMaxOutlierRounds) +
                                " refits; the last refit's set is reported");
      break;
    }
    if (static_cast<int>(kept.size()) < kLegParameterCount) {
      throw ParamError("measurements", "a majority of measurements consistent with one leg",
                       "only " + std::to_string(kept.size()) + " of " + std::to_string(n) +
                           " within " + formatSignificant(threshold) +
                           " m of the fit (check --init and that the file is in m and rad)");
    }
    outliers = std::move(flagged);
    inliers = std::move(kept);
    result.outlier_threshold_m = threshold;
    holdUndetermined(inliers);
    problem = buildProblem(ms, inliers, x.data(), free, nullptr, options.differentiation);
    record(solve(problem.get(), options));
  }
  result.converged = converged;
  result.outliers = outliers;

  // Residual statistics of the inliers.
  double ssr = 0.0;
  for (int i : inliers) {
    const double l = residualLength(ms[static_cast<std::size_t>(i)], x);
    ssr += l * l;
  }
  int n_free = 0;
  for (bool f : free) n_free += f ? 1 : 0;
  const int dof = 3 * static_cast<int>(inliers.size()) - n_free;  // > 0: at least 6 inliers
  result.rms_m = std::sqrt(ssr / static_cast<double>(inliers.size()));
  result.noise_sigma_m = std::sqrt(ssr / dof);

  result.std_dev.setConstant(std::numeric_limits<double>::quiet_NaN());
  result.correlation.setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < kLegParameterCount; ++i)
    result.determined[static_cast<std::size_t>(i)] = free[static_cast<std::size_t>(i)];
  if (n_free > 0 && !fillCovariance(problem.get(), x.data(), free, ssr / dof, &result)) {
    result.warnings.push_back(
        "the covariance could not be computed (the fit is nearly singular): no standard "
        "deviations; vary every joint over a wider range");
  }
  addQualityWarnings(x, &result);

  for (int i = 3; i < kLegParameterCount; ++i) x(i) = std::remainder(x(i), 2.0 * M_PI);
  result.estimate = x;
  result.leg = init;
  result.leg.a_m = x.head<3>();
  result.leg.theta_offset_rad = x.tail<3>();
  return result;
}

}  // namespace quadtrack::tune
