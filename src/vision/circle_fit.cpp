#include "quadtrack/vision/circle_fit.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#endif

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

// The k-th smallest of a[0, n) (what std::nth_element puts at k), by
// quickselect with a three-way partition that does not branch on the data:
// each element is written to both sides and only the count of its side
// advances. nth_element's comparisons mispredict half the time on residuals,
// which made it most of the robust scale's cost. `lo` and `hi` hold n each.
double selectKth(double* a, std::size_t n, std::size_t k, double* lo, double* hi) {
  constexpr std::size_t kSmall = 16;
  std::size_t begin = 0, end = n;  // the k-th lies in [begin, end)
  while (end - begin > kSmall) {
    const double x = a[begin], y = a[begin + (end - begin) / 2], z = a[end - 1];
    const double pivot = std::max(std::min(x, y), std::min(std::max(x, y), z));  // median of three
    std::size_t below = 0, above = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const double v = a[i];
      lo[below] = v;
      hi[above] = v;
      below += v < pivot;
      above += v > pivot;
    }
    const std::size_t equal = end - begin - below - above;
    if (k < begin + below) {
      std::copy(lo, lo + below, a + begin);
      end = begin + below;
    } else if (k < begin + below + equal) {
      return pivot;
    } else {
      std::copy(hi, hi + above, a + end - above);
      begin = end - above;
    }
  }
  std::sort(a + begin, a + end);
  return a[k];
}

// The median of |r| (its element n / 2 in increasing order). With a guess
// (the previous iteration's median: the model moves little between steps),
// one pass counts the values below 0.9 of it and gathers those within
// [0.9, 1.1] of it; when the median is among those, only they are searched.
// `scratch` is reused to keep the fit free of allocations per iteration.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
// medianAbs's window pass on eight values at a time where the CPU has
// AVX-512: |r| of those within [lo, hi] packed into a in their order (the
// same array as the scalar pass), the count below lo into *below. Returns the
// values done (a multiple of 8, n >= 8 only: a store writes 8 values at
// a + near, within the n of `a`), and how many are near in *near.
__attribute__((target("avx512f"))) std::size_t windowAvx512(const double* r, std::size_t n, double lo, double hi,
                                                             double* a, std::size_t* below, std::size_t* near) {
  std::size_t i = 0;
  if (n < 8) return 0;
  const __m512d vlo = _mm512_set1_pd(lo), vhi = _mm512_set1_pd(hi);
  for (; i + 8 <= n; i += 8) {
    const __m512d v = _mm512_abs_pd(_mm512_loadu_pd(r + i));
    const __mmask8 under = _mm512_cmp_pd_mask(v, vlo, _CMP_LT_OQ);
    const __mmask8 in = _mm512_cmp_pd_mask(v, vlo, _CMP_GE_OQ) & _mm512_cmp_pd_mask(v, vhi, _CMP_LE_OQ);
    // Compressed in a register, then stored: a compressing store is slow on some CPUs.
    _mm512_storeu_pd(a + *near, _mm512_maskz_compress_pd(in, v));
    *below += static_cast<std::size_t>(__builtin_popcount(under));
    *near += static_cast<std::size_t>(__builtin_popcount(in));
  }
  return i;
}
#endif

double medianAbs(const std::vector<double>& r, std::vector<double>* scratch, double guess = NAN) {
  const std::size_t n = r.size(), k = n / 2;
  scratch->resize(3 * n);
  double* a = scratch->data();
  if (guess > 0.0) {
    const double lo = 0.9 * guess, hi = 1.1 * guess;
    std::size_t below = 0, near = 0, i = 0;
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
    static const bool avx512 = __builtin_cpu_supports("avx512f");
    if (avx512) i = windowAvx512(r.data(), n, lo, hi, a, &below, &near);
#endif
    for (; i < n; ++i) {
      const double v = std::abs(r[i]);
      a[near] = v;
      below += v < lo;
      near += (v >= lo) & (v <= hi);
    }
    if (below <= k && k < below + near) return selectKth(a, near, k - below, a + n, a + 2 * n);
  }
  for (std::size_t i = 0; i < n; ++i) a[i] = std::abs(r[i]);
  return selectKth(a, n, k, a + n, a + 2 * n);
}

