// The server's pipeline on frames drawn here (net::Pilot, include/quadtrack/net/pilot.hpp):
// the world is found in the first frame and kept, and found again in the next
// frame that shows it after redetect() (docs/commands/serve.md "Redetect").
#include <doctest/doctest.h>

#include <mutex>
#include <opencv2/core/utility.hpp>
#include <set>
#include <thread>

#include "quadtrack/io/config.hpp"
#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/net/pilot.hpp"
#include "quadtrack/net/serve.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "support/test_data.hpp"

using namespace quadtrack;
using quadtrack::test::kExamples;

namespace {

constexpr double kPlaceTol_m = 0.01;  // the synthetic camera's worlds are detected within 1 cm (vision tests)
constexpr double kPeriod_s = 0.1;
constexpr double kHeadingTol_rad = 0.05;  // the marker's heading disc, noise-free

// A frame of the ceiling camera with the robot standing at the origin.
cv::Mat frameOf(const vision::CameraModel& camera, const vision::Palette& palette, const Eigen::Vector2d& goal_W,
                const std::vector<CircleObstacle>& obstacles, double robot_heading_rad = 0.0) {
  loop::CeilingCameraParams params;
  params.noise_sigma = 0.0;
  loop::CeilingCamera c(camera, palette, obstacles, goal_W, {}, params);
  return c.render(0.0, Eigen::Vector2d::Zero(), robot_heading_rad);
}

}  // namespace

TEST_CASE("the world stays as first found until redetect(), then comes from the next frame that shows it") {
  const RobotDescription robot = io::loadWalkingRobot(kExamples + "/robot_physics.yaml");
  const vision::CameraModel camera = vision::loadCamera(kExamples + "/ceiling_camera.yaml");
  const vision::Palette palette = vision::defaultPalette();
  net::Pilot pilot(robot, camera, palette, net::PilotParams{});
  const Eigen::Vector2d goal_a(0.4, 0.2), goal_b(-0.3, 0.35);
  const CircleObstacle ball{Eigen::Vector2d(0.2, -0.3), 0.1};
  const cv::Mat a = frameOf(camera, palette, goal_a, {});
  const cv::Mat b = frameOf(camera, palette, goal_b, {ball});
  const cv::Mat no_goal = frameOf(camera, palette, Eigen::Vector2d(50.0, 50.0), {});  // out of view

  std::uint64_t n = 0;
  auto feed = [&](const cv::Mat& image) {
    ++n;
    return pilot.onFrame(image, n, static_cast<double>(n - 1) * kPeriod_s, kPeriod_s);
  };
  net::FrameOutcome o = feed(a);
  REQUIRE(o.world_known);
  CHECK_FALSE(o.world_redetected);
  CHECK((pilot.summary().goal_W - goal_a).norm() < kPlaceTol_m);
  CHECK(pilot.summary().obstacles.empty());

  // The world moved, but nobody asked: the first look stands.
  o = feed(b);
  CHECK_FALSE(o.world_redetected);
  CHECK((pilot.summary().goal_W - goal_a).norm() < kPlaceTol_m);
  CHECK(pilot.summary().redetections == 0);

  // Asked while the goal is out of view: the old world stands until a frame shows it.
  pilot.redetect();
  o = feed(no_goal);
  CHECK_FALSE(o.world_redetected);
  CHECK((pilot.summary().goal_W - goal_a).norm() < kPlaceTol_m);
  o = feed(b);
  CHECK(o.world_redetected);
  CHECK(pilot.summary().redetections == 1);
  CHECK((pilot.summary().goal_W - goal_b).norm() < kPlaceTol_m);
  REQUIRE(pilot.summary().obstacles.size() == 1);
  CHECK((pilot.summary().obstacles[0].center_W - ball.center_W).norm() < kPlaceTol_m);
  CHECK(pilot.summary().obstacles[0].radius_m == doctest::Approx(ball.radius_m).epsilon(0.1));
  // The distance the walk ends by is to the new goal.
  CHECK(pilot.summary().distance_to_goal_m == doctest::Approx(goal_b.norm()).epsilon(0.1));
  CHECK(pilot.pose());  // the estimate went on

  // Found again, the heading too is the marker's (the robot was drawn at 0 rad).
  CHECK(std::abs((*pilot.pose())(2)) < kHeadingTol_rad);

  // Once found, not looked for again.
  o = feed(a);
  CHECK_FALSE(o.world_redetected);
  CHECK((pilot.summary().goal_W - goal_b).norm() < kPlaceTol_m);
  CHECK(pilot.summary().redetections == 1);
}

