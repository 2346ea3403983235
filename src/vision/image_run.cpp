#include "quadtrack/vision/image_run.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/overlay.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "quadtrack/vision/vision_json.hpp"

namespace quadtrack::vision {

namespace {

constexpr double kStepDotSpacingPx = 8.0;  // crab-step dots closer than this are not drawn

std::string pixelText(const DetectedObject& o) {
  std::ostringstream s;
  s.precision(4);
  s << "'" << o.name << "' at pixel (" << o.center_px.x() << ", " << o.center_px.y() << ")";
  return s.str();
}

const DetectedObject& onlyOne(const DetectionResult& d, Role role) {
  std::vector<const DetectedObject*> found;
  for (const DetectedObject& o : d.objects) {
    if (o.role == role) found.push_back(&o);
  }
  const std::string expected =
      std::string("exactly one object of role '") + roleName(role) + "' in the image";
  if (found.empty()) throw ParamError(roleName(role), expected, "none");
  if (found.size() > 1) {
    std::string list;
    for (const DetectedObject* o : found) list += (list.empty() ? "" : " and ") + pixelText(*o);
    throw ParamError(roleName(role), expected, std::to_string(found.size()) + ": " + list);
  }
  return *found.front();
}

std::string encodePng(const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error("cannot encode a PNG image");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

void checkImageSize(const cv::Mat& image, const std::string& image_path, const CameraModel& camera,
                    const std::string& camera_path) {
  if (image.cols == camera.width_px && image.rows == camera.height_px) return;
  throw io::InputError(
      camera_path, fields::pathOf(&CameraModel::width_px),
      "the size of " + image_path + ", [" + std::to_string(image.cols) + ", " +
          std::to_string(image.rows) + "]",
      "[" + std::to_string(camera.width_px) + ", " + std::to_string(camera.height_px) + "]");
}

Scenario scenarioFromDetections(const DetectionResult& detections, Scenario base) {
  for (std::size_t i = 0; i < detections.objects.size(); ++i) {
    if (detections.objects[i].role == Role::kUnknown) continue;  // not part of the world
    if (!detections.objects[i].world) {
      throw ParamError("objects[" + std::to_string(i) + "]", "an object on the floor",
                       pixelText(detections.objects[i]) + ", which does not see the floor");
    }
  }
  if (detections.robot.status == RobotPose::Status::kAmbiguous) {
    throw ParamError("robot", "one robot marker in the image", detections.robot.message);
  }
  if (detections.robot.found() && detections.robot.on_floor) {
    base.start_W = detections.robot.position;
  } else {
    base.start_W = onlyOne(detections, Role::kRobot).world->center_W;
  }
  base.goal_W = onlyOne(detections, Role::kGoal).world->center_W;
  base.obstacles.clear();
  for (const DetectedObject& o : detections.objects) {
    if (o.role == Role::kObstacle) base.obstacles.push_back({o.world->center_W, o.world->radius_m});
  }
  validate(base);
  return base;
}

ImageWorld loadImageWorld(const std::string& image_path, const std::string& camera_path,
                          const std::string& palette_path, const Scenario& base) {
  ImageWorld w;
  w.image_path = image_path;
  w.camera_path = camera_path;
  w.palette_source = palette_path.empty() ? "built-in default palette" : palette_path;
  w.camera = loadCamera(camera_path);
  w.palette = palette_path.empty() ? defaultPalette() : loadPalette(palette_path);
  w.image = readColorImage(image_path);
  checkImageSize(w.image, image_path, w.camera, camera_path);
  w.detections = detectObjects(w.image, w.palette, &w.camera);
  w.scenario = io::withFile(image_path, [&] { return scenarioFromDetections(w.detections, base); });
  return w;
}

std::string worldSource(const ImageWorld& world) {
  return "image " + world.image_path + " (camera " + world.camera_path + ", palette " +
         world.palette_source + ")";
}

std::string worldLine(const ImageWorld& world) {
  const Scenario& s = world.scenario;
  std::ostringstream out;
  out << "image: " << s.obstacles.size() << (s.obstacles.size() == 1 ? " obstacle" : " obstacles")
      << ", start (robot) (" << s.start_W.x() << ", "
      << s.start_W.y() << "), goal (" << s.goal_W.x() << ", " << s.goal_W.y() << ") m on the floor";
  return out.str();
}

std::vector<std::pair<std::string, std::string>> imageRunFiles(
    const ImageWorld& world, const std::vector<Eigen::Vector2d>& path_W,
    const std::vector<CrabStep>& steps) {
  std::vector<Eigen::Vector2d> dots;
  Eigen::Vector2d last_px(INFINITY, INFINITY);
  for (const CrabStep& s : steps) {
    const auto px = floorToPixel(world.camera, s.end_W);
    if (px && (*px - last_px).norm() >= kStepDotSpacingPx) {
      dots.push_back(s.end_W);
      last_px = *px;
    }
  }
  const std::vector<std::string>& names = imageRunFileNames();
  return {
      {names[0], encodePng(drawDetections(world.image, world.detections, &world.camera))},
      {names[1], encodePng(drawPlan(world.image, world.detections, world.camera, path_W, dots))},
      {names[2], detectionJson(world.detections).dump(2) + "\n"},
      {names[3], io::toYaml(world.scenario)},
  };
}

const std::vector<std::string>& imageRunFileNames() {
  static const std::vector<std::string> names = {"overlay.png", "plan_overlay.png",
                                                 "detections.json", "detected_scenario.yaml"};
  return names;
}

namespace {

template <typename Archive>
void describeImageRun(Archive& a, const ImageWorld& world) {
  using outputs::field;
  a(field("image", world.image_path).doc("the ceiling camera's image"));
  a(field("camera", world.camera_path).doc("the camera file"));
  a(field("palette", world.palette_source).doc("the palette file or built-in name"));
  a(outputs::embedded("detections", "detect.schema.json", [&] { return detectionJson(world.detections); }));
}

}  // namespace

nlohmann::json imageRunSummary(const ImageWorld& world) {
  return io::outputJson([&](auto& a) { describeImageRun(a, world); });
}

io::OutputSection imageRunSection() {
  const ImageWorld world;
  return io::outputSection("run --image: the image, the camera and what it saw",
                           [&](io::OutputSchema& a) { describeImageRun(a, world); });
}

}  // namespace quadtrack::vision
