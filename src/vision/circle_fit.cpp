#include "quadtrack/vision/circle_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

namespace quadtrack::vision {

namespace {

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Robust scale of the residuals: 1.4826 MAD about zero (the circle is the model).
double robustScale(const Eigen::VectorXd& r, double min_scale) {
  std::vector<double> a(static_cast<std::size_t>(r.size()));
  for (Eigen::Index i = 0; i < r.size(); ++i) a[static_cast<std::size_t>(i)] = std::abs(r(i));
  return std::max(min_scale, 1.4826 * median(std::move(a)));
}

constexpr double kHuberK = 1.345;  // 95 % efficiency at the normal distribution
constexpr double kTukeyC = 4.685;  // likewise, for the biweight

}  // namespace

void circleResiduals(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& circle,
                     Eigen::VectorXd* residuals, Eigen::MatrixX3d* jacobian) {
  const Eigen::Index n = static_cast<Eigen::Index>(points.size());
  residuals->resize(n);
  if (jacobian) jacobian->resize(n, 3);
  const Eigen::Vector2d c = circle.head<2>();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d d = points[static_cast<std::size_t>(i)] - c;
    const double rho = d.norm();
    (*residuals)(i) = rho - circle.z();
    if (jacobian) {
      // At the centre itself the direction is undefined; any unit vector will do.
      const Eigen::Vector2d u = rho > 0.0 ? Eigen::Vector2d(d / rho) : Eigen::Vector2d::UnitX();
      jacobian->row(i) << -u.x(), -u.y(), -1.0;
    }
  }
}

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
  Eigen::VectorXd r;
  Eigen::MatrixX3d J;
  Eigen::VectorXd w(static_cast<Eigen::Index>(points.size()));
  double scale = params.min_scale;
  const int total = params.huber_iterations + params.tukey_iterations;
  for (int it = 0; it < total; ++it) {
    circleResiduals(points, x, &r, &J);
    scale = robustScale(r, params.min_scale);
    const bool huber = it < params.huber_iterations;
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      const double a = std::abs(r(i)) / scale;
      if (huber) {
        w(i) = a <= kHuberK ? 1.0 : kHuberK / a;
      } else {
        const double t = a / kTukeyC;
        w(i) = t < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0;
      }
    }
    const Eigen::Matrix3d JtWJ = J.transpose() * w.asDiagonal() * J;
    const Eigen::Vector3d JtWr = J.transpose() * w.asDiagonal() * r;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtWJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) break;
    const Eigen::Vector3d step = ldlt.solve(-JtWr);
    if (!step.allFinite()) break;
    x += step;
    if (step.norm() < 1e-10 * std::max(1.0, x.z())) break;
  }
  circleResiduals(points, x, &r, nullptr);
  scale = robustScale(r, params.min_scale);
  double sum = 0.0;
  int inliers = 0;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    if (std::abs(r(i)) < kTukeyC * scale) {
      sum += r(i) * r(i);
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
