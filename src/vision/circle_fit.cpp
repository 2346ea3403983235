#include "quadtrack/vision/circle_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <optional>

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

namespace {

// Huber from `start` (convex, so it cannot be lured by the outliers), then
// Tukey, which rejects them outright; the scale is re-estimated as the circle
// moves, so it shrinks to the inliers' spread.
CircleFit refine(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& start,
                 const CircleFitParams& params) {
  Eigen::Vector3d x = start;
  const std::size_t n = points.size();
  std::vector<double> r(n), scratch;
  for (std::size_t i = 0; i < n; ++i) r[i] = circleResidual(points[i], x);
  // One weighted Gauss-Newton step; false when it cannot be taken.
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
  for (int it = 0; it < params.huber_iterations; ++it) {
    if (!step(true, robustScale(r, params.min_scale, &scratch), &length) || converged(length)) break;
  }
  for (int it = 0; it < params.tukey_iterations; ++it) {
    if (!step(false, robustScale(r, params.min_scale, &scratch), &length) || converged(length)) break;
  }
  CircleFit fit;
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

double medianDistance(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& circle,
                      std::vector<double>* scratch) {
  scratch->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*scratch)[i] = std::abs(circleResidual(points[i], circle));
  const auto mid = scratch->begin() + static_cast<std::ptrdiff_t>(scratch->size() / 2);
  std::nth_element(scratch->begin(), mid, scratch->end());
  return *mid;
}

Eigen::Vector3d asVector(const CircleFit& f) { return {f.center.x(), f.center.y(), f.radius}; }

constexpr int kSectors = 8;           // of the restarts, around the circle
constexpr int kSectorsLeftOut = 3;    // a notch of up to 3/8 of the rim is left out by one of them
constexpr double kRestartRms = 10.0;  // restarts when the rms exceeds this many min_scale

}  // namespace

CircleFit fitCircle(const std::vector<Eigen::Vector2d>& points, const CircleFitParams& params) {
  const CircleFit algebraic = algebraicCircleFit(points);
  if (!algebraic.ok) return algebraic;
  CircleFit best = refine(points, asVector(algebraic), params);
  if (!params.restarts || (best.ok && best.rms <= kRestartRms * params.min_scale)) return best;
  // Many points off the circle (a notch in the rim: a highlight or a shadow
  // at the edge) can hold the robust fit at a compromise. Restart from the
  // circles through all but 3 of 8 sectors around it and keep the least
  // median distance (LMedS).
  std::vector<int> sector(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d d = points[i] - algebraic.center;
    const double turns = std::atan2(d.y(), d.x()) / (2.0 * M_PI) + 0.5;  // [0, 1]
    sector[i] = std::min(kSectors - 1, static_cast<int>(turns * kSectors));
  }
  std::vector<double> scratch;
  double best_median = best.ok ? medianDistance(points, asVector(best), &scratch) : INFINITY;
  std::optional<CircleFit> start;
  double start_median = best_median;
  std::vector<Eigen::Vector2d> subset;
  for (int a = 0; a < kSectors; ++a) {
    for (int b = a + 1; b < kSectors; ++b) {
      for (int c = b + 1; c < kSectors; ++c) {
        static_assert(kSectorsLeftOut == 3, "the loops leave out three sectors");
        subset.clear();
        for (std::size_t i = 0; i < points.size(); ++i) {
          if (sector[i] != a && sector[i] != b && sector[i] != c) subset.push_back(points[i]);
        }
        const CircleFit candidate = algebraicCircleFit(subset);
        if (!candidate.ok) continue;
        const double m = medianDistance(points, asVector(candidate), &scratch);
        if (m < start_median) {
          start_median = m;
          start = candidate;
        }
      }
    }
  }
  if (!start) return best;
  const CircleFit restarted = refine(points, asVector(*start), params);
  if (restarted.ok && medianDistance(points, asVector(restarted), &scratch) < best_median) return restarted;
  return best;
}

}  // namespace quadtrack::vision
