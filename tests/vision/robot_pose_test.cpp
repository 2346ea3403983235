#include "quadtrack/vision/robot_pose.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/render.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

// The pose tolerances (docs/commands/vision.md, "The robot's pose") at 2 grey levels of noise under strong shading.
constexpr double kPositionToleranceM = 0.003;
constexpr double kHeadingToleranceRad = 0.5 * M_PI / 180.0;
constexpr int kHeadings = 16;  // every 22.5 degrees of the turn
constexpr double kMarkerRadiusM = 0.15;
// The reported standard deviations are honest: the worst error of the turn is
// within this many of them.
constexpr double kMaxErrorSigmas = 5.0;

RenderParams shaded(std::uint64_t seed) {
  RenderParams p;
  p.noise_sigma = 2.0;
  p.seed = seed;
  p.lighting = 0.6;
  return p;
}

Palette arucoPalette() {
  Palette p = defaultPalette();
  p.robot_marker.kind = MarkerKind::kAruco;
  p.robot_marker.aruco_dictionary = ArucoDictionary::k4X4_50;
  p.robot_marker.aruco_id = 7;
  p.robot_marker.aruco_side_m = 0.3;
  return p;
}

double angleError(double a, double b) { return std::abs(std::remainder(a - b, 2.0 * M_PI)); }

struct Worst {
  double position = 0.0, heading = 0.0;
  double position_z = 0.0, heading_z = 0.0;  // error over the reported sigma
};

// The robot at a random pose seen by random tilted cameras, at kHeadings headings.
Worst poseErrors(const Palette& palette, std::uint32_t seed, bool lens) {
  std::mt19937 rng(seed);
  Worst worst;
  for (int k = 0; k < kHeadings; ++k) {
    CAPTURE(k);
    CameraModel camera = test::randomCeilingCamera(rng);
    if (lens) {
      test::PinholeSetup setup;
      camera = test::ceilingCamera(1280, 960, 900.0, 7.5, 0.3, 0.5 + k, &setup);
      LensDistortion l;
      l.K = setup.K;
      l.coeffs = {-0.25, 0.06, 0.0005, -0.0005, 0.0};
      camera.lens = l;
    }
    std::uniform_real_distribution<double> u(300.0, 980.0), v(250.0, 710.0);
    const double v_px = v(rng);  // before u, as gcc's right-to-left arguments did (common/random.hpp)
    const double u_px = u(rng);
    const Eigen::Vector2d p_W = *pixelToFloor(camera, Eigen::Vector2d(u_px, v_px));
    const double heading = 2.0 * M_PI * k / kHeadings;
    Scene scene = robotMarkerScene(p_W, heading, palette, kMarkerRadiusM);
    scene.discs.insert(scene.discs.begin(),
                       {p_W + Eigen::Vector2d(0.9, -0.7), 0.3, classColor(palette.classes[0])});
    const cv::Mat image = renderScene(camera, scene, shaded(static_cast<std::uint64_t>(k)));
    const DetectionResult r = detectObjects(image, palette, &camera);
    REQUIRE_MESSAGE(r.robot.found(), r.robot.message);
    CHECK(r.robot.on_floor);
    const double e_p = (r.robot.position - p_W).norm();
    const double e_h = angleError(r.robot.heading_rad, heading);
    worst.position = std::max(worst.position, e_p);
    worst.heading = std::max(worst.heading, e_h);
    worst.position_z = std::max(worst.position_z, e_p / (std::sqrt(2.0) * r.robot.position_std));
    worst.heading_z = std::max(worst.heading_z, e_h / r.robot.heading_std_rad);
  }
  MESSAGE("worst position error " << worst.position * 1e3 << " mm, heading "
                                  << worst.heading * 180.0 / M_PI << " deg, z " << worst.position_z
                                  << " / " << worst.heading_z);
  return worst;
}

}  // namespace

TEST_CASE("the two-disc marker gives the pose within 3 mm and 0.5 deg over the whole turn") {
  const Worst w = poseErrors(defaultPalette(), 11, false);
  CHECK(w.position < kPositionToleranceM);
  CHECK(w.heading < kHeadingToleranceRad);
  CHECK(w.position_z < kMaxErrorSigmas);
  CHECK(w.heading_z < kMaxErrorSigmas);
}

TEST_CASE("the ArUco marker gives the pose within 3 mm and 0.5 deg over the whole turn") {
  const Worst w = poseErrors(arucoPalette(), 12, false);
  CHECK(w.position < kPositionToleranceM);
  CHECK(w.heading < kHeadingToleranceRad);
  CHECK(w.position_z < kMaxErrorSigmas);
  CHECK(w.heading_z < kMaxErrorSigmas);
}

