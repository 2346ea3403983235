#include "quadtrack/vision/homography.hpp"

#include <ceres/ceres.h>
#include <ceres/jet.h>

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "quadtrack/common/param_error.hpp"
#include "src/vision/homography_cost.hpp"

namespace quadtrack::vision {

Eigen::Matrix3d Normalization::matrix() const {
  Eigen::Matrix3d T;
  T << 1.0 / scale, 0.0, -origin.x() / scale, 0.0, 1.0 / scale, -origin.y() / scale, 0.0, 0.0, 1.0;
  return T;
}

Eigen::Matrix3d Normalization::inverseMatrix() const {
  Eigen::Matrix3d T;
  T << scale, 0.0, origin.x(), 0.0, scale, origin.y(), 0.0, 0.0, 1.0;
  return T;
}

namespace {

constexpr int kHomographyParameters = 8;  // H_n with H_n(2, 2) = 1
constexpr int kRadialParameters = 2;      // k1, k2
constexpr double kCollinearRelative = 1e-9;
constexpr double kRankRelative = 1e-6;  // smallest relative singular value but one

Normalization normalizationOf(const std::vector<Eigen::Vector2d>& points) {
  Normalization n;
  for (const Eigen::Vector2d& p : points) n.origin += p;
  n.origin /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const Eigen::Vector2d& p : points) mean_distance += (p - n.origin).norm();
  mean_distance /= static_cast<double>(points.size());
  n.scale = mean_distance > 0.0 ? mean_distance / std::sqrt(2.0) : 1.0;
  return n;
}

std::vector<Eigen::Vector2d> pixelsOf(const std::vector<PointCorrespondence>& points) {
  std::vector<Eigen::Vector2d> v;
  v.reserve(points.size());
  for (const PointCorrespondence& p : points) v.push_back(p.pixel);
  return v;
}

std::vector<Eigen::Vector2d> floorsOf(const std::vector<PointCorrespondence>& points) {
  std::vector<Eigen::Vector2d> v;
  v.reserve(points.size());
  for (const PointCorrespondence& p : points) v.push_back(p.p_W);
  return v;
}

bool collinear(const std::vector<Eigen::Vector2d>& points) {
  const Normalization n = normalizationOf(points);
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d q = n.apply(p);
    scatter += q * q.transpose();
  }
  const Eigen::Vector2d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues();
  return !(eig(1) > 0.0) || eig(0) <= kCollinearRelative * eig(1);
}

using Matrix9d = Eigen::Matrix<double, 9, 9>;

// The DLT system A h = 0 in normalised coordinates as its normal matrix AᵀA:
// the eigenvector of the smallest eigenvalue is H_n row-major, and the
// eigenvalues are A's squared singular values (which tell a degenerate set).
// Hartley's normalisation keeps AᵀA well conditioned for this.
Eigen::SelfAdjointEigenSolver<Matrix9d> dltSystem(const std::vector<Eigen::Vector2d>& floor_n,
                                                  const std::vector<Eigen::Vector2d>& pixel_n) {
  Matrix9d AtA = Matrix9d::Zero();
  for (std::size_t i = 0; i < floor_n.size(); ++i) {
    const double x = floor_n[i].x(), y = floor_n[i].y();
    const double u = pixel_n[i].x(), v = pixel_n[i].y();
    Eigen::Matrix<double, 9, 1> a, b;
    a << -x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u;
    b << 0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v;
    AtA.noalias() += a * a.transpose() + b * b.transpose();
  }
  return Eigen::SelfAdjointEigenSolver<Matrix9d>(AtA);
}

std::vector<Eigen::Vector2d> applied(const Normalization& n,
                                     const std::vector<Eigen::Vector2d>& v) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(v.size());
  for (const Eigen::Vector2d& p : v) out.push_back(n.apply(p));
  return out;
}

// H_n (H_n(2, 2) = 1) from the DLT of normalised points.
Eigen::Matrix3d linearNormalized(const std::vector<Eigen::Vector2d>& floor_n,
                                 const std::vector<Eigen::Vector2d>& pixel_n) {
  const Eigen::Matrix<double, 9, 1> h = dltSystem(floor_n, pixel_n).eigenvectors().col(0);
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  if (std::abs(H(2, 2)) < 1e-12 * H.norm()) {
    throw ParamError("points", "correspondences whose centroid is seen by the camera",
                     "a homography that maps their centroid to infinity");
  }
  return H / H(2, 2);
}

template <typename T>
Eigen::Matrix<T, 3, 3> normalizedMatrix(const T* h) {
  Eigen::Matrix<T, 3, 3> H;
  H << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], T(1.0);
  return H;
}

