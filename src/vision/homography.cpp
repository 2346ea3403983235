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
#include "quadtrack/vision/homography_cost.hpp"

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

std::vector<Eigen::Vector2d> applied(const Normalization& n, const std::vector<Eigen::Vector2d>& v) {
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
  const Eigen::Matrix<T, 3, 3> H = image.inverseMatrix().cast<T>() * normalizedMatrix(h) *
                                   floor.matrix().cast<T>();
  return H / abs(H(2, 2));
}

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

ceres::Solver::Options solverOptions(const HomographyFitParams& params) {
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

HomographyFitResult fitFloorHomography(const FloorCalibrationData& data,
                                       const HomographyFitParams& params) {
  const std::vector<PointCorrespondence>& points = data.points;
  checkCorrespondences(points);
  if (params.fit_radial_distortion && data.fixed_lens) {
    throw std::invalid_argument("fitFloorHomography: a radial fit and a fixed lens exclude each other");
  }
  if (params.fit_radial_distortion && (data.width_px <= 0 || data.height_px <= 0)) {
    throw ParamError("image_size", "the image size (the lens fit is centred on the image)",
                     "none");
  }

  std::optional<LensDistortion> lens = data.fixed_lens;
  if (params.fit_radial_distortion) {
    LensDistortion radial;
    const double f = 0.5 * std::hypot(data.width_px, data.height_px);
    radial.K << f, 0.0, 0.5 * (data.width_px - 1), 0.0, f, 0.5 * (data.height_px - 1), 0.0, 0.0, 1.0;
    lens = radial;
  }

  // Linear start on ideal pixels (the observed ones undistorted by a fixed lens).
  CameraModel lens_only;
  lens_only.lens = data.fixed_lens;
  std::vector<Eigen::Vector2d> ideal = pixelsOf(points);
  if (data.fixed_lens) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto u = undistortPixel(lens_only, points[i].pixel);
      if (!u) {
        throw ParamError("points[" + std::to_string(i) + "]",
                         "a pixel inside the lens model's valid region", "a pixel beyond its fold");
      }
      ideal[i] = *u;
    }
  }
  const Normalization floor_norm = normalizationOf(floorsOf(points));
  const Normalization image_norm = normalizationOf(ideal);
  const std::vector<Eigen::Vector2d> floor_n = applied(floor_norm, floorsOf(points));
  const Eigen::Matrix3d Hn = linearNormalized(floor_n, applied(image_norm, ideal));
  double h[kHomographyParameters] = {Hn(0, 0), Hn(0, 1), Hn(0, 2), Hn(1, 0),
                                     Hn(1, 1), Hn(1, 2), Hn(2, 0), Hn(2, 1)};
  std::array<double, 5> coeffs = lens ? lens->coeffs : std::array<double, 5>{};

  ceres::LossFunctionWrapper loss(new ceres::HuberLoss(params.loss_scale_px), ceres::TAKE_OWNERSHIP);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<ceres::ResidualBlockId> blocks;
  blocks.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (lens) {
      blocks.push_back(problem.AddResidualBlock(
          DistortedFloorReprojectionError::Create(points[i].pixel, floor_n[i], image_norm, lens->K),
          &loss, h, coeffs.data()));
    } else {
      blocks.push_back(problem.AddResidualBlock(
          FloorReprojectionError::Create(points[i].pixel, floor_n[i], image_norm), &loss, h));
    }
  }
  if (data.fixed_lens) problem.SetParameterBlockConstant(coeffs.data());
  if (params.fit_radial_distortion) {
    problem.SetManifold(coeffs.data(), new ceres::SubsetManifold(5, {2, 3, 4}));
  }

  HomographyFitResult result;
  const ceres::Solver::Options options = solverOptions(params);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.iterations = static_cast<int>(summary.iterations.size());
  result.usable = summary.IsSolutionUsable();

  const auto currentCamera = [&]() {
    CameraModel c;
    c.width_px = data.width_px;
    c.height_px = data.height_px;
    c.H_image_floor = denormalized(h, image_norm, floor_norm);
    if (lens) {
      c.lens = *lens;
      c.lens->coeffs = coeffs;
    }
    return c;
  };
  std::vector<double> r = reprojectionErrors(currentCamera(), points);
  const double robust_rms = median(r) / std::sqrt(std::log(2.0));
  const double threshold = std::max(params.outlier_min_px, params.outlier_rms_factor * robust_rms);
  std::vector<PointCorrespondence> inlier_points;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (r[i] > threshold) {
      result.outliers.push_back(static_cast<int>(i));
    } else {
      inlier_points.push_back(points[i]);
    }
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
  const double largest = *std::max_element(r.begin(), r.end());
  if (!result.outliers.empty() || largest > params.loss_scale_px) {
    loss.Reset(nullptr, ceres::TAKE_OWNERSHIP);
    for (int i : result.outliers) problem.RemoveResidualBlock(blocks[static_cast<std::size_t>(i)]);
    ceres::Solve(options, &problem, &summary);
    result.iterations += static_cast<int>(summary.iterations.size());
    result.usable = result.usable && summary.IsSolutionUsable();
  }
  result.termination = ceres::TerminationTypeToString(summary.termination_type);
  if (!result.usable) {
    throw std::runtime_error("the homography fit did not converge to a usable solution: " +
                             summary.message);
  }

  const CameraModel fitted = currentCamera();
  result.H_image_floor = fitted.H_image_floor;
  result.lens = fitted.lens;
  result.residuals_px = reprojectionErrors(fitted, points);
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (std::find(result.outliers.begin(), result.outliers.end(), static_cast<int>(i)) !=
        result.outliers.end())
      continue;
    sum += result.residuals_px[i] * result.residuals_px[i];
    result.max_px = std::max(result.max_px, result.residuals_px[i]);
    ++result.inliers;
  }
  result.rms_px = std::sqrt(sum / result.inliers);

  const int parameters = kHomographyParameters + (params.fit_radial_distortion ? kRadialParameters : 0);
  const int dof = 2 * result.inliers - parameters;
  if (!params.compute_covariance || dof <= 0) return result;
  result.sigma_px = std::sqrt(sum / dof);
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> wanted = {{h, h}};
  if (params.fit_radial_distortion) wanted.emplace_back(coeffs.data(), coeffs.data());
  if (!covariance.Compute(wanted, &problem)) return result;
  Eigen::Matrix<double, 8, 8, Eigen::RowMajor> cov_h;
  covariance.GetCovarianceBlock(h, h, cov_h.data());
  cov_h *= result.sigma_px * result.sigma_px;
  if (params.fit_radial_distortion) {
    Eigen::Matrix<double, 2, 2, Eigen::RowMajor> cov_k;
    covariance.GetCovarianceBlockInTangentSpace(coeffs.data(), coeffs.data(), cov_k.data());
    result.radial_stddev = (cov_k.diagonal() * result.sigma_px * result.sigma_px).cwiseSqrt();
  }
  result.covariance_ok = true;

  // Propagated through automatic differentiation of the same maps.
  using Jet = ceres::Jet<double, kHomographyParameters>;
  Jet hj[kHomographyParameters];
  for (int i = 0; i < kHomographyParameters; ++i) hj[i] = Jet(h[i], i);
  const Eigen::Matrix<Jet, 3, 3> Hj = denormalized(hj, image_norm, floor_norm);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) {
      const Eigen::Matrix<double, 8, 1> g = Hj(row, col).v;
      result.H_stddev(row, col) = std::sqrt(std::max(0.0, g.dot(cov_h * g)));
    }
  }
  const Eigen::Matrix<Jet, 3, 3> Hj_inv = Hj.inverse();
  for (const PointCorrespondence& p : inlier_points) {
    const auto u = undistortPixel(fitted, p.pixel);
    if (!u) continue;
    const Eigen::Matrix<Jet, 3, 1> f = Hj_inv * u->homogeneous().cast<Jet>();
    Eigen::Matrix<double, 2, 8> J;
    J.row(0) = (f.x() / f.z()).v.transpose();
    J.row(1) = (f.y() / f.z()).v.transpose();
    const Eigen::Matrix2d cov_floor = J * cov_h * J.transpose();
    const double largest_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov_floor).eigenvalues()(1);
    result.floor_sigma_m = std::max(result.floor_sigma_m, std::sqrt(std::max(0.0, largest_eig)));
  }
  return result;
}

}  // namespace quadtrack::vision
