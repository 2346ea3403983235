#include "quadtrack/vision/camera_window.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quadtrack::vision {

CameraModel windowCamera(const CameraModel& camera, const cv::Rect& window) {
  CameraModel c = camera;
  c.width_px = window.width;
  c.height_px = window.height;
  Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
  shift(0, 2) = -window.x;
  shift(1, 2) = -window.y;
  c.H_image_floor = shift * camera.H_image_floor;
  if (c.lens) {
    c.lens->K(0, 2) -= window.x;
    c.lens->K(1, 2) -= window.y;
  }
  return c;
}

cv::Rect windowAroundDisc(const CameraModel& camera, const Eigen::Vector2d& centre_W, double radius_m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double u0 = kInf, v0 = kInf, u1 = -kInf, v1 = -kInf;
  for (int k = 0; k < 16; ++k) {
    const double a = 2 * M_PI * k / 16;
    const auto px = floorToPixel(camera, centre_W + radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
    if (!px) continue;
    u0 = std::min(u0, px->x()), v0 = std::min(v0, px->y());
    u1 = std::max(u1, px->x()), v1 = std::max(v1, px->y());
  }
  if (u1 < u0) return cv::Rect();
  const cv::Rect box(static_cast<int>(std::floor(u0)) - kWindowEdgePx,
                     static_cast<int>(std::floor(v0)) - kWindowEdgePx,
                     static_cast<int>(std::ceil(u1 - u0)) + 2 * kWindowEdgePx + 1,
                     static_cast<int>(std::ceil(v1 - v0)) + 2 * kWindowEdgePx + 1);
  return box & cv::Rect(0, 0, camera.width_px, camera.height_px);
}

}  // namespace quadtrack::vision