// H_image_floor from the normalised parameters, scaled to |H(2, 2)| = 1. The
// sign is kept: H_n gives the points' centroid w = 1, so the calibration
// points stay in front of the camera (w > 0).
template <typename T>
Eigen::Matrix<T, 3, 3> denormalized(const T* h, const Normalization& image,
                                    const Normalization& floor) {
  using std::abs;
  const Eigen::Matrix<T, 3, 3> H =
      image.inverseMatrix().cast<T>() * normalizedMatrix(h) * floor.matrix().cast<T>();
  return H / abs(H(2, 2));
}

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

ceres::Solver::Options solverOptions(const HomographyFitParams& params) {
  // Tight tolerances: the fit must reach the least-squares optimum that
  // cv::findHomography's Levenberg-Marquardt approaches.
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = params.max_iterations;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1;
  return options;
}

}  // namespace

void checkCorrespondences(const std::vector<PointCorrespondence>& points) {
  if (points.size() < 4) {
    throw ParamError("points", "at least 4 correspondences", std::to_string(points.size()));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].pixel.allFinite() || !points[i].p_W.allFinite()) {
      throw ParamError("points[" + std::to_string(i) + "]", "finite numbers", "NaN or inf");
    }
  }
  if (collinear(floorsOf(points))) {
    throw ParamError("points", "floor points (x, y) that are not all on one line",
                     std::to_string(points.size()) + " collinear floor points");
  }
  if (collinear(pixelsOf(points))) {
    throw ParamError("points", "pixels (u, v) that are not all on one line",
                     std::to_string(points.size()) + " collinear pixels");
  }
  const Normalization fn = normalizationOf(floorsOf(points));
  const Normalization pn = normalizationOf(pixelsOf(points));
  const Eigen::Matrix<double, 9, 1> eig =
      dltSystem(applied(fn, floorsOf(points)), applied(pn, pixelsOf(points))).eigenvalues();
  // A unique homography needs a one-dimensional null space: A of rank 8, so
  // its second smallest singular value well above zero.
  if (!(eig(1) > kRankRelative * kRankRelative * eig(8))) {
    throw ParamError("points",
                     "correspondences that fix a single homography (no 3 of 4 points on a line)",
                     "a degenerate set of " + std::to_string(points.size()) + " points");
  }
}

Eigen::Matrix3d linearHomography(const std::vector<PointCorrespondence>& points) {
  checkCorrespondences(points);
  const Normalization fn = normalizationOf(floorsOf(points));
  const Normalization pn = normalizationOf(pixelsOf(points));
  const Eigen::Matrix3d Hn =
      linearNormalized(applied(fn, floorsOf(points)), applied(pn, pixelsOf(points)));
  const Eigen::Matrix3d H = pn.inverseMatrix() * Hn * fn.matrix();
  return H / std::abs(H(2, 2));
}

std::vector<double> reprojectionErrors(const CameraModel& camera,
                                       const std::vector<PointCorrespondence>& points) {
  std::vector<double> e;
  e.reserve(points.size());
  for (const PointCorrespondence& p : points) {
    const auto predicted = floorToPixel(camera, p.p_W);
    e.push_back(predicted ? (*predicted - p.pixel).norm() : INFINITY);
  }
  return e;
}

namespace {

// The single-view lens model: k1, k2 about the image centre, f = half the diagonal.
LensDistortion radialLens(int width_px, int height_px) {
  LensDistortion lens;
  const double f = 0.5 * std::hypot(width_px, height_px);
  lens.K << f, 0.0, 0.5 * (width_px - 1), 0.0, f, 0.5 * (height_px - 1), 0.0, 0.0, 1.0;
  return lens;
}

// One fit's Ceres problem: H_n's parameters (and the lens terms), a residual
// block per point, and the loss they share (Huber, then none).
class FitProblem {
 public:
  FitProblem(const FloorCalibrationData& data, const HomographyFitParams& params)
      : data_(data),
        params_(params),
        loss_(new ceres::HuberLoss(params.loss_scale_px), ceres::TAKE_OWNERSHIP),
        problem_(problemOptions()) {
    const std::vector<PointCorrespondence>& points = data.points;
    lens_ = data.fixed_lens;
    if (params.fit_radial_distortion) lens_ = radialLens(data.width_px, data.height_px);
    if (lens_) coeffs_ = lens_->coeffs;
    // Linear start on ideal pixels (the observed ones undistorted by a fixed lens).
    std::vector<Eigen::Vector2d> ideal = pixelsOf(points);
    if (data.fixed_lens) {
      CameraModel lens_only;
      lens_only.lens = data.fixed_lens;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const auto u = undistortPixel(lens_only, points[i].pixel);
        if (!u) {
          throw ParamError("points[" + std::to_string(i) + "]",
                           "a pixel inside the lens model's valid region",
                           "a pixel beyond its fold");
        }
        ideal[i] = *u;
      }
    }
    floor_norm_ = normalizationOf(floorsOf(points));
    image_norm_ = normalizationOf(ideal);
    const std::vector<Eigen::Vector2d> floor_n = applied(floor_norm_, floorsOf(points));
    const Eigen::Matrix3d Hn = linearNormalized(floor_n, applied(image_norm_, ideal));
    for (int i = 0; i < kHomographyParameters; ++i) h_[i] = Hn(i / 3, i % 3);

