#include "quadtrack/vision/detect.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/render.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

// The round-trip tolerance at sigma = 2 grey levels (docs/CONTRIBUTING.md, "Tests":
// vision_tests).
constexpr double kRoundTripM = 0.01;
constexpr double kNoiseSigma = 2.0;
constexpr int kRandomWorlds = 10;
constexpr int kRandomLensWorlds = 2;

const Palette kPalette = defaultPalette();
const Bgr kRed = classColor(kPalette.classes[0]);
const Bgr kGreen = classColor(kPalette.classes[1]);
const Bgr kBlue = classColor(kPalette.classes[2]);

RenderParams noisy(std::uint64_t seed) {
  RenderParams p;
  p.noise_sigma = kNoiseSigma;
  p.seed = seed;
  return p;
}

// Every disc found once, by its colour's class, within `tolerance_m` in centre
// and radius; nothing else found.
void checkRoundTrip(const std::vector<SceneDisc>& discs, const DetectionResult& found,
                    double tolerance_m) {
  CHECK(found.objects.size() == discs.size());
  for (const SceneDisc& d : discs) {
    const Role role = d.color == kRed     ? Role::kObstacle
                      : d.color == kGreen ? Role::kGoal
                                          : Role::kRobot;
    const DetectedObject* best = nullptr;
    double best_distance = INFINITY;
    for (const DetectedObject& o : found.objects) {
      if (o.role != role || !o.world) continue;
      const double distance = (o.world->center_W - d.center_W).norm();
      if (distance < best_distance) {
        best_distance = distance;
        best = &o;
      }
    }
    REQUIRE_MESSAGE(best != nullptr,
                    "no " << roleName(role) << " found at " << d.center_W.transpose());
    CHECK_MESSAGE(best_distance < tolerance_m, roleName(role)
                                                   << " at " << d.center_W.transpose() << " found "
                                                   << best->world->center_W.transpose());
    CHECK_MESSAGE(std::abs(best->world->radius_m - d.radius_m) < tolerance_m,
                  "radius " << d.radius_m << " found " << best->world->radius_m);
    CHECK(best->circular);
    CHECK_FALSE(best->partial);
  }
}

std::vector<Bgr> worldColors(std::mt19937& rng) {
  std::vector<Bgr> colors(std::uniform_int_distribution<int>(3, 6)(rng), kRed);
  colors.push_back(kGreen);
  colors.push_back(kBlue);
  return colors;
}

const DetectedObject* nearestPixel(const DetectionResult& r, const Eigen::Vector2d& px) {
  const DetectedObject* best = nullptr;
  for (const DetectedObject& o : r.objects) {
    if (!best || (o.center_px - px).norm() < (best->center_px - px).norm()) best = &o;
  }
  return best;
}

}  // namespace

TEST_CASE(
    "rendered random worlds are detected back within 1 cm through tilted cameras at sigma 2") {
  for (int world = 0; world < kRandomWorlds; ++world) {
    CAPTURE(world);
    std::mt19937 rng(1000 + world);
    const CameraModel camera = test::randomCeilingCamera(rng);
    std::uniform_real_distribution<double> marker(0.12, 0.2);
    std::vector<SceneDisc> discs = test::randomDiscs(rng, camera, worldColors(rng), 0.15, 0.45);
    for (SceneDisc& d : discs) {
      if (!(d.color == kRed)) d.radius_m = std::min(d.radius_m, marker(rng));
    }
    const cv::Mat image = renderScene(camera, discs, noisy(static_cast<std::uint64_t>(world)));
    checkRoundTrip(discs, detectObjects(image, kPalette, &camera), kRoundTripM);
  }
}

