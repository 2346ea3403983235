#pragma once
// One segment of the closed loop, the one home of its logic for the
// in-process loop (loop/closed_loop.hpp) and serve's pilot (net/pilot.hpp):
// plan from the estimated CoM to the goal, keep the first crab steps, and
// walk them in the frame of the estimated body pose (the body at its origin,
// heading along x); the next segment is shorter while the last ended off its
// plan (docs/commands/physics.md, docs/commands/serve.md).

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/loop/pose_filter.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::loop {

// Floors on the camera's standard deviations. The fits' own are noise only;
// a robot disc partly over the goal's disc (the last ~0.2 m of a walk) has its
// centre biased by up to 3 mm, its heading by up to 10 mrad over the 0.3 m
// marker: with a 1 mrad floor the 5-sigma gate then rejects the camera for
// frames on end.
constexpr double kCameraPositionFloor_m = 5e-4;
constexpr double kCameraHeadingFloor_rad = 3e-3;

/// The rotation by a [rad] in the floor plane.
Eigen::Matrix2d rotation2d(double a_rad);

/// The frame F a segment's gait is planned in: the estimated body pose.
struct SegmentFrame {
  Eigen::Vector2d origin_W = Eigen::Vector2d::Zero();
  double heading_rad = 0.0;
  Eigen::Vector2d toW(const Eigen::Vector2d& p_F) const;
  Eigen::Vector2d toF(const Eigen::Vector2d& p_W) const;
};

/// The CoM of a body at pose (x, y, psi) in W whose CoM is com_B in its own frame.
Eigen::Vector2d comOfPose(const PoseFilter::Pose& pose_W, const Eigen::Vector2d& com_B_m);

/// Whether world.start_W is inside (or on) one of world.obstacles.
bool startInsideObstacle(const Scenario& world);

/// The crab steps of the plan from world.start_W to world.goal_W, the first
/// max_steps of them (all without max_steps). The plan ends within
/// stop_distance/2 of the goal, above the descent's floor (goalToleranceFloor).
std::vector<CrabStep> segmentSteps(Scenario world, double stop_distance_m, std::optional<std::size_t> max_steps);

/// The walk of steps (in W) in frame F: its goal the last step's end, or the
/// CoM where the body stands (com_B) when there is no step.
WalkPlan segmentWalkPlan(const std::vector<CrabStep>& steps_W, const SegmentFrame& frame, const Eigen::Vector2d& com_B_m);

/// The crab steps of the next segment: halved (at least 1) when the last one
/// ended more than replan_threshold from where its plan put the body, else
/// replan_every.
int nextStepsPerSegment(double off_plan_m, double replan_threshold_m, int steps_per_segment, int replan_every);

/// A camera fix into the filter, its standard deviations floored; the heading
/// only when one is given. True when the filter took the heading (the gate
/// can reject it).
bool updateFromCamera(PoseFilter& filter, const Eigen::Vector2d& p_W_m, double sigma_m,
                      std::optional<double> heading_rad, double heading_sigma_rad);

}  // namespace quadtrack::loop
