// The closed loop's ceiling camera: frames re-rendered in windows are the
// full render, and the detector finds the robot and a moving obstacle where
// the simulation put them.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <random>

#include "quadtrack/common/geometry.hpp"
#include "quadtrack/common/random.hpp"
#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/loop/pose_filter.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/render.hpp"
#include "quadtrack/vision/vision_config.hpp"

using namespace quadtrack;
using namespace quadtrack::loop;

namespace {
const std::string kCamera = std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/ceiling_camera.yaml";
constexpr double kPositionTol_m = 0.003;
constexpr double kHeadingTol_rad = 0.005;  // the detector's worst is 0.9 mrad (0.05 deg)
constexpr int kTrials = 20;
}  // namespace

TEST_CASE("a frame drawn in windows around what moves is the full render of the scene") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  const vision::Palette palette = vision::defaultPalette();
  const std::vector<CircleObstacle> obstacles = {{Eigen::Vector2d(1, 3), 0.25}, {Eigen::Vector2d(4, 3.8), 0.25}};
  const std::vector<MovingDisc> moving = {{Eigen::Vector2d(3, 3), Eigen::Vector2d(0.1, 0.05), 0.2}};
  CeilingCameraParams params;
  params.noise_sigma = 0.0;
  CeilingCamera cam(camera, palette, obstacles, Eigen::Vector2d(8, 8), moving, params);
  const Eigen::Vector2d robot(3.6, 3.55);  // touching the moving obstacle at t = 2 s, and near a fixed one
  const double heading = 2.5;
  cam.capture(0.0, Eigen::Vector2d(2, 2), 0.0, Eigen::Vector2d(2, 2), 0.0, {moving[0].at(0)});
  cam.capture(2.0, robot, heading, robot, heading, {moving[0].at(2.0)});
  const cv::Mat windows = cam.lastImage();

  std::vector<vision::SceneDisc> discs;
  const vision::Bgr red = vision::classColor(palette.classes[0]), green = vision::classColor(palette.classes[1]);
  for (const auto& o : obstacles) discs.push_back({o.center_W, o.radius_m, red});
  discs.push_back({Eigen::Vector2d(8, 8), params.goal_marker_radius_m, green});
  discs.push_back({moving[0].at(2.0), 0.2, red});
  for (const vision::SceneDisc& d : vision::robotMarkerScene(robot, heading, palette, params.robot_marker_radius_m).discs)
    discs.push_back(d);
  vision::RenderParams rp;
  rp.noise_sigma = 0.0;
  rp.lighting = 0.0;
  rp.blur_px = params.blur_px;
  const cv::Mat full = vision::renderScene(camera, discs, rp);
  cv::Mat diff;
  cv::absdiff(windows, full, diff);
  double worst = 0.0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  CHECK(worst <= 1.0);  // rounding of the blur at most
}

TEST_CASE("with 2 grey levels of noise the robot is found within 3 mm wherever it stands") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  CeilingCamera cam(camera, vision::defaultPalette(), {}, Eigen::Vector2d(8, 8), {}, CeilingCameraParams{});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> where(0.5, 8.5), off(-0.05, 0.05);
  for (int k = 0; k < kTrials; ++k) {
    const Eigen::Vector2d truth = drawVector<2>(where, rng);
    if (!cam.sees(truth, 40)) continue;
    const FrameMeasurement m = cam.capture(0.0, truth, 0.0, truth + drawVector<2>(off, rng), 0.0, {});
    REQUIRE(m.robot_seen);
    CHECK((m.robot_W_m - truth).norm() < kPositionTol_m);
    CHECK(m.robot_sigma_m > 0.0);
    CHECK(m.robot_sigma_m < kPositionTol_m);
  }
}

TEST_CASE("the filter on camera frames of a walking robot tracks it within the camera's precision") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  CeilingCamera cam(camera, vision::defaultPalette(), {}, Eigen::Vector2d(8, 8), {}, CeilingCameraParams{});
  // The body walks along its +x at heading 0.3 rad, the odometry 10 % short (slip).
  const double heading = 0.3;
  PoseFilter filter(PoseFilter::Pose(2, 2, 0.25));
  Eigen::Vector2d p(2, 2);
  const Eigen::Vector2d d_B(0.002, 0.0);
  for (int k = 0; k < 150; ++k) {
    p += 0.9 * d_B.x() * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    filter.predict(d_B);
    const FrameMeasurement m = cam.capture(k / 30.0, p, heading, filter.pose().head<2>(), filter.pose()(2), {});
    REQUIRE(m.robot_seen);
    filter.updatePosition(m.robot_W_m, m.robot_sigma_m);
  }
  CHECK((filter.pose().head<2>() - p).norm() < kPositionTol_m);
  CHECK(std::abs(filter.pose()(2) - heading) < 0.05);
}

TEST_CASE("a moving obstacle is seen where it is at each frame") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  const std::vector<MovingDisc> moving = {{Eigen::Vector2d(3, 5), Eigen::Vector2d(0.2, -0.1), 0.2}};
  CeilingCamera cam(camera, vision::defaultPalette(), {}, Eigen::Vector2d(8, 8), moving, CeilingCameraParams{});
  for (double t : {0.0, 1.0, 5.0}) {
    const FrameMeasurement m = cam.capture(t, Eigen::Vector2d(1, 1), 0.0, Eigen::Vector2d(1, 1), 0.0,
                                           {moving[0].at(t) + Eigen::Vector2d(0.05, 0.0)});
    REQUIRE(m.moving_seen.size() == 1);
    CHECK(m.moving_seen[0]);
    CHECK((m.moving_W_m[0] - moving[0].at(t)).norm() < kPositionTol_m);
  }
}

