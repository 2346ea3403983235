// The closed loop with the robot's heading from its pose marker
// (docs/commands/physics.md, "quadtrack walk --camera"): the filter takes the marker's heading, so its heading follows the
// body's yaw under physics; from motion alone it lags behind.
#include <doctest/doctest.h>

#include "quadtrack/io/config.hpp"
#include "quadtrack/loop/closed_loop.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/vision/vision_config.hpp"

using namespace quadtrack;

namespace {
const std::string kData = QUADTRACK_TEST_DATA_DIR;
const std::string kRobot = kData + "/physics/robot_physics.yaml";

// The CLI test's short closed loop (walk --noise 2 --seed 1), heading from the marker or not.
loop::ClosedLoopResult shortLoop(bool heading_feedback) {
  loop::ClosedLoopParams p;
  p.camera.noise_sigma = 2.0;
  p.camera.seed = 1;
  p.heading_feedback = heading_feedback;
  return loop::runScenarioLoop(io::loadWalkingRobot(kRobot), physics::loadPhysicsParams(kRobot),
                               io::loadScenario(kData + "/physics/short.yaml"),
                               vision::loadCamera(kData + "/../../examples/config/ceiling_camera.yaml"),
                               vision::defaultPalette(), p);
}
}  // namespace

TEST_CASE("with the marker's heading the closed loop ends with a smaller heading error than from motion alone") {
  const loop::ClosedLoopResult marker = shortLoop(true);
  const loop::ClosedLoopResult motion = shortLoop(false);
  REQUIRE(marker.reached);
  REQUIRE(motion.reached);
  CHECK(marker.heading_from_marker);
  CHECK(marker.heading_measurements == marker.frames);
  CHECK_FALSE(motion.heading_from_marker);
  CHECK(motion.heading_measurements == 0);
  // The body did yaw under physics (the crab gait cannot turn it back): there was a heading to follow.
  CHECK(marker.max_yaw_rad > 0.01);
  MESSAGE("final heading error: marker " << marker.final_heading_error_rad << " rad, motion "
                                         << motion.final_heading_error_rad << " rad; mean "
                                         << marker.mean_heading_error_rad << " against "
                                         << motion.mean_heading_error_rad);
  CHECK(marker.final_heading_error_rad < 0.25 * motion.final_heading_error_rad);
  // 0.2 mrad (2.5 before the heading's walk grew with the displacement), the servos
  // torque- and speed-limited and the feet 3 mm (the body yaws up to 0.13 rad on this
  // walk, 0.03 before them).
  CHECK(marker.final_heading_error_rad < 0.003);
  CHECK(marker.mean_heading_error_rad < motion.mean_heading_error_rad);
  CHECK(marker.max_heading_error_rad <= motion.max_heading_error_rad);
  CHECK(marker.rejected == 0);
  CHECK(marker.final_distance_m < 0.02);
}