TEST_CASE("through a wide-angle lens the floor circles are still found within 1 cm") {
  for (int world = 0; world < kRandomLensWorlds; ++world) {
    CAPTURE(world);
    std::mt19937 rng(2000 + world);
    test::PinholeSetup setup;
    CameraModel camera =
        test::ceilingCamera(1280, 960, 900.0, 7.5, 0.3 * world, 0.5 + world, &setup);
    LensDistortion lens;
    lens.K = setup.K;
    lens.coeffs = {-0.25, 0.06, 0.0005, -0.0005, 0.0};
    camera.lens = lens;
    const std::vector<SceneDisc> discs =
        test::randomDiscs(rng, camera, worldColors(rng), 0.15, 0.4);
    const cv::Mat image = renderScene(camera, discs, noisy(static_cast<std::uint64_t>(world)));
    checkRoundTrip(discs, detectObjects(image, kPalette, &camera), kRoundTripM);
  }
}

TEST_CASE("without a camera, a straight-down view's discs are circles in pixels") {
  const CameraModel camera = test::ceilingCamera(800, 600, 800.0, 8.0, 0.0, 0.0);
  const std::vector<SceneDisc> discs = {{{5.0, 5.0}, 0.3, kRed}, {{3.0, 6.0}, 0.2, kGreen}};
  const DetectionResult r = detectObjects(renderScene(camera, discs, noisy(3)), kPalette);
  REQUIRE(r.objects.size() == 2);
  const double px_per_m = 800.0 / 8.0;
  for (const DetectedObject& o : r.objects) {
    CHECK_FALSE(o.world.has_value());
    const SceneDisc& d = o.role == Role::kObstacle ? discs[0] : discs[1];
    CHECK((o.center_px - *floorToPixel(camera, d.center_W)).norm() < 0.3);
    CHECK(o.radius_px == doctest::Approx(d.radius_m * px_per_m).epsilon(0.01));
    CHECK(o.area_px == doctest::Approx(M_PI * std::pow(d.radius_m * px_per_m, 2)).epsilon(0.03));
    CHECK(o.fit_rms_px < 0.3);
  }
}

TEST_CASE("a red disc touching an orange and a brown one is found whole, the others unknown") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.2, 0.3);
  const Bgr orange{30, 120, 235}, brown{25, 70, 125};  // hue ~26 deg; brown is dark orange
  const double r = 0.3;
  const std::vector<SceneDisc> discs = {
      {{5.0, 5.0}, r, kRed}, {{5.0 + 2 * r, 5.0}, r, orange}, {{5.0, 5.0 - 2 * r}, r, brown}};
  const cv::Mat image = renderScene(camera, discs, noisy(4));
  const DetectionResult r_default = detectObjects(image, kPalette, &camera);
  REQUIRE(r_default.objects.size() == 3);
  const DetectedObject& red = r_default.objects.front();
  CHECK(red.name == "red");
  CHECK(red.confidence > 0.9);
  // Orange and brown are in no class of the default palette: unknown objects, each whole.
  for (std::size_t i = 1; i < 3; ++i) {
    const DetectedObject& o = r_default.objects[i];
    CHECK(o.role == Role::kUnknown);
    CHECK(o.name == "unknown");
    const double to_orange = (o.world->center_W - discs[1].center_W).norm();
    const double to_brown = (o.world->center_W - discs[2].center_W).norm();
    CHECK(std::min(to_orange, to_brown) < kRoundTripM);
    CHECK(std::abs(o.world->radius_m - r) < kRoundTripM);
  }
  CHECK(red.circular);
  CHECK((red.world->center_W - discs[0].center_W).norm() < kRoundTripM);
  CHECK(std::abs(red.world->radius_m - r) < kRoundTripM);

  // With orange and brown in the palette, the three are told apart.
  Palette three = kPalette;
  three.classes.push_back({"orange", Role::kObstacle, {15, 40}, {150, 255}, {160, 255}});
  three.classes.push_back({"brown", Role::kObstacle, {15, 40}, {150, 255}, {60, 150}});
  const DetectionResult r_three = detectObjects(image, three, &camera);
  REQUIRE(r_three.objects.size() == 3);
  for (const DetectedObject& o : r_three.objects) {
    const SceneDisc& d = o.name == "red" ? discs[0] : o.name == "orange" ? discs[1] : discs[2];
    CHECK_MESSAGE((o.world->center_W - d.center_W).norm() < kRoundTripM, o.name);
    CHECK_MESSAGE(std::abs(o.world->radius_m - r) < kRoundTripM, o.name);
  }
}

