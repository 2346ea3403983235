#pragma once
// The ceiling camera of the closed loop (docs/commands/physics.md): at every frame the
// vision renderer draws the arena as the camera sees it, with the robot's
// marker where the simulation has the robot and each moving obstacle where
// it is at that time, and the vision detector measures them.
//
// Speed (30 frames per simulated second, the loop >= 5x real time): the
// static arena (floor, fixed obstacles, goal) is rendered once; a frame
// re-renders only the squares around the things that move, with the same
// renderer through a camera shifted to that square (exact: the floor
// homography and the lens' principal point shift together). Light is uniform
// (lighting 0: the falloff towards the corners is relative to the image
// centre, which a square does not have). The detector runs in a window around
// each tracked object's predicted position (a tracking window), on the frame
// with Gaussian pixel noise of noise_sigma grey levels; the rest of the frame
// gets its noise only when the whole image is asked for (the animation).
//
// The robot carries the palette's pose marker (vision/robot_pose.hpp): with a
// heading class, the robot disc on the body centre and the heading disc
// heading_offset_m ahead along body +x; with an ArUco marker, the marker. A
// frame then measures the heading too (estimateRobotPose in the tracking
// window); a palette with only a robot disc gives the position alone.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::loop {

struct CeilingCameraParams {
  double noise_sigma = 2.0;        // Gaussian pixel noise [grey levels]
  std::uint64_t seed = 0;          // of the noise
  double blur_px = 0.7;            // lens blur sigma [px]
  // The robot's disc on the body centre [m]; its heading disc is 0.7 of it
  // (render.hpp): 8.4 cm, 162 px2 at (8, 8) m through
  // examples/config/ceiling_camera.yaml, above the detector's 150 px2.
  double robot_marker_radius_m = 0.12;
  double goal_marker_radius_m = 0.1;
  double search_radius_m = 0.3;    // tracking window: this far around the prediction [m]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = CeilingCameraParams;
    a(field("noise", &P::noise_sigma).unit("grey levels").nonNegative().optional().flag("--noise")
          .doc("Gaussian pixel noise"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("seed of the noise"));
    a(field("blur", &P::blur_px).unit("px").nonNegative().optional().doc("lens blur sigma"));
    a(field("robot_marker_radius", &P::robot_marker_radius_m).unit("m").positive().optional()
          .doc("the robot's disc on the body centre (its heading disc is 0.7 of it)"));
    a(field("goal_marker_radius", &P::goal_marker_radius_m).unit("m").positive().optional()
          .doc("the goal's disc"));
    a(field("search_radius", &P::search_radius_m).unit("m").positive().optional()
          .doc("tracking window: this far around the prediction"));
  }
};

/// The radius the camera draws an obstacle of radius_m with: at least the goal
/// marker's, so that the smallest obstacle keeps the detector's minimum area.
/// A detector sees a smaller obstacle at this size, and `serve` plans around
/// that larger disc while an in-process walk plans the scenario's
/// (docs/commands/serve.md, "quadtrack sim").
inline double drawnObstacleRadius(double radius_m, const CeilingCameraParams& params) {
  return std::max(radius_m, params.goal_marker_radius_m);
}

/// One line for each obstacle the camera draws larger than it is (empty when
/// none), naming it by its scenario key (obstacles[i]) and both radii.
std::vector<std::string> obstaclesDrawnLarger(const std::vector<CircleObstacle>& obstacles,
                                              const CeilingCameraParams& params);

/// A moving obstacle: centre c(t) = c0 + v t.
struct MovingDisc {
  Eigen::Vector2d center0_W_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_W_m_s = Eigen::Vector2d::Zero();
  double radius_m = 0.1;
  Eigen::Vector2d at(double t_s) const { return center0_W_m + velocity_W_m_s * t_s; }
};

/// What one frame measured (positions on the floor, W).
struct FrameMeasurement {
  bool robot_seen = false;
  Eigen::Vector2d robot_W_m = Eigen::Vector2d::Zero();
  double robot_sigma_m = 0.0;  // from the circle fit's rms and its edge count
  /// The marker's heading of body +x from W's +x, counter-clockwise, in
  /// (-pi, pi], when the palette's marker shows one and it was found whole.
  bool heading_seen = false;
  double robot_heading_rad = 0.0;
  double robot_heading_sigma_rad = 0.0;  // RobotPose::heading_std_rad
  std::vector<bool> moving_seen;            // per moving obstacle
  std::vector<Eigen::Vector2d> moving_W_m;  // per moving obstacle, its detected centre
  double render_ms = 0.0, detect_ms = 0.0;  // wall time of this frame's work
};

class CeilingCamera {
 public:
  /// Throws ParamError for an invalid camera or palette (it needs obstacle
  /// and goal classes, and a robot class for a disc marker), io-free. `static_obstacles` and `goal_W` are
  /// drawn once; `moving` at every frame.
  CeilingCamera(const vision::CameraModel& camera, const vision::Palette& palette,
                const std::vector<CircleObstacle>& static_obstacles, const Eigen::Vector2d& goal_W,
                const std::vector<MovingDisc>& moving, const CeilingCameraParams& params = {});
  ~CeilingCamera();

  /// True when the floor point is inside the image (with a margin of
  /// `margin_px`).
  bool sees(const Eigen::Vector2d& p_W, double margin_px = 0.0) const;

  /// True when the palette's marker shows the heading (a heading class, or ArUco).
  bool measuresHeading() const;

  /// One frame at time t with the robot's body centre at robot_W, its +x at
  /// robot_heading from W's +x. The detector looks for the robot's marker
  /// around the predicted pose and for moving obstacle i around
  /// `moving_prediction_W[i]`.
  FrameMeasurement capture(double t_s, const Eigen::Vector2d& robot_W, double robot_heading_rad,
                           const Eigen::Vector2d& robot_prediction_W, double robot_prediction_heading_rad,
                           const std::vector<Eigen::Vector2d>& moving_prediction_W);

  /// The frame at time t without measuring it (the robot side of `quadtrack
  /// sim`): the image capture() would measure, noise everywhere (8-bit BGR).
  cv::Mat render(double t_s, const Eigen::Vector2d& robot_W, double robot_heading_rad);

  /// The last frame as the camera saw it, noise everywhere (8-bit BGR).
  cv::Mat lastImage();

  const vision::CameraModel& camera() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadtrack::loop
