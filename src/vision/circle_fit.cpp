#include "quadtrack/vision/circle_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

namespace quadtrack::vision {

namespace {

// Robust scale of the residuals: 1.4826 MAD about zero (the circle is the model).
// `scratch` is reused to keep the fit free of allocations per iteration.
double robustScale(const std::vector<double>& r, double min_scale, std::vector<double>* scratch) {
  scratch->resize(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) (*scratch)[i] = std::abs(r[i]);
  const auto mid = scratch->begin() + static_cast<std::ptrdiff_t>(scratch->size() / 2);
  std::nth_element(scratch->begin(), mid, scratch->end());
  return std::max(min_scale, 1.4826 * *mid);
}

constexpr double kHuberK = 1.345;  // 95 % efficiency at the normal distribution
constexpr double kTukeyC = 4.685;  // likewise, for the biweight

}  // namespace

CircleFit algebraicCircleFit(const std::vector<Eigen::Vector2d>& points) {
  CircleFit fit;
  const Eigen::Index n = static_cast<Eigen::Index>(points.size());
  if (n < 3) return fit;
  // Centred and scaled for conditioning (pixel coordinates are ~1e3).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) mean += p;
  mean /= static_cast<double>(n);
  double spread = 0.0;
  for (const Eigen::Vector2d& p : points) spread += (p - mean).norm();
  spread /= static_cast<double>(n);
  if (!(spread > 0.0)) return fit;
  Eigen::MatrixX3d A(n, 3);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d q = (points[static_cast<std::size_t>(i)] - mean) / spread;
    A.row(i) << q.x(), q.y(), 1.0;
    b(i) = -q.squaredNorm();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixX3d> qr(A);
  if (qr.rank() < 3) return fit;
  const Eigen::Vector3d def = qr.solve(b);
  const Eigen::Vector2d centre_q = -0.5 * def.head<2>();
  const double r2 = centre_q.squaredNorm() - def.z();
  if (!(r2 > 0.0) || !std::isfinite(r2)) return fit;
  fit.ok = true;
  fit.center = mean + spread * centre_q;
  fit.radius = spread * std::sqrt(r2);
  return fit;
}

CircleFit fitCircle(const std::vector<Eigen::Vector2d>& points, const CircleFitParams& params) {
  CircleFit fit = algebraicCircleFit(points);
  if (!fit.ok) return fit;
  Eigen::Vector3d x(fit.center.x(), fit.center.y(), fit.radius);
  const std::size_t n = points.size();
  std::vector<double> r(n), scratch;
  for (std::size_t i = 0; i < n; ++i) r[i] = circleResidual(points[i], x);
  // One weighted Gauss-Newton step; returns false when it cannot be taken.
  const auto step = [&](bool huber, double scale, double* length) {
    Eigen::Matrix3d JtWJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d JtWr = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const double a = std::abs(r[i]) / scale;
      double w;
      if (huber) {
        w = a <= kHuberK ? 1.0 : kHuberK / a;
      } else {
        const double t = a / kTukeyC;
        w = t < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0;
      }
      if (w == 0.0) continue;
      Eigen::Vector3d g;
      circleResidual(points[i], x, &g);
      JtWJ.noalias() += w * g * g.transpose();
      JtWr += w * r[i] * g;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtWJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
    const Eigen::Vector3d dx = ldlt.solve(-JtWr);
    if (!dx.allFinite()) return false;
    x += dx;
    for (std::size_t i = 0; i < n; ++i) r[i] = circleResidual(points[i], x);
    *length = dx.norm();
    return true;
  };
  const auto converged = [&](double length) { return length < 1e-9 * std::max(1.0, x.z()); };
  double length = 0.0;
  // Huber from the algebraic start (convex, so it cannot be lured by the
  // outliers), re-estimating the scale as the circle moves; then Tukey at the
  // final Huber scale, which rejects the outliers outright.
  for (int it = 0; it < params.huber_iterations; ++it) {
    if (!step(true, robustScale(r, params.min_scale, &scratch), &length) || converged(length)) break;
  }
  const double tukey_scale = robustScale(r, params.min_scale, &scratch);
  for (int it = 0; it < params.tukey_iterations; ++it) {
    if (!step(false, tukey_scale, &length) || converged(length)) break;
  }
  const double scale = robustScale(r, params.min_scale, &scratch);
  double sum = 0.0;
  int inliers = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(r[i]) < kTukeyC * scale) {
      sum += r[i] * r[i];
      ++inliers;
    }
  }
  fit.ok = x.allFinite() && x.z() > 0.0 && inliers >= 3;
  fit.center = x.head<2>();
  fit.radius = x.z();
  fit.scale = scale;
  fit.inliers = inliers;
  fit.rms = inliers > 0 ? std::sqrt(sum / inliers) : 0.0;
  return fit;
}

}  // namespace quadtrack::vision
