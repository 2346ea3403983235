// Shading must not split an object (docs/commands/vision.md, "Shading and real
// images"): a ball whose shadowed side
// reads as another palette class is one object of its dominant colour, a
// colour outside the palette is "unknown", and a ball with a highlight and a
// cast shadow is still a disc.

#include <doctest/doctest.h>

#include <random>

#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/render.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

// The tolerance for rendered scenes under strong shading at sigma 2
// (docs/commands/vision.md, "Shading and real images").
constexpr double kCentreToleranceM = 0.001;
constexpr double kRadiusToleranceM = 0.002;
constexpr int kShadedWorlds = 6;

const Bgr kOrange{30, 120, 235};  // hue ~26 deg: between red and yellow

Palette withOrange() {
  Palette p = defaultPalette();
  p.classes.push_back({"orange", Role::kObstacle, {15, 40}, {150, 255}, {120, 255}});
  return p;
}

// Strong light from one side: warm shading that turns the shade red, cast shadows, sigma 2.
RenderParams strong(std::uint64_t seed) {
  RenderParams p;
  p.noise_sigma = 2.0;
  p.seed = seed;
  p.lighting = 0.6;
  p.shading = 0.5;
  p.warm_shading = true;
  p.cast_shadow = 0.5;
  return p;
}

double share(const DetectedObject& o, const std::string& name) {
  for (const auto& [n, s] : o.votes) {
    if (n == name) return s;
  }
  return 0.0;
}

}  // namespace

TEST_CASE("an orange ball whose shadow reads red is one object: unknown, or orange with the class") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.2, 0.3);
  const Eigen::Vector2d centre(5.0, 5.0);
  const double radius = 0.35;
  RenderParams deep = strong(1);
  deep.shading = 0.8;  // the far side in deep shade: its hue goes below 8 degrees, red
  const cv::Mat image = renderScene(camera, {{centre, radius, kOrange}}, deep);
  const DetectionResult plain = detectObjects(image, defaultPalette(), &camera);
  REQUIRE(plain.objects.size() == 1);
  const DetectedObject& unknown = plain.objects.front();
  CHECK(unknown.role == Role::kUnknown);
  CHECK(share(unknown, "red") > 0.05);  // its shadow reads red to the palette: it voted, and lost
  CHECK(share(unknown, "unknown") == doctest::Approx(unknown.confidence));
  CHECK(unknown.circular);
  CHECK((unknown.world->center_W - centre).norm() < kCentreToleranceM);

  const DetectionResult classed = detectObjects(image, withOrange(), &camera);
  REQUIRE(classed.objects.size() == 1);
  const DetectedObject& orange = classed.objects.front();
  CHECK(orange.name == "orange");
  CHECK(orange.confidence > 0.5);
  CHECK(share(orange, "red") > 0.05);
  CHECK(orange.circular);
  CHECK((orange.world->center_W - centre).norm() < kCentreToleranceM);
  CHECK(std::abs(orange.world->radius_m - radius) < kCentreToleranceM);
}

TEST_CASE("under strong coloured shading and cast shadows every object is found once, whole") {
  const Palette palette = withOrange();
  const std::vector<Bgr> colours = {classColor(palette.classes[0]), kOrange, kOrange,
                                    classColor(palette.classes[0]), classColor(palette.classes[1]),
                                    classColor(palette.classes[2])};
  const std::vector<std::string> names = {"red", "orange", "orange", "red", "green", "blue"};
  for (int world = 0; world < kShadedWorlds; ++world) {
    CAPTURE(world);
    std::mt19937 rng(3000 + world);
    const CameraModel camera = test::randomCeilingCamera(rng);
    const std::vector<SceneDisc> discs = test::randomDiscs(rng, camera, colours, 0.2, 0.4, 90.0);
    const DetectionResult r = detectObjects(
        renderScene(camera, discs, strong(static_cast<std::uint64_t>(world))), palette, &camera);
    CHECK(r.objects.size() == discs.size());
    for (std::size_t i = 0; i < discs.size(); ++i) {
      const DetectedObject* best = nullptr;
      for (const DetectedObject& o : r.objects) {
        if (o.world && (!best || (o.world->center_W - discs[i].center_W).norm() <
                                     (best->world->center_W - discs[i].center_W).norm()))
          best = &o;
      }
      REQUIRE(best != nullptr);
      CAPTURE(i);
      CHECK(best->name == names[i]);
      CHECK(best->circular);
      CHECK((best->world->center_W - discs[i].center_W).norm() < kCentreToleranceM);
      CHECK(std::abs(best->world->radius_m - discs[i].radius_m) < kRadiusToleranceM);
    }
  }
}

TEST_CASE("touching balls of different colours still come apart under coloured shading") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.2, 0.3);
  const Palette palette = withOrange();
  const double r = 0.3;
  const std::vector<SceneDisc> discs = {{{5.0, 5.0}, r, classColor(palette.classes[0])},
                                        {{5.0 + 2 * r, 5.0}, r, kOrange}};
  const DetectionResult found = detectObjects(renderScene(camera, discs, strong(2)), palette, &camera);
  REQUIRE(found.objects.size() == 2);
  for (const DetectedObject& o : found.objects) {
    const SceneDisc& d = o.name == "red" ? discs[0] : discs[1];
    CHECK((o.name == "red" || o.name == "orange"));
    CHECK((o.world->center_W - d.center_W).norm() < 0.005);
  }
}