TEST_CASE("two touching discs of one colour are split and each keeps its circle") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.25, -0.4);
  const std::vector<SceneDisc> discs = {{{4.6, 5.0}, 0.35, kRed}, {{5.25, 5.1}, 0.3, kRed}};
  // 0.65 m apart with radii 0.35 + 0.3: they touch.
  const DetectionResult r = detectObjects(renderScene(camera, discs, noisy(5)), kPalette, &camera);
  REQUIRE(r.objects.size() == 2);
  // Largest first: the 0.35 m disc, then the 0.3 m one.
  for (std::size_t i = 0; i < 2; ++i) {
    const DetectedObject& o = r.objects[i];
    CHECK(o.split);
    CHECK((o.world->center_W - discs[i].center_W).norm() < kRoundTripM);
    CHECK(std::abs(o.world->radius_m - discs[i].radius_m) < kRoundTripM);
  }
}

TEST_CASE("a disc lying over another is whole and the one below partial, a disc that only touches is whole") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.2, 0.3);
  // Drawn in order: the blue disc over the red one (0.1 m of overlap), the
  // green one touching the red one.
  const std::vector<SceneDisc> discs = {
      {{5.0, 5.0}, 0.3, kRed}, {{5.45, 5.0}, 0.25, kBlue}, {{4.4, 5.0}, 0.3, kGreen}};
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    CAPTURE(seed);
    const DetectionResult r = detectObjects(renderScene(camera, discs, noisy(seed)), kPalette, &camera);
    REQUIRE(r.objects.size() == 3);
    for (const DetectedObject& o : r.objects) {
      CAPTURE(o.name);
      CHECK(o.partial == (o.role == Role::kObstacle));
      CHECK(o.circular);
      const SceneDisc& d = o.role == Role::kObstacle ? discs[0] : o.role == Role::kRobot ? discs[1] : discs[2];
      CHECK((o.world->center_W - d.center_W).norm() < kRoundTripM);
    }
  }
}

TEST_CASE("a disc cut by the image border is partial and keeps its true circle") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.0, 0.0);
  // Its centre 15 px inside the left border, its radius 40 px.
  const Eigen::Vector2d centre = *pixelToFloor(camera, Eigen::Vector2d(15.0, 480.0));
  const std::vector<SceneDisc> discs = {{centre, 0.32, kRed}};
  const DetectionResult r = detectObjects(renderScene(camera, discs, noisy(6)), kPalette, &camera);
  REQUIRE(r.objects.size() == 1);
  const DetectedObject& o = r.objects.front();
  CHECK(o.partial);
  CHECK(o.circular);
  CHECK((o.world->center_W - centre).norm() < kRoundTripM);
  CHECK(std::abs(o.world->radius_m - 0.32) < kRoundTripM);
  // Its area is the part inside the image (the circle less the segment beyond
  // the border at u = -0.5, 15.5 px from the centre).
  const double d = 15.5, R = 40.0;
  const double visible = M_PI * R * R - (R * R * std::acos(d / R) - d * std::sqrt(R * R - d * d));
  CHECK(o.area_px == doctest::Approx(visible).epsilon(0.03));
}

TEST_CASE("blobs below the minimum area are rejected") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.0, 0.0);
  // 0.05 m is 6 px of radius (~120 px2): below 150 px2; 0.1 m is ~490 px2.
  const std::vector<SceneDisc> discs = {{{4.0, 5.0}, 0.05, kRed}, {{6.0, 5.0}, 0.1, kRed}};
  const cv::Mat image = renderScene(camera, discs, noisy(7));
  DetectionResult r = detectObjects(image, kPalette, &camera);
  REQUIRE(r.objects.size() == 1);
  CHECK(r.objects.front().world->center_W.x() == doctest::Approx(6.0).epsilon(0.002));
  Palette small = kPalette;
  small.min_area_px = 50;
  CHECK(detectObjects(image, small, &camera).objects.size() == 2);
}

