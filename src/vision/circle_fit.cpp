#include "quadtrack/vision/circle_fit.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

namespace quadtrack::vision {

namespace {

constexpr double kHuberK = 1.345;    // 95 % efficiency at the normal distribution
constexpr double kTukeyC = 4.685;    // likewise, for the biweight
// Converged when a step is below this share of the scale floor (min_scale:
// 0.05 px, or its size on the floor): 2.5e-5 px, far below what any output
// shows, where a tolerance relative to the radius took 2-3 more steps.
constexpr double kConverged = 5e-4;

constexpr int kSectors = 8;           // of the restarts, around the circle
constexpr double kRestartRms = 10.0;  // restarts when the rms exceeds this many min_scale

// Robust scale of the residuals: 1.4826 MAD about zero (the circle is the model).
// `scratch` is reused to keep the fit free of allocations per iteration.
double robustScale(const std::vector<double>& r, double min_scale, std::vector<double>* scratch) {
  scratch->resize(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) (*scratch)[i] = std::abs(r[i]);
  const auto mid = scratch->begin() + static_cast<std::ptrdiff_t>(scratch->size() / 2);
  std::nth_element(scratch->begin(), mid, scratch->end());
  return std::max(min_scale, 1.4826 * *mid);
}

double medianDistance(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& circle,
                      std::vector<double>* scratch) {
  std::vector<double> r(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) r[i] = circleResidual(points[i], circle);
  return robustScale(r, 0.0, scratch) / 1.4826;
}

// The sums of Kasa's least squares, q = (x, y, 1) . (D, E, F) = -(x^2 + y^2) = b,
// in coordinates centred and scaled for conditioning (pixels are ~1e3):
// they add over points, so fits of unions of point sets are sums of sums.
struct KasaSums {
  Eigen::Matrix3d QtQ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Qtb = Eigen::Vector3d::Zero();
  double btb = 0.0;
  int n = 0;

