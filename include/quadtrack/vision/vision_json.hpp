#pragma once
// JSON objects of the vision commands (README "quadtrack detect", "quadtrack
// calibrate camera").

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/io/output_json.hpp"

#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/vision/detect.hpp"

namespace quadtrack::vision {

/// {"image": {"width", "height"}, "objects": [{"name", "role", "partial", "split", "circular",
///  "pixel": {"center", "radius", "area", "fit_rms", "edge_points"},
///  "color": {"hue", "saturation", "value"}, "world": {"center", "radius", "fit_rms"}}]}
/// ("world" only with a camera), "robot": robotPoseJson.
nlohmann::json detectionJson(const DetectionResult& result);

/// {"position": [x, y], "heading", "position_std", "heading_std", "marker":
/// "discs"|"aruco", "frame": "floor"|"image"} (metres and floor radians with a
/// camera, pixels and image radians without), or null when not found.
nlohmann::json robotPoseJson(const RobotPose& pose);

/// {"source", "points", "inliers", "outliers", "rms_px", "max_px", "opencv_rms_px",
///  "opencv_max_px", "H_image_floor", "H_stddev", "sigma_px", "floor_sigma_m",
///  "image_size", "ceres": {...}} and, with a lens, "K", "distortion" (and, for
///  several views, "views", "intrinsics_rms_px"; for the single-view radial fit,
///  "distortion_stddev").
nlohmann::json calibrationJson(const CameraCalibration& calibration, const std::string& source);

/// vision's outputs: detect, calibrate-camera.
std::vector<io::OutputFormat> outputFormats();

}  // namespace quadtrack::vision