TEST_CASE("the highlight on a disc is filled: its area is the whole disc's") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.0, 0.0);
  RenderParams strong = noisy(8);
  strong.lighting = 0.6;  // full shading and highlight
  const cv::Mat image = renderScene(camera, {{{5.0, 5.0}, 0.4, kRed}}, strong);
  // The highlight's centre is not red by the palette (too pale)...
  cv::Mat hsv;
  cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV_FULL);
  const Eigen::Vector2d spot = *floorToPixel(
      camera, Eigen::Vector2d(5.0, 5.0) + 0.35 * 0.4 * Eigen::Vector2d(-1.0, 1.0).normalized());
  CHECK(hsv.at<cv::Vec3b>(cvRound(spot.y()), cvRound(spot.x()))[1] <
        kPalette.classes[0].saturation[0]);
  // ...yet the disc is found whole.
  const DetectionResult r = detectObjects(image, kPalette, &camera);
  REQUIRE(r.objects.size() == 1);
  const double radius_px = 0.4 * 1000.0 / 8.0;
  CHECK(r.objects.front().area_px == doctest::Approx(M_PI * radius_px * radius_px).epsilon(0.02));
  CHECK(std::abs(r.objects.front().world->radius_m - 0.4) < kRoundTripM);
}

// The pixels of a mask's outer contours, filled: the holes' definition
// (4-connected background that the floor cannot reach) by OpenCV's tracing.
int filledByContours(const cv::Mat& mask) {
  std::vector<std::vector<cv::Point>> outer;
  cv::findContours(mask, outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled = cv::Mat::zeros(mask.size(), CV_8U);
  cv::drawContours(filled, outer, -1, cv::Scalar(255), cv::FILLED);
  return cv::countNonZero(filled);
}

TEST_CASE("a ring's inside is a hole behind a diagonal crack, and floor behind a straight one") {
  const cv::Vec3b floor(176, 182, 186);
  const cv::Scalar red(kRed[0], kRed[1], kRed[2]);
  const cv::Point centre(100, 100);
  constexpr int kOuter = 30, kInner = 12;
  for (const bool diagonal : {true, false}) {
    CAPTURE(diagonal);
    cv::Mat image(200, 200, CV_8UC3, cv::Scalar(floor));
    cv::circle(image, centre, kOuter, red, cv::FILLED);
    cv::circle(image, centre, kInner, cv::Scalar(floor), cv::FILLED);
    // A one-pixel crack through the ring's wall, from the hole to the floor:
    // diagonal, its pixels touch only at corners (no path of 4-neighbours).
    for (int i = kInner - 4; i <= kOuter + 4; ++i) {
      const cv::Point p = diagonal ? centre + cv::Point(i, i) : centre + cv::Point(0, i);
      image.at<cv::Vec3b>(p) = floor;
    }
    cv::Mat mask;
    cv::inRange(image, red, red, mask);
    const DetectionResult r = detectObjects(image, kPalette);
    REQUIRE_FALSE(r.objects.empty());
    int area = 0;
    for (const DetectedObject& o : r.objects) {
      CHECK(o.name == "red");
      area += o.area_px;  // a split shares the filled blob's pixels out
    }
    CHECK(area == filledByContours(mask));
    const double ring = M_PI * (kOuter * kOuter - kInner * kInner);
    if (diagonal) {
      CHECK(area > 1.1 * ring);  // the hole filled
    } else {
      CHECK(area < 1.05 * ring);
    }
  }
}

TEST_CASE("OpenCV's detect_blob.png: shapes, a ring, touching blobs and colour gradients") {
  const cv::Mat image = readColorImage(test::kVisionData + "/detect_blob.png");
  const DetectionResult r = detectObjects(image, kPalette);
  const auto count = [&](Role role) {
    return std::count_if(r.objects.begin(), r.objects.end(),
                         [&](const DetectedObject& o) { return o.role == role; });
  };
  // Blue: the square and the ellipse; red: the top of the red-to-black bar
  // (its dark end is below the red class's value range).
  CHECK(count(Role::kRobot) == 2);
  CHECK(count(Role::kObstacle) == 1);
  const DetectedObject* bar = nearestPixel(r, {310.0, 500.0});
  CHECK(bar->role == Role::kObstacle);
  CHECK_FALSE(bar->circular);
  // The pale green disc and the shaded yellow-green one have hue 90: not the
  // default green (100-170), so unknown objects, each whole and round.
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(132.0, 157.0), Eigen::Vector2d(214.0, 567.0)}) {
    const DetectedObject* o = nearestPixel(r, c);
    CHECK(o->role == Role::kUnknown);
    CHECK(o->circular);
    CHECK((o->center_px - c).norm() < 1.0);
  }
  CHECK(count(Role::kUnknown) == 2);
  // The red-to-black bar is one object, mostly red (its dark end is below the
  // red class's value range but shades into it).
  CHECK(bar->confidence > 0.6);

  // Drawn discs: anti-aliased edges give the radius to a tenth of a pixel.
  struct Disc {
    Eigen::Vector2d c;
    double r;
  };
  for (const Disc& d : {Disc{{64.29, 68.16}, 23.16}, Disc{{181.31, 60.61}, 15.59}}) {
    const DetectedObject* o = nearestPixel(r, d.c);
    CHECK(o->circular);
    CHECK((o->center_px - d.c).norm() < 0.1);
    CHECK(o->radius_px == doctest::Approx(d.r).epsilon(0.005));
    CHECK(o->fit_rms_px < 0.15);
  }
  // The ring is filled: a disc of its outer radius.
  const DetectedObject* ring = nearestPixel(r, {230.5, 215.5});
  CHECK(ring->circular);
  CHECK(ring->radius_px == doctest::Approx(23.15).epsilon(0.01));
  CHECK(ring->area_px == doctest::Approx(M_PI * 23.15 * 23.15).epsilon(0.03));
  // The three blocks joined by thin bridges at the bottom are split into three.
  int blocks = 0;
  for (const DetectedObject& o : r.objects) blocks += o.split && o.center_px.y() > 660.0;
  CHECK(blocks == 3);
  // The cluster of overlapping circles is split where it narrows; its circles of
  // radius 15.6 that stand out are found as such.
  int cluster = 0, cluster_circles = 0;
  for (const DetectedObject& o : r.objects) {
    if (o.center_px.x() < 345.0 || o.center_px.y() < 455.0 || o.center_px.y() > 645.0) continue;
    ++cluster;
    cluster_circles += o.circular && std::abs(o.radius_px - 15.6) < 0.2;
  }
  CHECK(cluster >= 8);
  CHECK(cluster_circles >= 4);
  // Non-circular blobs get the circle about their centroid that holds them: the
  // 24 x 25 px square's is its half diagonal.
  const DetectedObject* square = nearestPixel(r, {445.5, 238.0});
  CHECK_FALSE(square->circular);
  CHECK(square->radius_px == doctest::Approx(0.5 * std::hypot(24.0, 25.0)).epsilon(0.05));

  // With a class for the hue-90 greens, the pale disc is found as a circle.
  Palette lime = kPalette;
  lime.classes.push_back({"lime", Role::kObstacle, {70, 99}, {100, 255}, {80, 255}});
  const DetectionResult with_lime = detectObjects(image, lime);
  const DetectedObject* pale = nearestPixel(with_lime, {132.0, 157.0});
  CHECK(pale->name == "lime");
  CHECK(pale->circular);
  CHECK((pale->center_px - Eigen::Vector2d(132.2, 156.9)).norm() < 1.0);
}

