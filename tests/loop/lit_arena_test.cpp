// The MuJoCo-lit arena: frames whose floor is where the camera file puts it,
// lit by a lamp of the asked colour with shadows, with ground truth that says
// what is covered; the renderer reused frame after frame.
#include <doctest/doctest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/loop/lit_arena.hpp"
#include "quadtrack/vision/detect.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::loop;

namespace {

constexpr double kCentreTol_m = 0.0015;  // docs/commands/vision.md, "The lit corpus": objects on the floor
constexpr double kPoseTol_m = 0.003;
constexpr double kHeadingTol_rad = 0.5 * M_PI / 180.0;

// A smaller camera than the arena's (640 x 480) keeps each render short.
vision::CameraModel smallCamera(test::PinholeSetup* setup = nullptr) {
  return test::ceilingCamera(640, 480, 600.0, 6.0, 0.25, 0.6, setup);
}

LitObject puck(const vision::Palette& p, std::size_t k, Eigen::Vector2d c, double r) {
  LitObject o;
  o.name = p.classes[k].name;
  o.role = p.classes[k].role;
  o.shape = physics::ArenaShape::kCylinder;
  o.center_W_m = c;
  o.radius_m = r;
  o.height_m = 0.002;
  o.color = vision::classColor(p.classes[k]);
  return o;
}

LitArenaParams quiet() {
  LitArenaParams p;
  p.noise_sigma = 0.0;
  return p;
}

const vision::DetectedObject* nearest(const vision::DetectionResult& r, const Eigen::Vector2d& c) {
  const vision::DetectedObject* best = nullptr;
  for (const vision::DetectedObject& o : r.objects) {
    if (o.world && (!best || (o.world->center_W - c).norm() < (best->world->center_W - c).norm()))
      best = &o;
  }
  return best;
}

}  // namespace

TEST_CASE("the pinhole behind a floor homography is the camera that made it") {
  test::PinholeSetup setup;
  const vision::CameraModel camera = smallCamera(&setup);
  const vision::PinholePose pose = vision::pinholePose(camera);
  CHECK((pose.K - setup.K).norm() < 1e-6 * setup.K.norm());
  CHECK((pose.R_CW - setup.R_CW).norm() < 1e-9);
  CHECK((pose.p_W_camera - setup.p_W_camera).norm() < 1e-9);
  CHECK(pose.rms_px < 1e-6);
  vision::CameraModel mirrored = camera;
  mirrored.H_image_floor = camera.H_image_floor * Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  CHECK_THROWS_AS(vision::pinholePose(mirrored), ParamError);
}

TEST_CASE("a black body's colour: warm lamps are red, cool ones blue, 6500 K nearly white") {
  const Eigen::Vector3d warm = blackBodyRgb(2700), cool = blackBodyRgb(10000), day = blackBodyRgb(6500);
  CHECK(warm.x() == doctest::Approx(1.0));
  CHECK(warm.z() < 0.5);
  CHECK(cool.z() == doctest::Approx(1.0));
  CHECK(cool.x() < 0.85);
  CHECK(day.minCoeff() > 0.95);
  CHECK_THROWS_AS(blackBodyRgb(500), ParamError);
}

TEST_CASE("pucks on the floor come back where they are, the robot's pose as it is, frame after frame") {
  const vision::CameraModel camera = smallCamera();
  const vision::Palette palette = vision::defaultPalette();
  LitScene scene;
  scene.objects = {puck(palette, 0, {4.6, 4.4}, 0.2), puck(palette, 1, {5.6, 5.2}, 0.15)};
  scene.robot = LitRobot{{4.5, 5.6}, 0.4, 0.12, 0.002};
  LitArenaRenderer renderer(camera, palette, scene, quiet());
  const std::vector<std::pair<Eigen::Vector2d, double>> poses = {{{4.5, 5.6}, 0.4}, {{5.2, 4.6}, -2.2}};
  for (std::size_t k = 0; k < poses.size(); ++k) {
    CAPTURE(k);
    renderer.setRobotPose(poses[k].first, poses[k].second);
    renderer.setObjectCenter(1, Eigen::Vector2d(5.6, 5.2) + 0.3 * k * Eigen::Vector2d::UnitY());
    const LitFrame frame = renderer.render(false);
    REQUIRE(frame.bgr.size() == cv::Size(camera.width_px, camera.height_px));
    const vision::DetectionResult found = vision::detectObjects(frame.bgr, palette, &camera);
    for (std::size_t i = 0; i < 2; ++i) {
      const vision::DetectedObject* o = nearest(found, frame.objects[i].object.center_W_m);
      REQUIRE(o != nullptr);
      CHECK(o->name == frame.objects[i].object.name);
      CHECK((o->world->center_W - frame.objects[i].object.center_W_m).norm() < kCentreTol_m);
    }
    REQUIRE(found.robot.found());
    CHECK((found.robot.position - poses[k].first).norm() < kPoseTol_m);
    CHECK(std::abs(std::remainder(found.robot.heading_rad - poses[k].second, 2 * M_PI)) < kHeadingTol_rad);
  }
}