// Robust scale of the residuals: 1.4826 MAD about zero (the circle is the
// model), from the median of |r| (`median`, which gets it; its value in, a guess).
double robustScale(const std::vector<double>& r, double min_scale, std::vector<double>* scratch,
                   double* median = nullptr) {
  if (r.empty()) return min_scale;
  const double m = medianAbs(r, scratch, median ? *median : NAN);
  if (median) *median = m;
  return std::max(min_scale, 1.4826 * m);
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

// Scratch of one thread's fits, reused so that a fit allocates nothing: per
// point its residual r and the residual's gradient (g0, g1, g2) with respect
// to the model (x, y, r), as arrays, so that the passes over the points run
// in SIMD lanes; the points themselves (p0, p1, p2: the fit's data).
struct FitScratch {
  std::vector<double> r, g0, g1, g2, p0, p1, p2, select;
};

FitScratch& fitScratch(std::size_t n) {
  thread_local FitScratch s;
  for (std::vector<double>* v : {&s.r, &s.g0, &s.g1, &s.g2, &s.p0, &s.p1, &s.p2}) v->resize(n);
  return s;
}

// The passes over the points below run in 4 SIMD lanes (AVX2) where the CPU
// has them, in 2 (SSE2, the library's baseline) otherwise: the compiler makes
// both and the loader picks one. Neither contracts to FMA, so both give the
// same numbers. (circle_fit.cpp is compiled without errno for sqrt and
// without trapping floating point, so that its square roots and divisions
// vectorise: the arguments are sums of squares, and no trap is ever enabled.)
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define QUADTRACK_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define QUADTRACK_SIMD_CLONES
#endif

// The weighted normal equations' nine sums (J'WJ upper triangle, J'Wr), in
// four interleaved partial sums so that the compiler keeps them in SIMD lanes.
struct NormalSums {
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0;
};

template <bool kHuber>
inline __attribute__((always_inline)) NormalSums weightedSums(const FitScratch& s, std::size_t n, double inv_scale) {
  constexpr std::size_t kLanes = 4;
  double acc[9][kLanes] = {};
  const double* __restrict r = s.r.data();
  const double* __restrict g0 = s.g0.data();
  const double* __restrict g1 = s.g1.data();
  const double* __restrict g2 = s.g2.data();
  const auto add = [&](std::size_t i, std::size_t l) {
    const double a = std::abs(r[i]) * inv_scale;
    double w;
    if constexpr (kHuber) {
      w = std::min(1.0, kHuberK / a);  // 1 up to k, then k / a
    } else {
      const double t = a / kTukeyC, q = 1.0 - t * t;
      w = t < 1.0 ? q * q : 0.0;
    }
    const double wg0 = w * g0[i], wg1 = w * g1[i], wg2 = w * g2[i];
    acc[0][l] += wg0 * g0[i];
    acc[1][l] += wg0 * g1[i];
    acc[2][l] += wg0 * g2[i];
    acc[3][l] += wg1 * g1[i];
    acc[4][l] += wg1 * g2[i];
    acc[5][l] += wg2 * g2[i];
    acc[6][l] += wg0 * r[i];
    acc[7][l] += wg1 * r[i];
    acc[8][l] += wg2 * r[i];
  };
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t l = 0; l < kLanes; ++l) add(i + l, l);
  for (std::size_t l = 0; i < n; ++i, ++l) add(i, l);
  double total[9];
  for (int k = 0; k < 9; ++k) {
    total[k] = 0.0;
    for (std::size_t l = 0; l < kLanes; ++l) total[k] += acc[k][l];
  }
  return {total[0], total[1], total[2], total[3], total[4], total[5], total[6], total[7], total[8]};
}

QUADTRACK_SIMD_CLONES NormalSums huberSums(const FitScratch& s, std::size_t n, double inv_scale) {
  return weightedSums<true>(s, n, inv_scale);
}

QUADTRACK_SIMD_CLONES NormalSums tukeySums(const FitScratch& s, std::size_t n, double inv_scale) {
  return weightedSums<false>(s, n, inv_scale);
}

// Distances of the points (p0, p1) to the circle (cx, cy, radius), |p - c| - R,
// and their gradients (-u, -1), u the unit vector from the centre (circleResidual's).
// (Arrays as restrict parameters: GCC 12 vectorises the loop only so.)
QUADTRACK_SIMD_CLONES void circleResiduals(const double* __restrict p0, const double* __restrict p1,
                                           double* __restrict r, double* __restrict g0, double* __restrict g1,
                                           double* __restrict g2, std::size_t n, double cx, double cy,
                                           double radius) {
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = p0[i] - cx, dy = p1[i] - cy;
    const double rho = std::sqrt(dx * dx + dy * dy);
    // At the centre itself the direction is undefined; any unit vector will do.
    const bool away = rho > 0.0;
    r[i] = rho - radius;
    const double ux = dx / rho, uy = dy / rho;  // taken either way, so that the loop has no branch
    g0[i] = away ? -ux : -1.0;
    g1[i] = away ? -uy : -0.0;
    g2[i] = -1.0;
  }
}

