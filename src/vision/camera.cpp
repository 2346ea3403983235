#include "quadtrack/vision/camera.hpp"

#include "quadtrack/vision/image_io.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::vision {

namespace {

std::string matrixText(const Eigen::Matrix3d& M) {
  std::ostringstream s;
  s << '[';
  for (int r = 0; r < 3; ++r) {
    s << (r ? ", [" : "[");
    for (int c = 0; c < 3; ++c) s << (c ? ", " : "") << formatNumber(M(r, c));
    s << ']';
  }
  return s.str() + ']';
}

// Relative size below which a homography is treated as singular.
constexpr double kSingularRelative = 1e-12;

}  // namespace

Eigen::Matrix3d normalizedHomography(const Eigen::Matrix3d& H, int width_px, int height_px) {
  if (!H.allFinite()) {
    throw ParamError("camera.H_image_floor", "9 finite numbers", matrixText(H));
  }
  const double scale = H.norm();
  const double det = H.determinant();
  if (!(scale > 0.0) || std::abs(det) <= kSingularRelative * scale * scale * scale) {
    throw ParamError("camera.H_image_floor", "an invertible 3x3 matrix",
                     matrixText(H) + " (determinant " + formatNumber(det) + ")");
  }
  Eigen::Matrix3d N = H;
  if (std::abs(H(2, 2)) > 1e-9 * scale) N /= H(2, 2);
  const Eigen::Vector3d centre(0.5 * (width_px - 1), 0.5 * (height_px - 1), 1.0);
  const Eigen::Vector3d floor_h = N.inverse() * centre;
  if (std::abs(floor_h.z()) <= kSingularRelative * floor_h.head<2>().norm()) {
    throw ParamError("camera.H_image_floor", "a homography whose image centre sees the floor",
                     "the horizon through the image centre");
  }
  if (floor_h.z() < 0.0) N = -N;
  return N;
}

void validate(const CameraModel& camera) {
  if (camera.width_px <= 0 || camera.height_px <= 0 ||
      static_cast<std::int64_t>(camera.width_px) * camera.height_px > kMaxImagePixels) {
    throw ParamError(
        "camera.image_size", "[width, height] in pixels, both > 0, at most 25 megapixels in all",
        "[" + std::to_string(camera.width_px) + ", " + std::to_string(camera.height_px) + "]");
  }
  normalizedHomography(camera.H_image_floor, camera.width_px, camera.height_px);
  if (camera.lens) {
    const Eigen::Matrix3d& K = camera.lens->K;
    const bool shape = K.allFinite() && K(0, 0) > 0.0 && K(1, 1) > 0.0 && K(0, 1) == 0.0 &&
                       K(1, 0) == 0.0 && K(2, 0) == 0.0 && K(2, 1) == 0.0 && K(2, 2) == 1.0;
    if (!shape) {
      throw ParamError("camera.K", "[[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0",
                       matrixText(K));
    }
    for (double c : camera.lens->coeffs) requireFinite("camera.distortion", c);
  }
}

Eigen::Matrix3d floorHomography(const Eigen::Matrix3d& K, const Eigen::Matrix3d& R_CW,
                                const Eigen::Vector3d& p_W_camera) {
  Eigen::Matrix3d M;
  M.col(0) = R_CW.col(0);
  M.col(1) = R_CW.col(1);
  M.col(2) = -R_CW * p_W_camera;
  return K * M;
}

Eigen::Matrix2d distortionJacobian(const std::array<double, 5>& c, const Eigen::Vector2d& xy) {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c[0] + r2 * (c[1] + r2 * c[4]));
  // d radial / d r2, so that d radial / dx = 2 x * dradial.
  const double dradial = c[0] + r2 * (2.0 * c[1] + 3.0 * r2 * c[4]);
  Eigen::Matrix2d J;
  J(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * c[2] * y + 6.0 * c[3] * x;
  J(0, 1) = 2.0 * x * y * dradial + 2.0 * c[2] * x + 2.0 * c[3] * y;
  J(1, 0) = 2.0 * x * y * dradial + 2.0 * c[2] * x + 2.0 * c[3] * y;
  J(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * c[2] * y + 2.0 * c[3] * x;
  return J;
}

Eigen::Vector2d distortPixel(const CameraModel& camera, const Eigen::Vector2d& ideal_px) {
  if (!camera.lens) return ideal_px;
  const Eigen::Matrix3d& K = camera.lens->K;
  const double x = (ideal_px.x() - K(0, 2)) / K(0, 0);
  const double y = (ideal_px.y() - K(1, 2)) / K(1, 1);
  double x_d = 0.0, y_d = 0.0;
  distortNormalized(camera.lens->coeffs.data(), x, y, &x_d, &y_d);
  return {K(0, 0) * x_d + K(0, 2), K(1, 1) * y_d + K(1, 2)};
}

std::optional<Eigen::Vector2d> undistortPixel(const CameraModel& camera,
                                              const Eigen::Vector2d& observed_px) {
  if (!camera.lens) return observed_px;
  const Eigen::Matrix3d& K = camera.lens->K;
  const std::array<double, 5>& c = camera.lens->coeffs;
  const Eigen::Vector2d target((observed_px.x() - K(0, 2)) / K(0, 0),
                               (observed_px.y() - K(1, 2)) / K(1, 1));
  // Newton's method (quadratic convergence, an explicit failure) rather than
  // the fixed-point iteration of cv::undistortPoints, which stalls where the
  // distortion is strong, at the edges of wide-angle images.
  Eigen::Vector2d xy = target;
  constexpr int kMaxIterations = 30;
  constexpr double kTolerance = 1e-13;  // normalised units, ~1e-10 px
  for (int i = 0; i < kMaxIterations; ++i) {
    Eigen::Vector2d f;
    distortNormalized(c.data(), xy.x(), xy.y(), &f.x(), &f.y());
    const Eigen::Vector2d error = f - target;
    const Eigen::Matrix2d J = distortionJacobian(c, xy);
    // A non-positive Jacobian determinant means the model has folded over:
    // beyond it the inverse is not unique.
    if (!(J.determinant() > 0.0)) return std::nullopt;
    if (error.norm() < kTolerance) {
      return Eigen::Vector2d(K(0, 0) * xy.x() + K(0, 2), K(1, 1) * xy.y() + K(1, 2));
    }
    xy -= J.inverse() * error;
    if (!xy.allFinite()) return std::nullopt;
  }
  return std::nullopt;
}

std::optional<Eigen::Vector2d> floorToPixel(const CameraModel& camera, const Eigen::Vector2d& p_W) {
  const Eigen::Vector3d h = camera.H_image_floor * p_W.homogeneous();
  if (!(h.z() > 0.0)) return std::nullopt;
  return distortPixel(camera, h.hnormalized());
}

std::optional<Eigen::Vector2d> pixelToFloor(const CameraModel& camera,
                                            const Eigen::Vector2d& pixel) {
  const std::optional<Eigen::Vector2d> ideal = undistortPixel(camera, pixel);
  if (!ideal) return std::nullopt;
  const Eigen::Vector3d f = camera.H_image_floor.inverse() * ideal->homogeneous();
  if (!(f.z() > 0.0)) return std::nullopt;
  return f.hnormalized();
}

}  // namespace quadtrack::vision
