#pragma once
// The server's pipeline (`quadtrack serve`, `quadtrack replay`; the paper's
// Fig. 1): for each camera frame, detect the robot (the goal and the
// obstacles from the first frame that shows them all), filter the pose (the
// closed loop's EKF, loop/pose_filter.hpp), plan and replan in segments as
// `walk --camera --closed-loop` does (loop/closed_loop.hpp), and run the
// walk's controller to joint commands at the robot file's control rate, up to
// the next frame (predicted by the gait's odometry between frames).
//
// The pilot is a pure function of the frames it is given (no clock, no
// socket), so that `replay` of a log gives the same commands byte for byte.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/loop/pose_filter.hpp"
#include "quadtrack/net/link_config.hpp"
#include "quadtrack/net/wire.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::net {

/// Why a walk ended (the summary's `stopped_by`).
enum class StopReason { kGoal, kStop, kSignal, kPoseLost, kCameraEnded, kRobotLost, kLimits };
inline constexpr std::array<fields::EnumName<StopReason>, 7> kStopReasonNames{{
    {StopReason::kGoal, "goal"},
    {StopReason::kStop, "stop"},
    {StopReason::kSignal, "signal"},
    {StopReason::kPoseLost, "pose_lost"},
    {StopReason::kCameraEnded, "camera_ended"},
    {StopReason::kRobotLost, "robot_lost"},
    {StopReason::kLimits, "limits"}}};
constexpr const auto& enumNames(StopReason) { return kStopReasonNames; }
/// Its name in kStopReasonNames (the stop message's reason, the summary's `stopped_by`).
const char* stopReasonName(StopReason reason);
/// Exit 0 for goal, stop and signal; 1 for the others.
int exitCode(StopReason reason);

struct PilotParams {
  LinkParams link;
  int replan_every = 10;            // crab steps per segment (ClosedLoopParams)
  double replan_threshold_m = 0.02;
  double stop_distance_m = 0.005;   // the walk ends when the estimated CoM is this close to the goal [m]
  loop::PoseFilterParams filter;
  double robot_marker_radius_m = 0.12;  // the marker's disc (CeilingCameraParams)
  double search_radius_m = 0.3;         // the tracking window around the prediction [m]
  io::PlannerConfig planner;
  double step_r_m = 0.02;

  /// The settings a flag gives that the pilot checks (the planner and the
  /// link are their files'; the step is the gait's).
  template <typename Archive>
  static void Describe(Archive& a) {
    a(fields::field("replan_every", &PilotParams::replan_every).in(1, 1e9)
          .expect("a number of crab steps > 0").optional().flag("--replan-every")
          .doc("crab steps walked between replans"));
  }
};

/// What one frame gave.
struct FrameOutcome {
  // For the control ticks up to the next frame, then the walk predicted one
  // frame period further (superseded by the next frame's from its stamp on).
  std::vector<JointCommandMsg> commands;
  bool world_known = false;   // the goal and robot have been found
  bool robot_seen = false;
  Eigen::Vector2d robot_W_m = Eigen::Vector2d::Zero();  // the detection, when robot_seen
  bool replanned = false;
  /// The goal and obstacles were found again in this frame (after redetect()).
  bool world_redetected = false;
  std::optional<StopReason> ended;  // the walk ended at this frame
};

struct PilotSummary {
  std::uint64_t frames = 0, frames_without_robot = 0, commands = 0;
  int replans = 0, segments = 0;
  int redetections = 0;  // the world found again on request (redetect())
  Eigen::Vector3d pose_W = Eigen::Vector3d::Zero();  // the filter's last (x, y, psi)
  bool pose_known = false;
  double distance_to_goal_m = 0.0;  // of the estimated CoM, as the camera sees it
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  std::vector<CircleObstacle> obstacles;  // as detected
};

class Pilot {
 public:
  /// Throws ParamError for invalid parameters, camera or palette.
  Pilot(const RobotDescription& description, const vision::CameraModel& camera, const vision::Palette& palette,
        const PilotParams& params);
  ~Pilot();
  Pilot(const Pilot&) = delete;
  Pilot& operator=(const Pilot&) = delete;

  /// One frame (8-bit BGR, the camera's size) taken at robot time stamp_s;
  /// the next is expected period_s later. Frames come in time order (a
  /// frame's ticks already given are not given again).
  FrameOutcome onFrame(const cv::Mat& bgr, std::uint64_t frame_sequence, double stamp_s, double period_s);

  /// The robot restarted (a new session on the wire, its clock from 0 again):
  /// forget the world, the estimate and the walk; the next frames find them
  /// again and the walk resumes from the pose the camera sees.
  void resume();

  /// Look for the goal and the obstacles again, in the next frame that shows
  /// the goal and the robot (as the first look did), and walk on in the world
  /// found: the pose estimate and the walk's segment go on, and the next
  /// segment (at most replan_every crab steps later) is planned in the new
  /// world. Until such a frame comes, the old world stands.
  void redetect();

  /// Ends the walk from outside (stop, signal, camera or robot gone).
  void end(StopReason reason);
  std::optional<StopReason> ended() const;
  /// The command that keeps the robot standing where the gait last put it
  /// (the last command's joints, rates zero, every foot in stance).
  JointCommandMsg holdCommand(double stamp_s) const;

  const PilotSummary& summary() const;
  /// The (x, y, psi) estimate and its position standard deviation [m] after the last frame.
  std::optional<loop::PoseFilter::Pose> pose() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The robot detected in a tracking window of a full frame: the detector of
/// the closed loop's camera (loop/ceiling_camera.hpp) on an image it did not draw.
struct RobotFix {
  bool seen = false, heading_seen = false;
  Eigen::Vector2d p_W_m = Eigen::Vector2d::Zero();
  double sigma_m = 0.0, heading_rad = 0.0, heading_sigma_rad = 0.0;
};
RobotFix findRobot(const cv::Mat& bgr, const vision::CameraModel& camera, const vision::Palette& palette,
                   const Eigen::Vector2d& prediction_W, double prediction_heading_rad, double marker_radius_m,
                   double search_radius_m);

}  // namespace quadtrack::net
