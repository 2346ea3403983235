// The detector on the lit corpus (tests/data/vision/lit/: MuJoCo frames under
// lamps high and low, warm and cool, with their ground truth): every object
// once with its class, the off-palette ball unknown, no shadow or highlight
// as an object of its own, touching balls of different colours apart, the
// flat discs' centres and the robot's pose as docs/commands/vision.md states them.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

std::string litPath(const std::string& file) { return test::kVisionData + "/lit/" + file; }
const char* const kFrames[] = {"high_neutral", "low_warm",  "low_cool", "touching_warm",
                               "touching_cool_low", "marker_in_shadow", "off_palette", "covered_goal",
                               "random_a",     "random_b",  "random_c", "random_d"};
// Discs' and balls' floor centres (a ball's: its contact point), docs/commands/vision.md, "The lit corpus".
constexpr double kDiscCentreTol_m = 0.0015;
constexpr double kBallCentreTol_m = 0.0015;
constexpr double kPoseTol_m = 0.003;
constexpr double kHeadingTol_rad = 0.5 * M_PI / 180.0;

nlohmann::json truthOf(const std::string& frame) {
  std::ifstream in(litPath(frame + ".json"));
  REQUIRE(in.good());
  return nlohmann::json::parse(in);
}

Eigen::Vector2d vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

struct Worst {
  double disc = 0.0, ball = 0.0, pose = 0.0, heading = 0.0;
};

void checkFrame(const std::string& frame, Worst* worst) {
  const CameraModel camera = loadCamera(litPath("camera.yaml"));
  const Palette palette = loadPalette(litPath("palette.yaml"));
  double& worst_disc = worst->disc;
  double& worst_ball = worst->ball;
  double& worst_pose = worst->pose;
  double& worst_heading = worst->heading;
  {
    CAPTURE(frame);
    const nlohmann::json truth = truthOf(frame);
    const DetectionResult found = detectObjects(readColorImage(litPath(std::string(frame) + ".jpg")), palette, &camera);
    std::vector<int> matched(found.objects.size(), 0);
    for (const nlohmann::json& t : truth["objects"]) {
      if (t["visible_px"].get<int>() < palette.min_area_px) continue;
      const Eigen::Vector2d centre = vec(t["center"]);
      const std::string name = t["name"];
      CAPTURE(name);
      std::vector<std::size_t> near;
      for (std::size_t i = 0; i < found.objects.size(); ++i) {
        const DetectedObject& o = found.objects[i];
        if (o.world && (o.world->center_W - centre).norm() < t["radius"].get<double>()) near.push_back(i);
      }
      REQUIRE(near.size() == 1);  // found, and once: no shaded/lit split
      const DetectedObject& o = found.objects[near.front()];
      ++matched[near.front()];
      CHECK(o.name == (t["role"] == "unknown" ? std::string("unknown") : name));
      CHECK(o.confidence > 0.5);
      CHECK_FALSE(o.votes.empty());
      // Part-covered (the goal under a ball in covered_goal) is partial, nothing else.
      CHECK(o.partial == (t["partial"] == true));
      if (t["partial"] == true || t["role"] == "unknown") continue;
      const double error = (o.world->center_W - centre).norm();
      if (t["shape"] == "ball") {
        worst_ball = std::max(worst_ball, error);
        CHECK(error < kBallCentreTol_m);
      } else {
        worst_disc = std::max(worst_disc, error);
        CHECK(error < kDiscCentreTol_m);
      }
    }
    // Nothing else: no shadow, highlight or seam became an object.
    for (std::size_t i = 0; i < matched.size(); ++i) {
      CAPTURE(found.objects[i].name);
      CHECK(matched[i] == 1);
    }
    if (truth["robot"].is_null()) return;
    REQUIRE(found.robot.found());
    const double e = (found.robot.position - vec(truth["robot"]["position"])).norm();
    const double h = std::abs(std::remainder(found.robot.heading_rad - truth["robot"]["heading"].get<double>(), 2 * M_PI));
    worst_pose = std::max(worst_pose, e);
    worst_heading = std::max(worst_heading, h);
    CHECK(e < kPoseTol_m);
    CHECK(h < kHeadingTol_rad);
  }
}

}  // namespace

TEST_CASE("lit corpus: every object once with its class, where it is, the robot's pose") {
  Worst worst;
  for (const char* frame : kFrames) checkFrame(frame, &worst);
  MESSAGE("worst centre error: discs " << worst.disc * 1e3 << " mm, balls " << worst.ball * 1e3
                                       << " mm; robot " << worst.pose * 1e3 << " mm, "
                                       << worst.heading * 180 / M_PI << " deg");
}
