#pragma once
// Windows of the camera's image (docs/commands/vision.md): the detector and
// the renderer work on the part of a frame around a prediction, with a camera
// model of that part alone.

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include "quadtrack/vision/camera.hpp"

namespace quadtrack::vision {

/// Blur and anti-aliasing reach this far into a window's edge [px]: a window
/// is searched or rendered this much larger than the part it is about.
constexpr int kWindowEdgePx = 4;

/// The camera seeing only `window` of the image: the same floor, the pixel
/// origin moved to the window's corner (homography and lens centre shifted).
CameraModel windowCamera(const CameraModel& camera, const cv::Rect& window);

/// The image window around the floor disc (centre_W, radius_m): the box of 16
/// points of its rim, grown by kWindowEdgePx and clipped to the image; empty
/// where none of the rim is in front of the camera.
cv::Rect windowAroundDisc(const CameraModel& camera, const Eigen::Vector2d& centre_W, double radius_m);

}  // namespace quadtrack::vision