TEST_CASE("the lamp's colour temperature tints the floor, its shadows darken it beside a ball") {
  const vision::CameraModel camera = smallCamera();
  const vision::Palette palette = vision::defaultPalette();
  LitScene scene;
  LitObject ball = puck(palette, 0, {5.0, 5.0}, 0.25);
  ball.shape = physics::ArenaShape::kBall;
  scene.objects = {ball};
  const auto floorAt = [&](const cv::Mat& image, const Eigen::Vector2d& p_W) {
    const Eigen::Vector2d px = *vision::floorToPixel(camera, p_W);
    return cv::mean(image(cv::Rect(static_cast<int>(px.x()) - 3, static_cast<int>(px.y()) - 3, 7, 7)));
  };
  LitArenaParams params = quiet();
  params.light_height_m = 1.5;
  params.light_offset_W_m = Eigen::Vector2d(-1.0, 0.0);  // the shadow falls towards +x
  params.white_balance = 0.0;
  params.colour_temperature_K = 2700;
  const cv::Mat warm = LitArenaRenderer(camera, palette, scene, params).render(false).bgr;
  params.colour_temperature_K = 10000;
  const cv::Mat cool = LitArenaRenderer(camera, palette, scene, params).render(false).bgr;
  const cv::Scalar w = floorAt(warm, {4.0, 4.0}), c = floorAt(cool, {4.0, 4.0});
  CHECK(w[2] > 1.5 * w[0]);  // BGR: red over blue
  CHECK(c[0] > c[2]);
  params.colour_temperature_K = 5000;
  const Eigen::Vector2d shadow(5.45, 5.0);  // beyond the ball, away from the lamp
  const cv::Mat lit = LitArenaRenderer(camera, palette, scene, params).render(false).bgr;
  params.shadows = false;
  const cv::Mat flat = LitArenaRenderer(camera, palette, scene, params).render(false).bgr;
  CHECK(floorAt(lit, shadow)[1] < 0.7 * floorAt(flat, shadow)[1]);
  CHECK(floorAt(lit, {4.0, 4.0})[1] == doctest::Approx(floorAt(flat, {4.0, 4.0})[1]).epsilon(0.03));
}

TEST_CASE("ground truth: an object cut by the border or hidden in part behind another is partial") {
  test::PinholeSetup setup;
  const vision::CameraModel camera = smallCamera(&setup);
  const vision::Palette palette = vision::defaultPalette();
  const Eigen::Vector2d corner = *vision::pixelToFloor(camera, Eigen::Vector2d(0.0, 240.0));
  // A post 0.3 m from a puck towards the camera's foot, tall enough to hide part of it.
  const Eigen::Vector2d hidden(5.0, 5.0);
  const Eigen::Vector2d towards = (setup.p_W_camera.head<2>() - hidden).normalized();
  LitObject post = puck(palette, 1, hidden + 0.3 * towards, 0.1);
  post.height_m = 2.0;
  LitScene scene;
  scene.objects = {puck(palette, 0, {4.4, 4.4}, 0.15), puck(palette, 0, corner, 0.2),
                   puck(palette, 0, hidden, 0.15), post};
  LitArenaRenderer renderer(camera, palette, scene, quiet());
  const LitFrame frame = renderer.render(true);
  REQUIRE(frame.objects.size() == 4);
  CHECK_FALSE(frame.objects[0].partial);
  CHECK(frame.objects[0].visible_px == doctest::Approx(frame.objects[0].unoccluded_px).epsilon(0.01));
  CHECK(frame.objects[0].visible_px > 100);
  CHECK(frame.objects[1].partial);  // the border
  CHECK(frame.objects[2].partial);  // behind the post
  CHECK(frame.objects[2].visible_px < 0.9 * frame.objects[2].unoccluded_px);
  CHECK_FALSE(frame.objects[3].partial);
  const nlohmann::json truth = litFrameTruthJson(frame, renderer.pinhole(), quiet());
  CHECK(truth["objects"][2]["partial"] == true);
  CHECK(truth["objects"][2]["shape"] == "cylinder");
  CHECK(truth["robot"].is_null());
}

TEST_CASE("the same seed gives the same frame, the next frame has fresh noise") {
  const vision::CameraModel camera = smallCamera();
  const vision::Palette palette = vision::defaultPalette();
  LitScene scene;
  scene.objects = {puck(palette, 0, {5.0, 5.0}, 0.2)};
  LitArenaParams params;
  params.noise_sigma = 2.0;
  params.seed = 5;
  LitArenaRenderer a(camera, palette, scene, params), b(camera, palette, scene, params);
  const cv::Mat a0 = a.render(false).bgr, b0 = b.render(false).bgr, a1 = a.render(false).bgr;
  CHECK(cv::norm(a0, b0, cv::NORM_INF) == 0.0);
  CHECK(cv::norm(a0, a1, cv::NORM_INF) > 0.0);
  cv::Mat diff;
  cv::absdiff(a0, a1, diff);
  CHECK(cv::mean(diff)[1] < 4.0);  // noise only: sigma 2 twice gives a mean |d| of 2.26
}

// The library names the field (docs/CONTRIBUTING.md, "Adding a configuration
// field"); the CLI turns it into the flag that set it.
TEST_CASE("bad parameters name the field") {
  LitArenaParams p;
  p.colour_temperature_K = 100;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'colour_temperature'"), ParamError);
  p = LitArenaParams();
  p.white_balance = 2;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'white_balance'"), ParamError);
  p = LitArenaParams();
  p.light_height_m = -1;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'light_height'"), ParamError);
}