// The ball (centre (x, y, ball_r), w = centre - camera) against unit rays
// (p0, p1, p2) from the camera: each ray's distance from the centre less the
// radius, and its gradient, the unit normal from the ray to the centre less (0, 0, 1).
QUADTRACK_SIMD_CLONES void rayResiduals(const double* __restrict p0, const double* __restrict p1,
                                        const double* __restrict p2, double* __restrict r, double* __restrict g0,
                                        double* __restrict g1, double* __restrict g2, std::size_t n, double w0,
                                        double w1, double w2, double ball_r) {
  for (std::size_t i = 0; i < n; ++i) {
    const double u0 = p0[i], u1 = p1[i], u2 = p2[i];
    const double along = w0 * u0 + w1 * u1 + w2 * u2;
    const double d0 = w0 - along * u0, d1 = w1 - along * u1, d2 = w2 - along * u2;
    const double distance = std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    const bool off = distance > 0.0;
    r[i] = distance - ball_r;
    const double n0 = d0 / distance, n1 = d1 / distance, n2 = d2 / distance;  // taken either way
    g0[i] = off ? n0 : 1.0;
    g1[i] = off ? n1 : 0.0;
    g2[i] = (off ? n2 : 0.0) - 1.0;
  }
}

// Robust Gauss-Newton on (x, y, r) from `x`: Huber (convex, so it cannot be
// lured by the outliers) with the scale re-estimated as the model moves, then
// Tukey at the final Huber scale, which rejects the outliers outright.
// `residuals(x, s)` writes each point's residual and its gradient with
// respect to x into the scratch, together: a step needs both at the same x.
// The fit's rms, scale and inliers are of the final residuals; ok when x is
// finite, x.z() > 0 and at least 3 points are inliers (the caller may ask more).
template <class Residuals>
CircleFit robustFit(Eigen::Vector3d x, std::size_t n, const Residuals& residuals, int huber_iterations,
                    const CircleFitParams& params, FitScratch& s) {
  std::vector<double>& r = s.r;
  residuals(x, s);
  // One weighted Gauss-Newton step; false when it cannot be taken or has converged.
  const auto step = [&](bool huber, double scale) {
    const NormalSums m = huber ? huberSums(s, n, 1.0 / scale) : tukeySums(s, n, 1.0 / scale);
    Eigen::Matrix3d JtWJ;
    JtWJ << m.a00, m.a01, m.a02, m.a01, m.a11, m.a12, m.a02, m.a12, m.a22;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtWJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
    const Eigen::Vector3d dx = ldlt.solve(-Eigen::Vector3d(m.b0, m.b1, m.b2));
    if (!dx.allFinite()) return false;
    x += dx;
    residuals(x, s);
    return dx.norm() >= kConverged * params.min_scale;
  };
  double median = NAN;  // of |r|, the last one found
  for (int it = 0; it < huber_iterations; ++it) {
    if (!step(true, robustScale(r, params.min_scale, &s.select, &median))) break;
  }
  const double tukey_scale = robustScale(r, params.min_scale, &s.select, &median);
  for (int it = 0; it < params.tukey_iterations; ++it) {
    if (!step(false, tukey_scale)) break;
  }
  CircleFit fit;
  const double scale = robustScale(r, params.min_scale, &s.select, &median);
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

// The circle through `points` from `start` (circleResiduals).
CircleFit refine(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& start,
                 const CircleFitParams& params) {
  const std::size_t n = points.size();
  FitScratch& s = fitScratch(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.p0[i] = points[i].x();
    s.p1[i] = points[i].y();
  }
  const auto residuals = [n](const Eigen::Vector3d& x, FitScratch& f) {
    circleResiduals(f.p0.data(), f.p1.data(), f.r.data(), f.g0.data(), f.g1.data(), f.g2.data(), n, x.x(), x.y(),
                    x.z());
  };
  return robustFit(start, n, residuals, params.huber_iterations, params, s);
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
  FitScratch& s = fitScratch(n);
  for (std::size_t i = 0; i < n; ++i) {  // unit rays from the camera
    const Eigen::Vector3d u =
        (Eigen::Vector3d(floor_points[i].x(), floor_points[i].y(), 0.0) - p_W_camera).normalized();
    s.p0[i] = u.x();
    s.p1[i] = u.y();
    s.p2[i] = u.z();
  }
  // (x, y, r): the ball's centre is (x, y, r), its contact point (x, y).
  const auto residuals = [n, &p_W_camera](const Eigen::Vector3d& x, FitScratch& f) {
    rayResiduals(f.p0.data(), f.p1.data(), f.p2.data(), f.r.data(), f.g0.data(), f.g1.data(), f.g2.data(), n,
                 x.x() - p_W_camera.x(), x.y() - p_W_camera.y(), x.z() - p_W_camera.z(), x.z());
  };
  // More Huber steps than a circle needs: the start (the floor circle) is a
  // ball's radius or more off when the camera looks at it obliquely.
  CircleFit fit = robustFit(Eigen::Vector3d(circle.center.x(), circle.center.y(), circle.radius), n, residuals,
                            2 * params.huber_iterations + 4, params, s);
  fit.ok = fit.ok && fit.radius < p_W_camera.z();
  return fit;
}

}  // namespace quadtrack::vision
