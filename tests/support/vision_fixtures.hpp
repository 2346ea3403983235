#pragma once
// Cameras and worlds for the vision tests: pinhole cameras looking down at the
// arena from a random pose, and random sets of discs that they see whole.

#include <Eigen/Geometry>
#include <random>
#include <string>
#include <vector>

#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/render.hpp"

namespace quadtrack::test {

inline const std::string kVisionData = std::string(QUADTRACK_TEST_DATA_DIR) + "/vision";

/// The orientation of a camera at p_W_camera looking at look_at_W on the floor
/// with the image's up (-v) towards the horizontal direction yaw_rad (from +x).
inline Eigen::Matrix3d lookAt(const Eigen::Vector3d& p_W_camera, const Eigen::Vector3d& look_at_W,
                              double yaw_rad) {
  const Eigen::Vector3d forward = (look_at_W - p_W_camera).normalized();
  const Eigen::Vector3d up(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Eigen::Vector3d right = forward.cross(up).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R_CW;
  R_CW.row(0) = right.transpose();
  R_CW.row(1) = down.transpose();
  R_CW.row(2) = forward.transpose();
  return R_CW;
}

struct PinholeSetup {
  Eigen::Matrix3d K;
  Eigen::Matrix3d R_CW;
  Eigen::Vector3d p_W_camera;
};

/// A camera of width x height looking at the arena's centre (5, 5) from
/// `height_m` above the floor, tilted by `tilt_rad` from the vertical towards
/// the horizontal direction `yaw_rad` (the far side is at the image's top).
inline vision::CameraModel ceilingCamera(int width, int height, double f_px, double height_m,
                                         double tilt_rad, double yaw_rad,
                                         PinholeSetup* setup = nullptr) {
  const Eigen::Vector3d target(5.0, 5.0, 0.0);
  const Eigen::Vector3d p(target.x() - height_m * std::tan(tilt_rad) * std::cos(yaw_rad),
                          target.y() - height_m * std::tan(tilt_rad) * std::sin(yaw_rad), height_m);
  Eigen::Matrix3d K;
  K << f_px, 0.0, 0.5 * (width - 1), 0.0, f_px, 0.5 * (height - 1), 0.0, 0.0, 1.0;
  const Eigen::Matrix3d R_CW = lookAt(p, target, yaw_rad);
  vision::CameraModel c;
  c.width_px = width;
  c.height_px = height;
  c.H_image_floor =
      vision::normalizedHomography(vision::floorHomography(K, R_CW, p), width, height);
  if (setup) *setup = {K, R_CW, p};
  return c;
}

/// A random camera over the arena: tilt up to 25 degrees, any yaw, 7-9 m up.
inline vision::CameraModel randomCeilingCamera(std::mt19937& rng, int width = 1280,
                                               int height = 960) {
  std::uniform_real_distribution<double> tilt(0.0, 0.44), yaw(-M_PI, M_PI), up(7.0, 9.0),
      focal(950.0, 1150.0);
  // Drawn last argument first, as gcc's right-to-left arguments did (common/random.hpp).
  const double yaw_rad = yaw(rng);
  const double tilt_rad = tilt(rng);
  const double up_m = up(rng);
  const double focal_px = focal(rng);
  return ceilingCamera(width, height, focal_px, up_m, tilt_rad, yaw_rad);
}

/// Random discs the camera sees whole (centres at least `margin_px` inside the
/// image and their rims too), apart from each other by at least 0.1 m.
inline std::vector<vision::SceneDisc> randomDiscs(std::mt19937& rng,
                                                  const vision::CameraModel& camera,
                                                  const std::vector<vision::Bgr>& colors,
                                                  double r_min_m, double r_max_m,
                                                  double margin_px = 60.0) {
  std::uniform_real_distribution<double> u(margin_px, camera.width_px - 1 - margin_px),
      v(margin_px, camera.height_px - 1 - margin_px), radius(r_min_m, r_max_m);
  std::vector<vision::SceneDisc> discs;
  for (const vision::Bgr& color : colors) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double v_px = v(rng);  // before u, as gcc's right-to-left arguments did
      const double u_px = u(rng);
      const auto c = vision::pixelToFloor(camera, Eigen::Vector2d(u_px, v_px));
      if (!c) continue;
      const double r = radius(rng);
      bool ok = true;
      for (const vision::SceneDisc& d : discs)
        ok = ok && (d.center_W - *c).norm() > d.radius_m + r + 0.1;
      for (int k = 0; k < 16 && ok; ++k) {
        const double a = 2.0 * M_PI * k / 16;
        const auto p =
            vision::floorToPixel(camera, *c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
        ok = p && p->x() > 5 && p->y() > 5 && p->x() < camera.width_px - 6 &&
             p->y() < camera.height_px - 6;
      }
      if (!ok) continue;
      discs.push_back({*c, r, color});
      break;
    }
  }
  return discs;
}

}  // namespace quadtrack::test
