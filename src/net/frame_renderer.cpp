#include "quadtrack/net/frame_renderer.hpp"

#include "quadtrack/loop/lit_arena.hpp"

namespace quadtrack::net {
namespace {

class SyntheticRenderer final : public FrameRenderer {
 public:
  SyntheticRenderer(const vision::CameraModel& camera, const vision::Palette& palette, const Scenario& scenario,
                    const loop::CeilingCameraParams& params)
      : camera_(camera, palette, scenario.obstacles, scenario.goal_W, {}, params) {}
  cv::Mat render(double t_s, const physics::SimState& s) override {
    return camera_.render(t_s, s.p_WB_m.head<2>(), s.yaw_rad());
  }

 private:
  loop::CeilingCamera camera_;
};

class MujocoRenderer final : public FrameRenderer {
 public:
  MujocoRenderer(const vision::CameraModel& camera, const vision::Palette& palette, const loop::LitScene& scene,
                 const loop::LitArenaParams& params)
      : arena_(camera, palette, scene, params) {}
  cv::Mat render(double, const physics::SimState& s) override {
    arena_.setRobotPose(s.p_WB_m.head<2>(), s.yaw_rad());
    return arena_.render(false).bgr;  // no per-object truth: the sim records the true pose itself
  }

 private:
  loop::LitArenaRenderer arena_;
};

}  // namespace

std::unique_ptr<FrameRenderer> mujocoRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                              const Scenario& scenario, const loop::CeilingCameraParams& params,
                                              double supersample) {
  loop::LitArenaParams lit;
  lit.noise_sigma = params.noise_sigma;
  lit.seed = params.seed;
  lit.supersample = supersample;
  loop::LitScene scene =
      loop::litScenarioScene(scenario, palette, params.robot_marker_radius_m, 0.0, physics::ArenaShape::kBall);
  // The goal a marker disc on the floor as large as the synthetic camera draws
  // it: a ball's silhouette lies a radius or more beyond its contact point
  // through a tilted camera, where a palette's disc class (the goal's in the
  // built-in palette) puts it, 10 cm off at short_walk.yaml's goal.
  // Its top under the robot's marker discs' (LitRobot::marker_height_m): the
  // robot walks over the goal, and the marker on its body covers the goal's
  // disc, not the other way round (the goal's 4 mm over the marker's 2 mm hid
  // the robot wherever its disc reached over the goal's: pose_lost 0.2 m short
  // of the goal of tests/data/net/obstacle_walk.yaml).
  for (loop::LitObject& o : scene.objects)
    if (o.role == vision::Role::kGoal) {
      o.shape = physics::ArenaShape::kCylinder;
      o.radius_m = params.goal_marker_radius_m;
      o.height_m = 0.5 * loop::LitRobot{}.marker_height_m;
    }
  return std::make_unique<MujocoRenderer>(camera, palette, scene, lit);
}

std::unique_ptr<FrameRenderer> syntheticRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                                 const Scenario& scenario, const loop::CeilingCameraParams& params) {
  return std::make_unique<SyntheticRenderer>(camera, palette, scenario, params);
}

}  // namespace quadtrack::net