TEST_CASE("with a heading disc in the palette a frame measures the body's heading wherever it stands and turns") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  CeilingCamera cam(camera, vision::defaultPalette(), {}, Eigen::Vector2d(8, 8), {}, CeilingCameraParams{});
  REQUIRE(cam.measuresHeading());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> where(0.5, 8.0), turn(-M_PI, M_PI), off(-0.05, 0.05);
  int measured = 0;
  for (int k = 0; k < kTrials; ++k) {
    const Eigen::Vector2d truth = drawVector<2>(where, rng);
    const double heading = turn(rng);
    if (!cam.sees(truth, 80)) continue;
    // The heading's error before the position's, as gcc's right-to-left
    // arguments drew them (common/random.hpp).
    const double heading_error_rad = off(rng);
    const Eigen::Vector2d position_error_m = drawVector<2>(off, rng);
    const FrameMeasurement m =
        cam.capture(0.0, truth, heading, truth + position_error_m, heading + heading_error_rad, {});
    REQUIRE(m.robot_seen);
    REQUIRE(m.heading_seen);
    ++measured;
    CHECK((m.robot_W_m - truth).norm() < kPositionTol_m);
    CHECK(std::abs(wrapAngle(m.robot_heading_rad - heading)) < kHeadingTol_rad);
    CHECK(m.robot_heading_sigma_rad > 0.0);
    CHECK(m.robot_heading_sigma_rad < kHeadingTol_rad);
  }
  CHECK(measured >= kTrials / 2);
}

TEST_CASE("with a robot disc only (no heading class) a frame measures the position and no heading") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  vision::Palette palette = vision::defaultPalette();
  palette.classes.erase(std::remove_if(palette.classes.begin(), palette.classes.end(),
                                       [](const vision::ColorClass& c) { return c.role == vision::Role::kHeading; }),
                        palette.classes.end());
  CeilingCamera cam(camera, palette, {}, Eigen::Vector2d(8, 8), {}, CeilingCameraParams{});
  CHECK_FALSE(cam.measuresHeading());
  const FrameMeasurement m = cam.capture(0.0, Eigen::Vector2d(2, 2), 0.7, Eigen::Vector2d(2, 2), 0.7, {});
  CHECK(m.robot_seen);
  CHECK_FALSE(m.heading_seen);
  CHECK((m.robot_W_m - Eigen::Vector2d(2, 2)).norm() < kPositionTol_m);
}

TEST_CASE("an ArUco marker on the robot gives its heading in the tracking window") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  const vision::Palette palette = vision::loadPalette(std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/palette_aruco.yaml");
  CeilingCamera cam(camera, palette, {}, Eigen::Vector2d(8, 8), {}, CeilingCameraParams{});
  REQUIRE(cam.measuresHeading());
  for (double heading : {-2.5, 0.0, 1.2}) {
    const Eigen::Vector2d truth(2.0, 2.5);
    const FrameMeasurement m = cam.capture(0.0, truth, heading, truth + Eigen::Vector2d(0.03, -0.02), heading - 0.05, {});
    REQUIRE(m.heading_seen);
    CHECK((m.robot_W_m - truth).norm() < kPositionTol_m);
    CHECK(std::abs(wrapAngle(m.robot_heading_rad - heading)) < kHeadingTol_rad);
  }
}

TEST_CASE("an obstacle smaller than the camera draws it is detected at the drawn size, and named by obstaclesDrawnLarger") {
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  const vision::Palette palette = vision::defaultPalette();
  CeilingCameraParams params;
  params.noise_sigma = 0.0;
  const std::vector<CircleObstacle> obstacles = {{Eigen::Vector2d(2, 2), 0.03}, {Eigen::Vector2d(5, 5), 0.25}};
  CeilingCamera cam(camera, palette, obstacles, Eigen::Vector2d(8, 8), {}, params);
  const vision::DetectionResult d = vision::detectObjects(cam.render(0.0, Eigen::Vector2d(4, 1), 0.0), palette, &camera);
  std::vector<double> seen_m;
  for (const vision::DetectedObject& o : d.objects)
    if (o.role == vision::Role::kObstacle && o.world) seen_m.push_back(o.world->radius_m);
  std::sort(seen_m.begin(), seen_m.end());
  REQUIRE(seen_m.size() == 2);
  CHECK(seen_m[0] == doctest::Approx(params.goal_marker_radius_m).epsilon(0.05));  // not 0.03 m
  CHECK(seen_m[1] == doctest::Approx(0.25).epsilon(0.05));
  const std::vector<std::string> named = obstaclesDrawnLarger(obstacles, params);
  REQUIRE(named.size() == 1);
  CHECK(named[0] ==
        "obstacles[0] at (2, 2) m has radius 0.03 m; the camera draws it with radius 0.1 m, so a detector "
        "sees (and serve plans around) the larger disc");
}