    blocks_.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (lens_) {
        blocks_.push_back(
            problem_.AddResidualBlock(DistortedFloorReprojectionError::Create(
                                          points[i].pixel, floor_n[i], image_norm_, lens_->K),
                                      &loss_, h_, coeffs_.data()));
      } else {
        blocks_.push_back(problem_.AddResidualBlock(
            FloorReprojectionError::Create(points[i].pixel, floor_n[i], image_norm_), &loss_, h_));
      }
    }
    if (data.fixed_lens) problem_.SetParameterBlockConstant(coeffs_.data());
    if (params.fit_radial_distortion) {
      problem_.SetManifold(coeffs_.data(), new ceres::SubsetManifold(5, {2, 3, 4}));
    }
  }

  void solve(HomographyFitResult* result) {
    ceres::Solver::Summary summary;
    ceres::Solve(solverOptions(params_), &problem_, &summary);
    result->iterations += static_cast<int>(summary.iterations.size());
    result->termination = ceres::TerminationTypeToString(summary.termination_type);
    if (!summary.IsSolutionUsable()) {
      throw std::runtime_error("the homography fit did not converge to a usable solution: " +
                               summary.message);
    }
    result->usable = true;
  }

  // From here on plain least squares, without the outliers' residuals.
  void leastSquaresWithout(const std::vector<int>& outliers) {
    loss_.Reset(nullptr, ceres::TAKE_OWNERSHIP);
    for (int i : outliers) problem_.RemoveResidualBlock(blocks_[static_cast<std::size_t>(i)]);
  }

  CameraModel camera() const {
    CameraModel c;
    c.width_px = data_.width_px;
    c.height_px = data_.height_px;
    c.H_image_floor = denormalized(h_, image_norm_, floor_norm_);
    if (lens_) {
      c.lens = *lens_;
      c.lens->coeffs = coeffs_;
    }
    return c;
  }

  // H's and the radial terms' uncertainty (sigma_px^2 times Ceres' covariance),
  // propagated to H's entries and to the floor positions of `points` through
  // automatic differentiation of the same maps. False when Ceres cannot invert.
  bool addUncertainty(const std::vector<PointCorrespondence>& points, HomographyFitResult* result) {
    ceres::Covariance::Options options;
    options.algorithm_type = ceres::DENSE_SVD;
    options.num_threads = 1;
    ceres::Covariance covariance(options);
    std::vector<std::pair<const double*, const double*>> wanted = {{h_, h_}};
    if (params_.fit_radial_distortion) wanted.emplace_back(coeffs_.data(), coeffs_.data());
    if (!covariance.Compute(wanted, &problem_)) return false;
    const double variance = result->sigma_px * result->sigma_px;
    Eigen::Matrix<double, 8, 8, Eigen::RowMajor> cov_h;
    covariance.GetCovarianceBlock(h_, h_, cov_h.data());
    cov_h *= variance;
    if (params_.fit_radial_distortion) {
      Eigen::Matrix<double, 2, 2, Eigen::RowMajor> cov_k;
      covariance.GetCovarianceBlockInTangentSpace(coeffs_.data(), coeffs_.data(), cov_k.data());
      result->radial_stddev = (cov_k.diagonal() * variance).cwiseSqrt();
    }
    using Jet = ceres::Jet<double, kHomographyParameters>;
    Jet hj[kHomographyParameters];
    for (int i = 0; i < kHomographyParameters; ++i) hj[i] = Jet(h_[i], i);
    const Eigen::Matrix<Jet, 3, 3> Hj = denormalized(hj, image_norm_, floor_norm_);
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) {
        const Eigen::Matrix<double, 8, 1> g = Hj(row, col).v;
        result->H_stddev(row, col) = std::sqrt(std::max(0.0, g.dot(cov_h * g)));
      }
    }
    const Eigen::Matrix<Jet, 3, 3> Hj_inv = Hj.inverse();
    const CameraModel fitted = camera();
    for (const PointCorrespondence& p : points) {
      const auto u = undistortPixel(fitted, p.pixel);
      if (!u) continue;
      const Eigen::Matrix<Jet, 3, 1> f = Hj_inv * u->homogeneous().cast<Jet>();
      Eigen::Matrix<double, 2, 8> J;
      J.row(0) = (f.x() / f.z()).v.transpose();
      J.row(1) = (f.y() / f.z()).v.transpose();
      const double largest =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(J * cov_h * J.transpose())
              .eigenvalues()(1);
      result->floor_sigma_m = std::max(result->floor_sigma_m, std::sqrt(std::max(0.0, largest)));
    }
    result->covariance_ok = true;
    return true;
  }

 private:
  static ceres::Problem::Options problemOptions() {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // loss_ is a member
    return o;
  }

  const FloorCalibrationData& data_;
  const HomographyFitParams& params_;
  std::optional<LensDistortion> lens_;
  Normalization floor_norm_, image_norm_;
  double h_[kHomographyParameters] = {};
  std::array<double, 5> coeffs_{};
  ceres::LossFunctionWrapper loss_;
  ceres::Problem problem_;
  std::vector<ceres::ResidualBlockId> blocks_;
};

