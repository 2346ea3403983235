#pragma once
// The ceiling camera as a map between the floor and the image (docs/commands/vision.md).
// Frames: W = floor (world) frame, metres; image pixels (u right, v down),
// pixel centres at integer coordinates as OpenCV has them.
//
// pixel = distort(pi(H_image_floor * [x, y, 1]^T)): the floor homography takes
// floor metres to ideal (undistorted) pixels; the optional lens term is
// OpenCV's model (k1, k2, p1, p2, k3) in the coordinates normalised by K, so
// the output of cv::calibrateCamera can be used unchanged.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>

#include "quadtrack/common/fields.hpp"

namespace quadtrack::vision {

/// The camera file's one top-level key, and the key of errors about the camera as a whole.
inline constexpr const char kCameraSection[] = "camera";

/// An image's pixels at most (25 megapixels: vision/image_io.hpp's limit).
constexpr std::int64_t kMaxCameraPixels = 25'000'000;

/// OpenCV's radial-tangential lens model.
struct LensDistortion {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], px
  std::array<double, 5> coeffs{};                   // k1, k2, p1, p2, k3 (OpenCV order)

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using L = LensDistortion;
    a(field("K", &L::K).unit("px").square().doc("intrinsics [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]"));
    a(field("distortion", &L::coeffs).sizes({2, 4, 5})
          .expect("[k1, k2], [k1, k2, p1, p2] or [k1, k2, p1, p2, k3]")
          .doc("OpenCV's k1, k2[, p1, p2[, k3]] (the rest 0)"));
  }
};

struct CameraModel {
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d H_image_floor = Eigen::Matrix3d::Identity();  // floor m -> ideal pixels
  std::optional<LensDistortion> lens;

  /// The camera file (docs/formats.md#camera); validate() checks what the
  /// fields cannot alone (25 megapixels in all, H invertible, K's form).
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using C = CameraModel;
    a(fields::group<C>(kCameraSection, "the ceiling camera",
                       fields::pair("image_size", &C::width_px, &C::height_px)
                           .in(1, static_cast<double>(kMaxCameraPixels))
                           .expect("[width, height] in pixels, each >= 1, at most 25 megapixels in all")
                           .unit("px").doc("[width, height]"),
                       field("H_image_floor", &C::H_image_floor).square()
                           .doc("floor (x, y, 1) [m] to ideal pixels"),
                       fields::optionalFlatten(&C::lens, "the lens: K and distortion come together"))
          .block());
  }
};

/// Throws ParamError (keys "camera.image_size", "camera.H_image_floor",
/// "camera.K", "camera.distortion") for a non-positive size, a non-finite or
/// singular H, an H whose horizon passes through the image centre (so the
/// sign rule of normalizedHomography has nothing to go by), or a K that is not
/// [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0.
void validate(const CameraModel& camera);

/// H scaled so that H(2, 2) = 1 when that entry is not ~0, and with the sign for
/// which the floor seen at the image centre has a positive homogeneous scale
/// (so that "in front of the camera" is w > 0). Throws ParamError when singular.
Eigen::Matrix3d normalizedHomography(const Eigen::Matrix3d& H_image_floor, int width_px,
                                     int height_px);

/// The floor homography of a pinhole camera with intrinsics K at position
/// p_W_camera (m) and orientation R_CW (floor -> camera axes; camera z looks
/// along the optical axis): H = K [r1 r2 -R_CW p_W_camera].
Eigen::Matrix3d floorHomography(const Eigen::Matrix3d& K, const Eigen::Matrix3d& R_CW,
                                const Eigen::Vector3d& p_W_camera);

/// The pinhole camera behind a floor homography: intrinsics K (the lens' K,
/// or without a lens square pixels with the principal point at the image
/// centre and the focal length that makes H's columns most nearly orthogonal
/// and of one length), orientation R_CW (floor -> camera axes, z along the
/// optical axis) and position p_W_camera [m], so that H ~ K [r1 r2 -R_CW p].
/// An H that no pinhole gives exactly gets the nearest rotation; `rms_px` is
/// how far K [r1 r2 t] then maps the floor seen by the image from H (at 25
/// points over the image), 0 for an H made by floorHomography.
struct PinholePose {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_CW = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_W_camera = Eigen::Vector3d::Zero();
  double rms_px = 0.0;
};

/// Throws ParamError ("camera.H_image_floor") when H has no pinhole behind
/// it with a camera above the floor (a mirrored floor, or no positive focal length).
PinholePose pinholePose(const CameraModel& camera);

/// OpenCV's distortion of normalised coordinates (x, y) = ((u - cx)/fx, (v - cy)/fy).
/// Templated so that Ceres' Jets differentiate it.
template <typename T>
void distortNormalized(const T* c, const T& x, const T& y, T* x_d, T* y_d) {
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + r2 * (c[0] + r2 * (c[1] + r2 * c[4]));
  *x_d = x * radial + T(2.0) * c[2] * x * y + c[3] * (r2 + T(2.0) * x * x);
  *y_d = y * radial + c[2] * (r2 + T(2.0) * y * y) + T(2.0) * c[3] * x * y;
}

/// d(x_d, y_d)/d(x, y) of distortNormalized, analytic.
Eigen::Matrix2d distortionJacobian(const std::array<double, 5>& c, const Eigen::Vector2d& xy);

/// Ideal pixel -> observed pixel (identity without a lens term).
Eigen::Vector2d distortPixel(const CameraModel& camera, const Eigen::Vector2d& ideal_px);
/// Observed pixel -> ideal pixel by Newton's method on distortNormalized.
/// Empty where the lens model has no unique inverse (beyond its fold).
std::optional<Eigen::Vector2d> undistortPixel(const CameraModel& camera,
                                              const Eigen::Vector2d& observed_px);

/// Floor point -> observed pixel; empty when the point is behind the camera.
std::optional<Eigen::Vector2d> floorToPixel(const CameraModel& camera, const Eigen::Vector2d& p_W);
/// Observed pixel -> floor point; empty when the pixel does not see the floor
/// (above the horizon, or beyond the lens model's fold).
std::optional<Eigen::Vector2d> pixelToFloor(const CameraModel& camera,
                                            const Eigen::Vector2d& pixel);

}  // namespace quadtrack::vision
