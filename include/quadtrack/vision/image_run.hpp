#pragma once
// `quadtrack run --image`: the world the planner gets from the ceiling camera
// (start = the robot marker, goal = the goal marker, obstacles with their floor
// radii), and the files the run writes besides the core's.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::io {
struct OutputSection;  // output_json.hpp
}  // namespace quadtrack::io

namespace quadtrack::vision {

/// Throws io::InputError (the camera file, key "camera.image_size") unless
/// the image has the camera's size.
void checkImageSize(const cv::Mat& image, const std::string& image_path, const CameraModel& camera,
                    const std::string& camera_path);

/// `base` with start, goal and obstacles replaced by the detections (which
/// need floor circles). Throws ParamError ("goal", "robot") unless there is
/// exactly one goal and one robot, ("objects[i]") for an object whose centre
/// does not see the floor, and validate(Scenario)'s errors.
Scenario scenarioFromDetections(const DetectionResult& detections, Scenario base);

struct ImageWorld {
  std::string image_path, camera_path, palette_source;
  cv::Mat image;
  CameraModel camera;
  Palette palette;
  DetectionResult detections;
  Scenario scenario;
};

/// Reads the image, camera and palette (empty path: the built-in palette),
/// detects, and builds the scenario; input errors name the file they concern.
ImageWorld loadImageWorld(const std::string& image_path, const std::string& camera_path,
                          const std::string& palette_path, const Scenario& base);

/// "image IMG (camera C.yaml, palette P)": where the world came from.
std::string worldSource(const ImageWorld& world);
/// "image: N obstacles, start (robot) (x, y), goal (x, y) m on the floor".
std::string worldLine(const ImageWorld& world);

/// The names imageRunFiles writes, in its order.
const std::vector<std::string>& imageRunFileNames();

/// (name, content) of overlay.png (the detections), plan_overlay.png (the path
/// and crab steps projected into the image), detections.json and
/// detected_scenario.yaml (the world, for `quadtrack run --scenario`).
std::vector<std::pair<std::string, std::string>> imageRunFiles(
    const ImageWorld& world, const std::vector<Eigen::Vector2d>& path_W,
    const std::vector<CrabStep>& steps);

/// summary.json's "vision" section: {"image", "camera", "palette", "detections"}.
nlohmann::json imageRunSummary(const ImageWorld& world);
/// Its description (run's `vision` section: its schema and keys).
io::OutputSection imageRunSection();

}  // namespace quadtrack::vision
