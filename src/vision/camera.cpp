#include "quadtrack/vision/camera.hpp"

#include "quadtrack/vision/image_io.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <optional>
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
    throw ParamError(fields::pathOf(&CameraModel::H_image_floor), "9 finite numbers", matrixText(H));
  }
  const double scale = H.norm();
  const double det = H.determinant();
  if (!(scale > 0.0) || std::abs(det) <= kSingularRelative * scale * scale * scale) {
    throw ParamError(fields::pathOf(&CameraModel::H_image_floor), "an invertible 3x3 matrix",
                     matrixText(H) + " (determinant " + formatNumber(det) + ")");
  }
  Eigen::Matrix3d N = H;
  if (std::abs(H(2, 2)) > 1e-9 * scale) N /= H(2, 2);
  const Eigen::Vector3d centre(0.5 * (width_px - 1), 0.5 * (height_px - 1), 1.0);
  const Eigen::Vector3d floor_h = N.inverse() * centre;
  if (std::abs(floor_h.z()) <= kSingularRelative * floor_h.head<2>().norm()) {
    throw ParamError(fields::pathOf(&CameraModel::H_image_floor), "a homography whose image centre sees the floor",
                     "the horizon through the image centre");
  }
  if (floor_h.z() < 0.0) N = -N;
  return N;
}

void validate(const CameraModel& camera) {
  if (camera.width_px <= 0 || camera.height_px <= 0 ||
      static_cast<std::int64_t>(camera.width_px) * camera.height_px > kMaxCameraPixels) {
    throw ParamError(
        fields::pathOf(&CameraModel::width_px), "[width, height] in pixels, both > 0, at most 25 megapixels in all",
        "[" + std::to_string(camera.width_px) + ", " + std::to_string(camera.height_px) + "]");
  }
  normalizedHomography(camera.H_image_floor, camera.width_px, camera.height_px);
  if (camera.lens) {
    const Eigen::Matrix3d& K = camera.lens->K;
    const bool shape = K.allFinite() && K(0, 0) > 0.0 && K(1, 1) > 0.0 && K(0, 1) == 0.0 &&
                       K(1, 0) == 0.0 && K(2, 0) == 0.0 && K(2, 1) == 0.0 && K(2, 2) == 1.0;
    if (!shape) {
      throw ParamError(fields::join(kCameraSection, fields::keyOf(&LensDistortion::K)), "[[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0",
                       matrixText(K));
    }
    for (double c : camera.lens->coeffs) requireFinite(fields::join(kCameraSection, fields::keyOf(&LensDistortion::coeffs)), c);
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


namespace {

// H's pinhole for given intrinsics K: the nearest rotation to K^-1 H's first
// two columns (scaled to unit length), and how far it then maps the floor.
std::optional<PinholePose> poseForIntrinsics(const CameraModel& camera, const Eigen::Matrix3d& H,
                                             const Eigen::Matrix3d& K) {
  const Eigen::Matrix3d M = K.inverse() * H;
  double lambda = 2.0 / (M.col(0).norm() + M.col(1).norm());
  // The floor seen at the image centre is in front of the camera (z_C > 0).
  const Eigen::Vector3d centre(0.5 * (camera.width_px - 1), 0.5 * (camera.height_px - 1), 1.0);
  const Eigen::Vector3d floor_h = H.inverse() * centre;
  if ((lambda * M * floor_h).z() * floor_h.z() < 0.0) lambda = -lambda;
  Eigen::Matrix3d R;
  R.col(0) = lambda * M.col(0);
  R.col(1) = lambda * M.col(1);
  R.col(2) = R.col(0).cross(R.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0.0) return std::nullopt;
  const Eigen::Vector3d t = lambda * M.col(2);
  PinholePose pose;
  pose.K = K;
  pose.R_CW = R;
  pose.p_W_camera = -R.transpose() * t;
  if (!(pose.p_W_camera.z() > 0.0)) return std::nullopt;  // below the floor: a mirrored H
  const Eigen::Matrix3d H_pose = normalizedHomography(
      floorHomography(K, R, pose.p_W_camera), camera.width_px, camera.height_px);
  double sum = 0.0;
  int n = 0;
  const Eigen::Matrix3d H_inv = H.inverse();
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector3d px((camera.width_px - 1) * i / 4.0, (camera.height_px - 1) * j / 4.0, 1.0);
      const Eigen::Vector3d f = H_inv * px;
      if (f.z() * floor_h.z() <= 0.0) continue;  // above the horizon
      const Eigen::Vector3d q = H_pose * f;
      sum += (q.hnormalized() - px.head<2>()).squaredNorm();
      ++n;
    }
  }
  pose.rms_px = n ? std::sqrt(sum / n) : 0.0;
  return pose;
}

}  // namespace

PinholePose pinholePose(const CameraModel& camera) {
  validate(camera);
  const Eigen::Matrix3d H =
      normalizedHomography(camera.H_image_floor, camera.width_px, camera.height_px);
  std::optional<PinholePose> best;
  if (camera.lens) best = poseForIntrinsics(camera, H, camera.lens->K);
  // Square pixels about the principal point: with m_k = H's columns shifted to
  // it, r1 . r2 = 0 and |r1| = |r2| are linear in w = 1 / f^2 (least squares).
  const double cx = camera.lens ? camera.lens->K(0, 2) : 0.5 * (camera.width_px - 1);
  const double cy = camera.lens ? camera.lens->K(1, 2) : 0.5 * (camera.height_px - 1);
  const auto a = [&](int k) { return H(0, k) - cx * H(2, k); };
  const auto b = [&](int k) { return H(1, k) - cy * H(2, k); };
  const double A1 = a(0) * a(1) + b(0) * b(1), B1 = H(2, 0) * H(2, 1);
  const double A2 = a(0) * a(0) + b(0) * b(0) - a(1) * a(1) - b(1) * b(1);
  const double B2 = H(2, 0) * H(2, 0) - H(2, 1) * H(2, 1);
  const double denominator = A1 * A1 + A2 * A2;
  const double w = denominator > 0.0 ? -(A1 * B1 + A2 * B2) / denominator : 0.0;
  if (w > 0.0 && std::isfinite(w)) {
    Eigen::Matrix3d K;
    K << 1.0 / std::sqrt(w), 0.0, cx, 0.0, 1.0 / std::sqrt(w), cy, 0.0, 0.0, 1.0;
    const auto estimated = poseForIntrinsics(camera, H, K);
    if (estimated && (!best || estimated->rms_px < best->rms_px)) best = estimated;
  } else if (!best) {
    // An affine H (a camera straight down): its focal length is not in H;
    // any f gives the same image of the floor, so take the image diagonal.
    Eigen::Matrix3d K;
    const double f = std::hypot(camera.width_px, camera.height_px);
    K << f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0;
    best = poseForIntrinsics(camera, H, K);
  }
  if (!best) {
    throw ParamError(fields::pathOf(&CameraModel::H_image_floor),
                     "a homography of a pinhole camera above the floor (z up)",
                     "a mirrored floor or no positive focal length");
  }
  return *best;
}

}  // namespace quadtrack::vision