  void add(const Eigen::Vector2d& q) {
    const Eigen::Vector3d row(q.x(), q.y(), 1.0);
    const double b = -q.squaredNorm();
    QtQ.noalias() += row * row.transpose();
    Qtb += b * row;
    btb += b * b;
    ++n;
  }
  KasaSums operator-(const KasaSums& o) const {
    return {QtQ - o.QtQ, Qtb - o.Qtb, btb - o.btb, n - o.n};
  }
};

struct Frame {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double spread = 0.0;  // mean distance to the mean
};

Frame frameOf(const std::vector<Eigen::Vector2d>& points) {
  Frame f;
  for (const Eigen::Vector2d& p : points) f.mean += p;
  f.mean /= static_cast<double>(points.size());
  for (const Eigen::Vector2d& p : points) f.spread += (p - f.mean).norm();
  f.spread /= static_cast<double>(points.size());
  return f;
}

// The circle of the sums (in the original coordinates) and the RMS of the
// algebraic residual; not ok when the points are too few or on a line.
CircleFit solveKasa(const KasaSums& s, const Frame& frame, double* rms_algebraic = nullptr) {
  CircleFit fit;
  if (s.n < 3) return fit;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(s.QtQ);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return fit;
  // Points on a line make QtQ singular: its smallest eigenvalue vanishes.
  if (!(std::abs(ldlt.vectorD().minCoeff()) > 1e-10 * std::abs(ldlt.vectorD().maxCoeff())))
    return fit;
  const Eigen::Vector3d def = ldlt.solve(s.Qtb);
  const Eigen::Vector2d centre_q = -0.5 * def.head<2>();
  const double r2 = centre_q.squaredNorm() - def.z();
  if (!(r2 > 0.0) || !std::isfinite(r2)) return fit;
  fit.ok = true;
  fit.center = frame.mean + frame.spread * centre_q;
  fit.radius = frame.spread * std::sqrt(r2);
  if (rms_algebraic) {
    const double sse = def.dot(s.QtQ * def) - 2.0 * def.dot(s.Qtb) + s.btb;
    *rms_algebraic = std::sqrt(std::max(0.0, sse) / s.n);
  }
  return fit;
}

Eigen::Vector3d asVector(const CircleFit& f) { return {f.center.x(), f.center.y(), f.radius}; }

// Scratch of one thread's fits, reused so that a fit allocates nothing.
struct FitScratch {
  std::vector<double> r, abs;
  std::vector<Eigen::Vector3d> gradient;
};

FitScratch& fitScratch(std::size_t n) {
  thread_local FitScratch s;
  s.r.resize(n);
  s.abs.resize(n);
  s.gradient.resize(n);
  return s;
}

// Robust Gauss-Newton on (x, y, r) from `x`: Huber (convex, so it cannot be
// lured by the outliers) with the scale re-estimated as the model moves, then
// Tukey at the final Huber scale, which rejects the outliers outright.
// `residuals(x, r, gradient)` writes each point's residual and its gradient
// with respect to x, together: a step needs both at the same x. The fit's
// rms, scale and inliers are of the final residuals; ok when x is finite,
// x.z() > 0 and at least 3 points are inliers (the caller may ask more).
template <class Residuals>
CircleFit robustFit(Eigen::Vector3d x, std::size_t n, const Residuals& residuals, int huber_iterations,
                    const CircleFitParams& params) {
  FitScratch& s = fitScratch(n);
  std::vector<double>& r = s.r;
  residuals(x, &r, &s.gradient);
  // One weighted Gauss-Newton step; false when it cannot be taken or has converged.
  // The normal equations are symmetric: six sums.
  const auto step = [&](bool huber, double scale) {
    double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0;
    const double inv_scale = 1.0 / scale;
    for (std::size_t i = 0; i < n; ++i) {
      const double a = std::abs(r[i]) * inv_scale;
      double w;
      if (huber) {
        w = a <= kHuberK ? 1.0 : kHuberK / a;
      } else {
        const double t = a / kTukeyC;
        w = t < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0;
      }
      if (w == 0.0) continue;
      const Eigen::Vector3d& g = s.gradient[i];
      const double wg0 = w * g.x(), wg1 = w * g.y(), wg2 = w * g.z();
      a00 += wg0 * g.x();
      a01 += wg0 * g.y();
      a02 += wg0 * g.z();
      a11 += wg1 * g.y();
      a12 += wg1 * g.z();
      a22 += wg2 * g.z();
      b0 += wg0 * r[i];
      b1 += wg1 * r[i];
      b2 += wg2 * r[i];
    }
    Eigen::Matrix3d JtWJ;
    JtWJ << a00, a01, a02, a01, a11, a12, a02, a12, a22;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtWJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
    const Eigen::Vector3d dx = ldlt.solve(-Eigen::Vector3d(b0, b1, b2));
    if (!dx.allFinite()) return false;
    x += dx;
    residuals(x, &r, &s.gradient);
    return dx.norm() >= kConverged * params.min_scale;
  };
  for (int it = 0; it < huber_iterations; ++it) {
    if (!step(true, robustScale(r, params.min_scale, &s.abs))) break;
  }
  const double tukey_scale = robustScale(r, params.min_scale, &s.abs);
  for (int it = 0; it < params.tukey_iterations; ++it) {
    if (!step(false, tukey_scale)) break;
  }
  CircleFit fit;
  const double scale = robustScale(r, params.min_scale, &s.abs);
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

// The circle through `points` from `start`: distances |p - c| - R.
CircleFit refine(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& start,
                 const CircleFitParams& params) {
  const auto residuals = [&](const Eigen::Vector3d& x, std::vector<double>* r,
                             std::vector<Eigen::Vector3d>* gradient) {
    for (std::size_t i = 0; i < points.size(); ++i) (*r)[i] = circleResidual(points[i], x, &(*gradient)[i]);
  };
  return robustFit(start, points.size(), residuals, params.huber_iterations, params);
}

}  // namespace

CircleFit algebraicCircleFit(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 3) return {};
  const Frame frame = frameOf(points);
  if (!(frame.spread > 0.0)) return {};
  KasaSums sums;
  for (const Eigen::Vector2d& p : points) sums.add((p - frame.mean) / frame.spread);
  return solveKasa(sums, frame);
}

CircleFit fitCircle(const std::vector<Eigen::Vector2d>& points, const CircleFitParams& params) {
  if (points.size() < 3) return {};
  const Frame frame = frameOf(points);
  if (!(frame.spread > 0.0)) return {};
  KasaSums total;
  for (const Eigen::Vector2d& p : points) total.add((p - frame.mean) / frame.spread);
  const CircleFit algebraic = solveKasa(total, frame);
  if (!algebraic.ok) return algebraic;
  const CircleFit best = refine(points, asVector(algebraic), params);
  if (!params.restarts || (best.ok && best.rms <= kRestartRms * params.min_scale)) return best;
  // Many points off the circle (a notch in the rim: a highlight or a shadow
  // at the edge) can hold the robust fit at a compromise. Restart from the
  // algebraic circle of all but 3 of the 8 sectors around the points that
  // fits its own points best (the one without the notch), and keep it if it
  // has the smaller median distance over all points (LMedS).
  std::array<KasaSums, kSectors> sector;
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d q = (p - frame.mean) / frame.spread;
    const double turns = std::atan2(q.y(), q.x()) / (2.0 * M_PI) + 0.5;  // [0, 1]
    sector[static_cast<std::size_t>(std::min(kSectors - 1, static_cast<int>(turns * kSectors)))]
        .add(q);
  }
  std::optional<CircleFit> start;
  double start_rms = INFINITY;
  for (int a = 0; a < kSectors; ++a) {
    for (int b = a + 1; b < kSectors; ++b) {
      for (int c = b + 1; c < kSectors; ++c) {
        const KasaSums kept = total - sector[static_cast<std::size_t>(a)] -
                              sector[static_cast<std::size_t>(b)] -
                              sector[static_cast<std::size_t>(c)];
        double rms = INFINITY;
        const CircleFit candidate = solveKasa(kept, frame, &rms);
        if (candidate.ok && rms < start_rms) {
          start_rms = rms;
          start = candidate;
        }
      }
    }
  }
  if (!start) return best;
  const CircleFit restarted = refine(points, asVector(*start), params);
  std::vector<double> scratch;
  if (restarted.ok && (!best.ok || medianDistance(points, asVector(restarted), &scratch) <
                                       medianDistance(points, asVector(best), &scratch))) {
    return restarted;
  }
  return best;
}