// Points whose residual exceeds max(outlier_min_px, outlier_rms_factor x the
// robust RMS).
std::vector<int> findOutliers(const std::vector<double>& residuals,
                              const HomographyFitParams& params, double* threshold) {
  // The median of |r| for 2-D Gaussian errors is sqrt(ln 2) times their RMS.
  const double robust_rms = median(residuals) / std::sqrt(std::log(2.0));
  *threshold = std::max(params.outlier_min_px, params.outlier_rms_factor * robust_rms);
  std::vector<int> outliers;
  for (std::size_t i = 0; i < residuals.size(); ++i) {
    if (residuals[i] > *threshold) outliers.push_back(static_cast<int>(i));
  }
  return outliers;
}

}  // namespace

HomographyFitResult fitFloorHomography(const FloorCalibrationData& data,
                                       const HomographyFitParams& params) {
  const std::vector<PointCorrespondence>& points = data.points;
  checkCorrespondences(points);
  if (params.fit_radial_distortion && data.fixed_lens) {
    throw std::invalid_argument(
        "fitFloorHomography: a radial fit and a fixed lens exclude each other");
  }
  if (params.fit_radial_distortion && (data.width_px <= 0 || data.height_px <= 0)) {
    throw ParamError(fields::keyOf(&CameraModel::width_px), "the image size (the lens fit is centred on the image)", "none");
  }
  FitProblem problem(data, params);
  HomographyFitResult result;
  problem.solve(&result);

  const std::vector<double> robust = reprojectionErrors(problem.camera(), points);
  double threshold = 0.0;
  result.outliers = findOutliers(robust, params, &threshold);
  std::vector<char> outlier(points.size(), 0);
  for (int i : result.outliers) outlier[static_cast<std::size_t>(i)] = 1;
  std::vector<PointCorrespondence> inlier_points;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!outlier[i]) inlier_points.push_back(points[i]);
  }
  if (2 * inlier_points.size() < points.size()) {
    throw ParamError("points", "mostly consistent correspondences (at most half outliers)",
                     std::to_string(result.outliers.size()) + " of " +
                         std::to_string(points.size()) + " points off by more than " +
                         formatNumber(threshold) + " px");
  }
  if (!result.outliers.empty()) checkCorrespondences(inlier_points);
  // Least squares on the inliers, unless the Huber fit already is that (every
  // residual in its quadratic zone and no outlier).
  if (!result.outliers.empty() ||
      *std::max_element(robust.begin(), robust.end()) > params.loss_scale_px) {
    problem.leastSquaresWithout(result.outliers);
    problem.solve(&result);
  }

  const CameraModel fitted = problem.camera();
  result.H_image_floor = fitted.H_image_floor;
  result.lens = fitted.lens;
  result.residuals_px = reprojectionErrors(fitted, points);
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (outlier[i]) continue;
    sum += result.residuals_px[i] * result.residuals_px[i];
    result.max_px = std::max(result.max_px, result.residuals_px[i]);
    ++result.inliers;
  }
  result.rms_px = std::sqrt(sum / result.inliers);

  const int parameters =
      kHomographyParameters + (params.fit_radial_distortion ? kRadialParameters : 0);
  const int dof = 2 * result.inliers - parameters;
  if (params.compute_covariance && dof > 0) {
    result.sigma_px = std::sqrt(sum / dof);
    problem.addUncertainty(inlier_points, &result);
  }
  return result;
}

}  // namespace quadtrack::vision
