#pragma once
// The walk under MuJoCo closed through the ceiling camera (docs/commands/physics.md).
//
// The walk goes in segments. A segment plans the path from the estimated
// pose to the goal (the scenario's planner, moving obstacles where the camera
// last saw them, widened by how far they move during the segment), walks its
// first `replan_every` crab steps with the walk's gait (docs/commands/walk.md; whose final cycle
// brings every foot home: the next segment starts from a standing robot) and
// replans. The gait is planned in the frame of the estimated pose (origin at
// the estimated body centre, x along the estimated heading), so a body that
// slipped or turned is walked from where it is. At every camera frame the
// arena is rendered with the robot's marker where the simulation has the
// body and the detector measures it; an EKF (pose_filter.hpp) fuses the
// gait's odometry and the camera. When the palette's robot marker shows the
// heading (a heading disc, or ArUco: vision/robot_pose.hpp) the camera
// measures it and the filter takes it (heading_feedback); otherwise the
// heading is observed through motion only. The crab gait never turns the
// body, so a yaw the body picks up under physics stays: the loop corrects
// the path it causes, by planning every segment along the estimated heading. Open loop (`closed = false`): one segment,
// the whole first plan, the camera watching but never used.

#include <Eigen/Core>
#include <functional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/loop/pose_filter.hpp"
#include "quadtrack/physics/walk_replay.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::loop {

struct ClosedLoopParams {
  bool closed = true;
  double frame_rate_hz = 30.0;  // camera frames per simulated second, > 0
  int replan_every = 10;        // crab steps per segment, > 0
  /// A segment that ends this far from where its plan put the body halves the
  /// next segment's steps (down to one) [m].
  double replan_threshold_m = 0.02;
  /// The walk stops when the estimated CoM is this close to the goal [m].
  double stop_distance_m = 0.005;
  int max_segments = 500;
  CeilingCameraParams camera;
  PoseFilterParams filter;
  /// Update the filter with the marker's heading when the marker shows one
  /// (false: position only, the heading from motion, for comparison).
  bool heading_feedback = true;
  /// Keep every n-th frame (0: none) as an animation frame, the estimate
  /// drawn over the camera's view.
  int animation_every = 0;
  /// When set, each animation frame goes here as it is drawn and
  /// ClosedLoopResult::animation stays empty: a long walk's frames are
  /// streamed (to a video writer), not held in memory.
  std::function<void(const cv::Mat&)> animation_sink;
  physics::PhysicsWalkOptions physics;

  /// The loop's settings (walk's flags); the filter, the physics options and
  /// the animation sink are the caller's, not settings a flag gives.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = ClosedLoopParams;
    a(field("closed", &P::closed).optional().flag("--closed-loop")
          .doc("replan from the camera's estimate (false: watch only)"));
    a(field("frame_rate", &P::frame_rate_hz).unit("Hz").in(kMinFrameRate_Hz, kMaxFrameRate_Hz)
          .expect(kFrameRateText).optional().flag("--frame-rate")
          .doc("camera frames per simulated second"));
    a(field("replan_every", &P::replan_every).in(1, 1e9).expect("a number of crab steps > 0")
          .optional().flag("--replan-every").doc("crab steps walked between replans"));
    a(field("replan_threshold", &P::replan_threshold_m).unit("m").positive().optional()
          .doc("a segment ending this far from its plan halves the next one's steps"));
    a(field("stop_distance", &P::stop_distance_m).unit("m").positive().optional()
          .doc("the walk stops when the estimated CoM is this close to the goal"));
    a(field("max_segments", &P::max_segments).in(1, 1e6).optional().doc("segments at most"));
    a(field("camera", &P::camera).optional().doc("the synthetic ceiling camera"));
    a(field("heading_feedback", &P::heading_feedback).optional().flag("--no-heading-feedback")
          .doc("update the filter with the marker's heading (false: position only)"));
    a(field("animation_every", &P::animation_every).nonNegative().optional()
          .doc("keep every n-th frame as an animation frame; 0: none"));
  }
};