CircleFit fitBallOnFloor(const std::vector<Eigen::Vector2d>& floor_points,
                         const Eigen::Vector3d& p_W_camera, const CircleFitParams& params) {
  CircleFitParams circle_params = params;
  circle_params.restarts = false;
  const CircleFit circle = fitCircle(floor_points, circle_params);
  if (!circle.ok || !(p_W_camera.z() > 0.0)) return {};
  const std::size_t n = floor_points.size();
  std::vector<Eigen::Vector3d> u(n);  // unit rays from the camera
  for (std::size_t i = 0; i < n; ++i)
    u[i] = (Eigen::Vector3d(floor_points[i].x(), floor_points[i].y(), 0.0) - p_W_camera).normalized();
  // (x, y, r): the ball's centre is (x, y, r), its contact point (x, y).
  const auto residuals = [&](const Eigen::Vector3d& x, std::vector<double>* r,
                             std::vector<Eigen::Vector3d>* gradient) {
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d w = x - p_W_camera;
      const Eigen::Vector3d d = w - w.dot(u[i]) * u[i];  // perpendicular from the ray
      const double distance = d.norm();
      const Eigen::Vector3d normal = distance > 0.0 ? Eigen::Vector3d(d / distance) : Eigen::Vector3d::UnitX();
      (*r)[i] = distance - x.z();
      (*gradient)[i] = Eigen::Vector3d(normal.x(), normal.y(), normal.z() - 1.0);
    }
  };
  // More Huber steps than a circle needs: the start (the floor circle) is a
  // ball's radius or more off when the camera looks at it obliquely.
  CircleFit fit = robustFit(Eigen::Vector3d(circle.center.x(), circle.center.y(), circle.radius), n, residuals,
                            2 * params.huber_iterations + 4, params);
  fit.ok = fit.ok && fit.radius < p_W_camera.z();
  return fit;
}

}  // namespace quadtrack::vision