TEST_CASE("an image without the palette's colours has no objects") {
  const cv::Mat grey(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  CHECK(detectObjects(grey, kPalette).objects.empty());
  const cv::Mat chessboard = readColorImage(test::kVisionData + "/left01.jpg");
  CHECK(detectObjects(chessboard, kPalette).objects.empty());
}

TEST_CASE("an image of another size than the camera's, or not 8-bit BGR, is refused") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.0, 0.0);
  const cv::Mat small(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  CHECK_THROWS_AS(detectObjects(small, kPalette, &camera), ParamError);
  CHECK_THROWS_AS(detectObjects(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), kPalette),
                  std::invalid_argument);
  CHECK_THROWS_AS(detectObjects(cv::Mat(), kPalette), std::invalid_argument);
}

// tests/data/vision/mpeg4/README.md: the robot's disc lies over the goal's,
// which touches the heading disc, and the video's 4:2:0 chroma spreads their
// colour edges over 6-8 px; each marker disc still comes apart from the goal.
TEST_CASE("in frames of an MPEG-4 recording the marker discs lying over the goal are told apart") {
  const std::string dir = test::kVisionData + "/mpeg4/";
  const CameraModel camera =
      loadCamera(std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/ceiling_camera.yaml");
  // The goal, under the robot's disc, only near its true centre: where its
  // outline meets the discs it is not its rim (docs/commands/vision.md).
  const Eigen::Vector2d goal_W(0.2, 0.1);
  constexpr double kPoseTol_m = 0.003;  // serve's offline check (docs/commands/serve.md)
  // The heading over the 0.3 m between discs of 12 and 9 px radius.
  constexpr double kHeadingTol_rad = 0.02;
  std::ifstream truth(dir + "truth.csv");
  std::string line;
  std::getline(truth, line);
  int frames = 0;
  while (std::getline(truth, line)) {
    int frame = 0;
    double t_s = 0, x = 0, y = 0, yaw = 0;
    REQUIRE(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%lf", &frame, &t_s, &x, &y, &yaw) == 5);
    CAPTURE(frame);
    ++frames;
    const DetectionResult r =
        detectObjects(readColorImage(dir + "frame_" + std::to_string(frame) + ".png"), kPalette, &camera);
    REQUIRE_MESSAGE(r.robot.found(), r.robot.message);
    CHECK((r.robot.position - Eigen::Vector2d(x, y)).norm() < kPoseTol_m);
    CHECK(std::abs(std::remainder(r.robot.heading_rad - yaw, 2 * M_PI)) < kHeadingTol_rad);
    // Goal, robot and heading disc, each once.
    REQUIRE(r.objects.size() == 3);
    for (const Role role : {Role::kGoal, Role::kRobot, Role::kHeading})
      CHECK(std::count_if(r.objects.begin(), r.objects.end(), [&](const DetectedObject& o) {
              return o.role == role && o.confidence > 0.9;
            }) == 1);
    for (const DetectedObject& o : r.objects) {
      if (o.role == Role::kGoal) CHECK((o.world->center_W - goal_W).norm() < 0.02);
      // The robot's disc lies on top: whole, however much it meets the goal's.
      if (o.role == Role::kRobot) CHECK_FALSE(o.partial);
      // At 3.1 s the goal's outline against it runs well inside the goal's circle.
      if (o.role == Role::kGoal && frame == 31) CHECK(o.partial);
      if (o.role == Role::kHeading) CHECK_FALSE(o.partial);  // it only touches the goal
    }
  }
  CHECK(frames == 3);
}

// tests/data/vision/mpeg4/README.md: a frame where the video left the goal's
// disc ragged (not round), so its circle cannot say which of the two lies on
// top; the robot's own circle does (docs/commands/vision.md, step 4).
TEST_CASE("the robot's disc over a goal that is not round is whole, the goal under it partial") {
  const CameraModel camera =
      loadCamera(std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/ceiling_camera.yaml");
  const DetectionResult r = detectObjects(readColorImage(test::kVisionData + "/mpeg4/ragged_goal.png"), kPalette, &camera);
  REQUIRE(r.objects.size() == 3);
  REQUIRE_MESSAGE(r.robot.found(), r.robot.message);
  CHECK((r.robot.position - Eigen::Vector2d(0.047211435646897136, 0.012495499161145677)).norm() < 0.003);
  for (const DetectedObject& o : r.objects) {
    CAPTURE(o.name);
    if (o.role == Role::kGoal) {
      CHECK_FALSE(o.circular);  // what this frame is for
      CHECK(o.partial);
    } else {
      CHECK(o.circular);
      CHECK_FALSE(o.partial);
    }
  }
}