/// Throws ParamError keyed by the field (the Describe keys: "frame_rate",
/// "replan_every", "camera.noise", ...) for values out of their domains.
void validate(const ClosedLoopParams& params);

/// Throws ParamError ("--camera") unless the camera sees the scenario's start
/// and goal (4 px inside the image): checked before any walk, kinematic or
/// physical, so that a camera that cannot close the loop costs nothing.
void requireCameraSees(const vision::CameraModel& camera, const Scenario& scenario);

struct EstimateSample {
  double t_s = 0.0;
  Eigen::Vector2d true_W_m = Eigen::Vector2d::Zero();       // body centre
  Eigen::Vector2d estimate_W_m = Eigen::Vector2d::Zero();
  double true_heading_rad = 0.0, estimate_heading_rad = 0.0;
  bool seen = false;  // the detector found the robot in this frame
};

struct ObstacleClearance {
  int obstacle = 0;       // index in the scenario
  bool moving = false;
  double min_clearance_m = 0.0;  // smallest |CoM - centre(t)| - radius over the walk
  double t_s = 0.0;              // when
};

struct ClosedLoopResult {
  physics::PhysicsWalkResult physics;  // the monitor over the whole walk
  int frames = 0;
  int replans = 0;        // segments after the first
  int segments = 0;
  int rejected = 0;       // camera measurements the filter gated out
  int missed = 0;         // frames without a robot detection
  double max_estimation_error_m = 0.0, mean_estimation_error_m = 0.0;
  /// Heading estimate against the simulated body's yaw, every frame and the last one.
  double max_heading_error_rad = 0.0, mean_heading_error_rad = 0.0, final_heading_error_rad = 0.0;
  /// The camera measured the heading and the filter used it (the marker shows
  /// one and heading_feedback), and in how many frames (the ones the gate let through).
  bool heading_from_marker = false;
  int heading_measurements = 0;
  /// The simulated body's yaw from its start heading (0): largest |yaw| and at the end [rad].
  double max_yaw_rad = 0.0, final_yaw_rad = 0.0;
  bool reached = false;
  double final_distance_m = 0.0;  // the simulated CoM to the goal at the end
  std::vector<ObstacleClearance> clearances;
  std::vector<EstimateSample> estimates;  // every frame
  std::vector<Eigen::Vector2d> planned_W; // the planned paths' crab-step ends, segment after segment
  double mean_render_ms = 0.0, mean_detect_ms = 0.0, mean_estimate_ms = 0.0;
  double walk_time_s = 0.0;    // simulated
  double cpu_time_s = 0.0;     // of this process for the whole loop
  std::vector<cv::Mat> animation;  // BGR, ClosedLoopParams::animation_every
};

/// The robot starts standing at home at the scenario's start, heading 0.
/// `moving` are the scenario's obstacles with a velocity (the others are
/// fixed); `moving_index` their indices in scenario.obstacles. Throws
/// ParamError ("--camera") when the camera does not see the start or the goal.
ClosedLoopResult runClosedLoop(const RobotDescription& description, const physics::PhysicsParams& physics,
                               const Scenario& scenario, const std::vector<MovingDisc>& moving,
                               const std::vector<int>& moving_index, const vision::CameraModel& camera,
                               const vision::Palette& palette, const ClosedLoopParams& params);

/// The scenario's obstacles with a velocity, as the camera's moving discs
/// (c(t) = centre + velocity t), and their indices in scenario.obstacles.
struct MovingObstacles {
  std::vector<MovingDisc> discs;
  std::vector<int> index;
};
MovingObstacles movingObstacles(const Scenario& scenario);

/// What `quadtrack walk --camera C.yaml [--closed-loop]` runs, once open loop
/// and once closed (params.closed): runClosedLoop with the scenario's moving
/// obstacles. The benchmarks call it too, so that they walk what the CLI walks.
ClosedLoopResult runScenarioLoop(const RobotDescription& description, const physics::PhysicsParams& physics,
                                 const Scenario& scenario, const vision::CameraModel& camera,
                                 const vision::Palette& palette, const ClosedLoopParams& params);

}  // namespace quadtrack::loop