TEST_CASE("the first look starts the filter at the marker's position and heading") {
  const RobotDescription robot = io::loadWalkingRobot(kExamples + "/robot_physics.yaml");
  const vision::CameraModel camera = vision::loadCamera(kExamples + "/ceiling_camera.yaml");
  const vision::Palette palette = vision::defaultPalette();
  for (const double heading_rad : {0.6, -1.2}) {
    CAPTURE(heading_rad);
    net::Pilot pilot(robot, camera, palette, net::PilotParams{});
    const net::FrameOutcome o = pilot.onFrame(frameOf(camera, palette, Eigen::Vector2d(0.4, 0.2), {}, heading_rad), 1,
                                              0.0, kPeriod_s);
    REQUIRE(o.world_known);
    REQUIRE(pilot.pose());
    CHECK(pilot.pose()->head<2>().norm() < kPlaceTol_m);
    CHECK(std::abs((*pilot.pose())(2) - heading_rad) < kHeadingTol_rad);
  }
}

TEST_CASE("with OpenCV on the calling thread (SerialOpenCv) the pipeline gives the same world and commands, and the setting before is back after") {
  const RobotDescription robot = io::loadWalkingRobot(kExamples + "/robot_physics.yaml");
  const vision::CameraModel camera = vision::loadCamera(kExamples + "/ceiling_camera.yaml");
  const vision::Palette palette = vision::defaultPalette();
  // Two touching balls: one blob the detector splits at its neck, through the
  // distance transform and the 3 x 3 maximum that OpenCV may run in parallel.
  const std::vector<CircleObstacle> touching = {{Eigen::Vector2d(0.25, -0.3), 0.1},
                                                {Eigen::Vector2d(0.44, -0.3), 0.1}};
  const cv::Mat frame = frameOf(camera, palette, Eigen::Vector2d(0.6, 0.3), touching);
  const auto run = [&] {
    net::Pilot pilot(robot, camera, palette, net::PilotParams{});
    const net::FrameOutcome o = pilot.onFrame(frame, 1, 0.0, kPeriod_s);
    return std::make_pair(o, pilot.summary());
  };
  const int before = cv::getNumThreads();
  const auto [parallel, parallel_world] = run();
  std::pair<net::FrameOutcome, net::PilotSummary> serial;
  {
    const net::SerialOpenCv serial_opencv;
    // Every stripe of a parallel loop on this thread (OpenCV still reports
    // its pool's size through getNumThreads).
    std::set<std::thread::id> threads;
    std::mutex threads_mutex;
    cv::parallel_for_(cv::Range(0, 64), [&](const cv::Range&) {
      const std::lock_guard<std::mutex> lock(threads_mutex);
      threads.insert(std::this_thread::get_id());
    });
    CHECK(threads == std::set<std::thread::id>{std::this_thread::get_id()});
    serial = run();
  }
  CHECK(cv::getNumThreads() == before);
  REQUIRE(parallel.world_known);
  REQUIRE(serial.first.world_known);
  REQUIRE(parallel_world.obstacles.size() == 2);
  REQUIRE(serial.second.obstacles.size() == parallel_world.obstacles.size());
  for (std::size_t i = 0; i < parallel_world.obstacles.size(); ++i) {
    CHECK(serial.second.obstacles[i].center_W == parallel_world.obstacles[i].center_W);
    CHECK(serial.second.obstacles[i].radius_m == parallel_world.obstacles[i].radius_m);
  }
  REQUIRE(serial.first.commands.size() == parallel.commands.size());
  REQUIRE_FALSE(parallel.commands.empty());
  for (std::size_t i = 0; i < parallel.commands.size(); ++i) {
    CHECK(serial.first.commands[i].q_rad == parallel.commands[i].q_rad);
    CHECK(serial.first.commands[i].qdot_rad_s == parallel.commands[i].qdot_rad_s);
  }
}
