#pragma once
// Pictures of what the vision step found, drawn over the camera image.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/detect.hpp"

namespace quadtrack::vision {

/// The image with each object's circle (its floor circle projected back when
/// there is a camera, so the outline follows the perspective), centre, and a
/// label (class, radius, floor position, "partial", "split"); obstacles in
/// yellow, the goal in magenta, the robot in cyan.
cv::Mat drawDetections(const cv::Mat& bgr, const DetectionResult& result,
                       const CameraModel* camera);

/// drawDetections plus a floor path (m) projected into the image, with the
/// positions after each crab step as dots.
cv::Mat drawPlan(const cv::Mat& bgr, const DetectionResult& result, const CameraModel& camera,
                 const std::vector<Eigen::Vector2d>& path_W,
                 const std::vector<Eigen::Vector2d>& step_ends_W);

}  // namespace quadtrack::vision
