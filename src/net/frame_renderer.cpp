#include "quadtrack/net/frame_renderer.hpp"

namespace quadtrack::net {
namespace {

class SyntheticRenderer final : public FrameRenderer {
 public:
  SyntheticRenderer(const vision::CameraModel& camera, const vision::Palette& palette, const Scenario& scenario,
                    const loop::CeilingCameraParams& params)
      : camera_(camera, palette, scenario.obstacles, scenario.goal_W, {}, params) {}
  cv::Mat render(double t_s, const physics::Simulation& sim) override {
    const physics::SimState s = sim.state();
    return camera_.render(t_s, s.p_WB_m.head<2>(), s.yaw_rad());
  }

 private:
  loop::CeilingCamera camera_;
};

}  // namespace

std::unique_ptr<FrameRenderer> syntheticRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                                 const Scenario& scenario, const loop::CeilingCameraParams& params) {
  return std::make_unique<SyntheticRenderer>(camera, palette, scenario, params);
}

}  // namespace quadtrack::net
