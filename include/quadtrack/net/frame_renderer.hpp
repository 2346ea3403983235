#pragma once
// The robot side's ceiling camera (`quadtrack sim`): an interface, so that a
// renderer can be swapped without touching the sim. Today's is the vision
// renderer through the closed loop's camera (loop/ceiling_camera.hpp: the
// arena drawn once, the robot's marker re-drawn each frame, pixel noise),
// or MuJoCo's lit arena (loop/lit_arena.hpp: a lamp, shadows, highlights;
// `sim --renderer mujoco`).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>

#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/loop/lit_arena.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::net {

class FrameRenderer {
 public:
  virtual ~FrameRenderer() = default;
  /// The camera's image (8-bit BGR, the camera's size) of the simulation's
  /// state at time t (the sim draws on a thread of its own, from the state
  /// taken at the frame's instant, while the simulation steps on).
  virtual cv::Mat render(double t_s, const physics::SimState& state) = 0;
};

/// The vision renderer: the scenario's obstacles and goal, the robot's
/// palette marker on the body. Throws ParamError as CeilingCamera does.
std::unique_ptr<FrameRenderer> syntheticRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                                 const Scenario& scenario, const loop::CeilingCameraParams& params);

/// MuJoCo's lit arena: the scenario's obstacles as balls, the goal and the
/// robot's marker as discs on the floor, the markers sized as the synthetic
/// camera sizes them (params: the robot's and the goal's marker radius, the
/// noise and its seed). A detector needs a palette whose obstacle classes are
/// `shape: ball` to place the balls (simWarnings says so). Throws ParamError as LitArenaRenderer does,
/// std::runtime_error without offscreen rendering.
/// `supersample` is LitArenaParams::supersample (MuJoCo pixels per camera pixel).
std::unique_ptr<FrameRenderer> mujocoRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                              const Scenario& scenario, const loop::CeilingCameraParams& params,
                                              double supersample = loop::LitArenaParams{}.supersample);

}  // namespace quadtrack::net
