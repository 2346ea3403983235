#pragma once
// MuJoCo's own renderer, offscreen and headless: an OpenGL context from EGL
// (Mesa's surfaceless platform, software llvmpipe when there is no GPU), no
// display or window. Frames of recorded simulation states, for the walk's
// animation.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "quadtrack/physics/model.hpp"

namespace quadtrack::physics {

/// An RGB image, rows top to bottom, 3 bytes per pixel.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

/// How the camera looks at the robot: it follows the body from behind and above.
struct ViewParams {
  int width = 640, height = 480;    // [px], at most the model's 1280 x 960 offscreen buffer
  double distance_m = 0.8;          // from the body
  double azimuth_deg = 135.0;       // MuJoCo's azimuth about W's z axis
  double elevation_deg = -35.0;     // below the horizon: looking down
};

class OffscreenRenderer {
 public:
  /// Creates the EGL context and MuJoCo's rendering context for the robot's
  /// model. Throws std::runtime_error naming what failed (no EGL display, no
  /// OpenGL context) when offscreen rendering cannot work on this machine.
  OffscreenRenderer(const PhysicsRobot& robot, const ViewParams& view = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// The robot at a recorded state (MuJoCo's qpos: body position, quaternion,
  /// then the joints in model order).
  RgbImage render(const std::vector<double>& qpos);

  /// "EGL x.y, <OpenGL renderer>", for the summary.
  const std::string& description() const { return description_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace quadtrack::physics