TEST_CASE("through a wide-angle lens both markers keep their tolerances") {
  for (const Palette& palette : {defaultPalette(), arucoPalette()}) {
    const Worst w = poseErrors(palette, 13, true);
    CHECK(w.position < kPositionToleranceM);
    CHECK(w.heading < kHeadingToleranceRad);
    CHECK(w.position_z < kMaxErrorSigmas);
    CHECK(w.heading_z < kMaxErrorSigmas);
  }
}

TEST_CASE(
    "a robot disc without its heading disc, or no marker at all, gives no pose and says why") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.0, 0.0);
  const Palette palette = defaultPalette();
  const Bgr blue = classColor(palette.classes[2]);
  const DetectionResult alone =
      detectObjects(renderScene(camera, {{{5.0, 5.0}, 0.15, blue}}, shaded(1)), palette, &camera);
  CHECK(alone.robot.status == RobotPose::Status::kNotInView);
  CHECK(alone.robot.message.find("no heading disc 0.3 m") != std::string::npos);
  const DetectionResult none =
      detectObjects(renderScene(camera, std::vector<SceneDisc>{}, shaded(1)), palette, &camera);
  CHECK(none.robot.message == "no robot disc in view");
  const DetectionResult no_aruco = detectObjects(
      renderScene(camera, std::vector<SceneDisc>{}, shaded(1)), arucoPalette(), &camera);
  CHECK(no_aruco.robot.message == "no ArUco marker DICT_4X4_50 id 7 in view");
  // Another id of the same dictionary is not the robot.
  Scene other = robotMarkerScene({5.0, 5.0}, 0.3, arucoPalette(), kMarkerRadiusM);
  other.arucos[0].id = 8;
  CHECK_FALSE(
      detectObjects(renderScene(camera, other, shaded(2)), arucoPalette(), &camera).robot.found());
  // Two markers with the robot's id: ambiguous, both named.
  Scene two = robotMarkerScene({4.0, 5.0}, 0.3, arucoPalette(), kMarkerRadiusM);
  two.arucos.push_back(two.arucos[0]);
  two.arucos[1].center_W = {6.0, 5.0};
  const RobotPose ambiguous =
      detectObjects(renderScene(camera, two, shaded(3)), arucoPalette(), &camera).robot;
  CHECK(ambiguous.status == RobotPose::Status::kAmbiguous);
  CHECK(ambiguous.message.find("2 robot markers (ArUco DICT_4X4_50 id 7 at (") == 0);
}

TEST_CASE("render refuses an ArUco marker OpenCV does not have") {
  const CameraModel camera = test::ceilingCamera(640, 480, 500.0, 8.0, 0.0, 0.0);
  Scene scene;
  scene.arucos.push_back({{5.0, 5.0}, 0.0, 0.2, "DICT_3X3_9", 0});
  CHECK_THROWS_WITH_AS(renderScene(camera, scene, shaded(0)),
                       doctest::Contains("arucos[0].dictionary"), ParamError);
  scene.arucos[0] = {{5.0, 5.0}, 0.0, 0.2, "DICT_4X4_50", 50};
  CHECK_THROWS_WITH_AS(renderScene(camera, scene, shaded(0)), doctest::Contains("arucos[0].id"),
                       ParamError);
  scene.arucos[0] = {{5.0, 5.0}, 0.0, -0.2, "DICT_4X4_50", 0};
  CHECK_THROWS_WITH_AS(renderScene(camera, scene, shaded(0)), doctest::Contains("arucos[0].side"),
                       ParamError);
}

TEST_CASE("a heading disc belongs to the robot disc within the marker's offset_tolerance") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.0, 0.0);
  Palette drawn = defaultPalette();
  drawn.robot_marker.heading_offset_m = 0.36;  // 20 % farther than the palette says
  const cv::Mat image =
      renderScene(camera, robotMarkerScene({5.0, 5.0}, 0.4, drawn, kMarkerRadiusM), shaded(4));
  Palette palette = defaultPalette();
  CHECK(detectObjects(image, palette, &camera).robot.found());  // within 25 %
  palette.robot_marker.offset_tolerance = 0.1;
  const RobotPose strict = detectObjects(image, palette, &camera).robot;
  CHECK_FALSE(strict.found());
  CHECK(strict.message.find("no heading disc 0.3 m (+-10 %)") != std::string::npos);
}
