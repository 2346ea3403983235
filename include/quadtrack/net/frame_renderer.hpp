#pragma once
// The robot side's ceiling camera (`quadtrack sim`): an interface, so that a
// renderer can be swapped without touching the sim. Today's is the vision
// renderer through the closed loop's camera (loop/ceiling_camera.hpp: the
// arena drawn once, the robot's marker re-drawn each frame, pixel noise);
// MuJoCo's lit arena renderer plugs in here as another FrameRenderer.

#include <Eigen/Core>
#include <memory>
#include <opencv2/core/mat.hpp>

#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::net {

class FrameRenderer {
 public:
  virtual ~FrameRenderer() = default;
  /// The camera's image (8-bit BGR, the camera's size) of the simulation's
  /// state at time t.
  virtual cv::Mat render(double t_s, const physics::Simulation& sim) = 0;
};

/// The vision renderer: the scenario's obstacles and goal, the robot's
/// palette marker on the body. Throws ParamError as CeilingCamera does.
std::unique_ptr<FrameRenderer> syntheticRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                                 const Scenario& scenario, const loop::CeilingCameraParams& params);

}  // namespace quadtrack::net
