#include "quadtrack/vision/render.hpp"

#include <doctest/doctest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

const CameraModel kDown = test::ceilingCamera(640, 480, 500.0, 8.0, 0.0, 0.0);  // 62.5 px/m

RenderParams flat() {
  RenderParams p;
  p.blur_px = 0.0;
  p.lighting = 0.0;
  return p;
}

}  // namespace

TEST_CASE("a flat render is the floor colour, and the disc colour inside a disc") {
  const Bgr red{0, 0, 230};
  const cv::Mat image = renderScene(kDown, {{{5.0, 5.0}, 0.8, red}}, flat());
  CHECK(image.type() == CV_8UC3);
  CHECK(image.size() == cv::Size(640, 480));
  const cv::Vec3b floor = image.at<cv::Vec3b>(10, 10);
  CHECK(floor == cv::Vec3b(176, 182, 186));
  const Eigen::Vector2d c = *floorToPixel(kDown, {5.0, 5.0});
  CHECK(image.at<cv::Vec3b>(cvRound(c.y()), cvRound(c.x())) == cv::Vec3b(0, 0, 230));
}

TEST_CASE("edges are anti-aliased: the rendered area is the disc's to a fraction of a pixel") {
  // A disc of 0.5 m is 31.25 px of radius; its coverage sums to pi r^2.
  const cv::Mat image = renderScene(kDown, {{{5.03, 4.97}, 0.5, Bgr{0, 0, 255}}}, flat());
  std::vector<cv::Mat> planes;
  cv::split(image, planes);
  // Red rises from 186 (floor) to 255 and blue falls from 176 to 0: coverage from blue.
  cv::Mat coverage;
  planes[0].convertTo(coverage, CV_64F, -1.0 / 176.0, 1.0);
  const double area = cv::sum(coverage)[0];
  const double r_px = 0.5 * 62.5;
  CHECK(area == doctest::Approx(M_PI * r_px * r_px).epsilon(0.002));
}

TEST_CASE("noise has the asked standard deviation and the seed makes it repeatable") {
  RenderParams p = flat();
  p.noise_sigma = 2.0;
  p.seed = 42;
  const cv::Mat a = renderScene(kDown, Scene{}, p), b = renderScene(kDown, Scene{}, p);
  CHECK(cv::norm(a, b, cv::NORM_INF) == 0.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(a, mean, stddev);
  for (int c = 0; c < 3; ++c) CHECK(stddev[c] == doctest::Approx(2.0).epsilon(0.05));
  p.seed = 43;
  CHECK(cv::norm(a, renderScene(kDown, Scene{}, p), cv::NORM_INF) > 0.0);
}

TEST_CASE("uneven light darkens the corners by the asked fraction") {
  RenderParams p = flat();
  p.lighting = 0.3;
  const cv::Mat image = renderScene(kDown, Scene{}, p);
  const double centre = image.at<cv::Vec3b>(240, 320)[2];
  const double darkest = image.at<cv::Vec3b>(0, 0)[2];
  CHECK(centre == doctest::Approx(186.0).epsilon(0.01));
  CHECK(darkest == doctest::Approx(0.7 * 186.0).epsilon(0.02));
}

TEST_CASE("pixels that do not see the floor are black") {
  // Tilted 80 degrees: the top of the image is above the horizon.
  const CameraModel camera = test::ceilingCamera(640, 480, 400.0, 1.0, 1.4, 0.0);
  const cv::Mat image = renderScene(camera, Scene{}, flat());
  CHECK(image.at<cv::Vec3b>(0, 320) == cv::Vec3b(0, 0, 0));
  CHECK(image.at<cv::Vec3b>(470, 320) == cv::Vec3b(176, 182, 186));
}

TEST_CASE("the colour of a class, lit and shaded, stays inside the class's ranges") {
  const Palette palette = defaultPalette();
  for (const ColorClass& c : palette.classes) {
    const Bgr bgr = classColor(c);
    for (const double gain : {1.0, 0.7 * 0.85}) {  // full light; darkest corner and shaded side
      cv::Mat pixel(1, 1, CV_8UC3, cv::Scalar(bgr[0] * gain, bgr[1] * gain, bgr[2] * gain)), hsv;
      cv::cvtColor(pixel, hsv, cv::COLOR_BGR2HSV_FULL);
      const cv::Vec3b h = hsv.at<cv::Vec3b>(0, 0);
      CAPTURE(c.name);
      CHECK(c.hueContains(h[0] * 360.0 / 256.0));
      CHECK(h[1] >= c.saturation[0]);
      CHECK(h[2] >= c.value[0]);
    }
  }
}

TEST_CASE("a scenario becomes obstacle discs, then the goal and robot markers") {
  const Palette palette = defaultPalette();
  Scenario s = paper::scenario();
  s.obstacles.push_back({{2.0, 2.0}, 0.0});  // a point obstacle
  const std::vector<SceneDisc> discs = scenarioScene(s, palette, 0.15, M_PI / 2).discs;
  REQUIRE(discs.size() == s.obstacles.size() + 3);
  CHECK(discs[0].radius_m == 0.25);
  CHECK(discs[3].radius_m == 0.15);  // seen at the marker size
  CHECK(discs[3].color == classColor(palette.classes[0]));
  CHECK(discs[4].center_W == s.goal_W);
  CHECK(discs[4].color == classColor(palette.classes[1]));
  CHECK(discs[5].center_W == s.start_W);
  CHECK(discs[5].color == classColor(palette.classes[2]));
  // The heading disc: 0.7 of the radius, heading_offset_m ahead along the heading (+y here).
  CHECK(discs[6].radius_m == doctest::Approx(0.105));
  CHECK((discs[6].center_W - (s.start_W + Eigen::Vector2d(0.0, 0.3))).norm() < 1e-12);
  CHECK(discs[6].color == classColor(palette.classes[3]));
  Palette no_goal = palette;
  no_goal.classes.erase(no_goal.classes.begin() + 1);
  CHECK_THROWS_AS(scenarioScene(s, no_goal, 0.15), ParamError);
  CHECK_THROWS_AS(scenarioScene(s, palette, 0.0), ParamError);
  // A heading disc that would touch the robot's is refused.
  CHECK_THROWS_AS(scenarioScene(s, palette, 0.2), ParamError);
  // With the ArUco marker, the robot is the marker square.
  Palette aruco = palette;
  aruco.robot_marker.kind = MarkerKind::kAruco;
  const Scene scene = scenarioScene(s, aruco, 0.15, 1.0);
  CHECK(scene.discs.size() == s.obstacles.size() + 1);
  REQUIRE(scene.arucos.size() == 1);
  CHECK(scene.arucos[0].center_W == s.start_W);
  CHECK(scene.arucos[0].heading_rad == 1.0);
}

TEST_CASE("render parameters and discs out of their domain are refused") {
  RenderParams p;
  p.noise_sigma = -1.0;
  CHECK_THROWS_AS(renderScene(kDown, Scene{}, p), ParamError);
  p = RenderParams{};
  p.lighting = 0.95;
  CHECK_THROWS_AS(renderScene(kDown, Scene{}, p), ParamError);
  p = RenderParams{};
  p.blur_px = NAN;
  CHECK_THROWS_AS(renderScene(kDown, Scene{}, p), ParamError);
  CHECK_THROWS_AS(renderScene(kDown, {{{5.0, 5.0}, 0.0, Bgr{0, 0, 255}}}, flat()), ParamError);
}
