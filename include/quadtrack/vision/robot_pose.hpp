#pragma once
// The robot's pose (position and heading) from its marker in the ceiling
// camera (docs/commands/vision.md), for the planner's start and the closed loop's filter.
//
// Two markers, chosen by the palette's robot_marker:
//  - discs: the robot-class disc at the body centre and a heading-class disc
//    heading_offset_m ahead along the body's +x axis; the pose is the robot
//    disc's centre and the direction from it to the heading disc's.
//  - aruco: an OpenCV ArUco marker (dictionary, id, side); its four corners
//    (cv::aruco::detectMarkers, sub-pixel refined) are mapped to the floor
//    through the camera's lens and H, and the marker square is fitted to them
//    (2-D Procrustes: rotation and translation).
// Both markers are taken to lie in the floor plane of the camera's H (for a
// marker on the robot's back, calibrate H at the marker's height).
//
// Frames and units: with a camera, position p_W [m] on the floor and heading
// [rad] of the body's +x axis from W's +x, counter-clockwise, in (-pi, pi];
// without one, the pixel (u, v) and the image angle atan2(dv, du) (clockwise
// on screen, as v points down).

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <string>

#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::vision {

struct DetectionResult;

struct RobotPose {
  enum class Status {
    kFound,
    kNotInView,  // no complete marker (message says what is missing)
    kAmbiguous,  // more than one robot marker (message says which and where)
  };
  Status status = Status::kNotInView;
  std::string message;  // "discs 'blue' + 'yellow' at ...", or why there is no pose
  MarkerKind marker = MarkerKind::kDiscs;
  bool on_floor = false;  // true: floor metres and floor angle; false: pixels and image angle

  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // body centre: p_W [m] or pixel [px]
  double heading_rad = 0.0;                            // body +x, in (-pi, pi]
  // One standard deviation from the fit (per axis for the position), for the
  // closed loop's filter: for discs from the circle fits' residuals (centre
  // sigma = rms sqrt(2 / edge points)); for ArUco from the corner residuals
  // of the square fit.
  double position_std = 0.0;  // [m] or [px]
  double heading_std_rad = 0.0;

  bool found() const { return status == Status::kFound; }
};

/// "found", "not in view", "ambiguous".
const char* poseStatusName(RobotPose::Status status);

/// The robot's pose from the palette's robot marker: for discs from
/// `detections`' robot and heading objects (the image is not read again), for
/// ArUco from `bgr`. With a camera, `bgr` has the camera's size (as for
/// detectObjects, which calls this and stores the pose in its result).
/// Never throws for what the image shows: two markers are Status::kAmbiguous
/// (the CLI reports it as bad input). Throws ParamError for an invalid palette.
RobotPose estimateRobotPose(const cv::Mat& bgr, const DetectionResult& detections,
                            const Palette& palette, const CameraModel* camera);

}  // namespace quadtrack::vision
