// From a ceiling-camera image to a plan in a few lines, with quadtrack::vision:
//   image_to_plan IMAGE CAMERA.yaml
// (e.g. an image from `quadtrack render` and examples/config/ceiling_camera.yaml).
#include <cstdio>
#include <exception>
#include <quadtrack/plan/scenario.hpp>
#include <quadtrack/vision/detect.hpp>
#include <quadtrack/vision/image_io.hpp>
#include <quadtrack/vision/image_run.hpp>
#include <quadtrack/vision/vision_config.hpp>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: image_to_plan IMAGE CAMERA.yaml\n");
    return 2;
  }
  namespace vision = quadtrack::vision;
  try {
    const vision::CameraModel camera = vision::loadCamera(argv[2]);
    const vision::DetectionResult seen =
        vision::detectObjects(vision::readColorImage(argv[1]), vision::defaultPalette(), &camera);
    // Start at the robot marker, goal at the goal marker, the paper's planner settings.
    const quadtrack::Scenario world = vision::scenarioFromDetections(seen, quadtrack::Scenario{});
    const quadtrack::PlanResult path =
        quadtrack::plan(quadtrack::makeField(world), world.planner, world.start_W);
    std::printf("%zu obstacles; from (%.3f, %.3f) to (%.3f, %.3f) m: %s, path %.3f m\n",
                world.obstacles.size(), world.start_W.x(), world.start_W.y(), world.goal_W.x(),
                world.goal_W.y(), quadtrack::statusName(path.status), path.path_length_m);
    return path.reached() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "image_to_plan: %s\n", e.what());
    return 2;
  }
}
