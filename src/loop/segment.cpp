#include "quadtrack/loop/segment.hpp"

#include <algorithm>
#include <cmath>

#include "quadtrack/plan/planner.hpp"

namespace quadtrack::loop {

Eigen::Matrix2d rotation2d(double a_rad) {
  Eigen::Matrix2d R;
  R << std::cos(a_rad), -std::sin(a_rad), std::sin(a_rad), std::cos(a_rad);
  return R;
}

Eigen::Vector2d SegmentFrame::toW(const Eigen::Vector2d& p_F) const { return origin_W + rotation2d(heading_rad) * p_F; }

Eigen::Vector2d SegmentFrame::toF(const Eigen::Vector2d& p_W) const {
  return rotation2d(heading_rad).transpose() * (p_W - origin_W);
}

Eigen::Vector2d comOfPose(const PoseFilter::Pose& pose_W, const Eigen::Vector2d& com_B_m) {
  return pose_W.head<2>() + rotation2d(pose_W(2)) * com_B_m;
}

bool startInsideObstacle(const Scenario& world) {
  for (const CircleObstacle& o : world.obstacles)
    if ((world.start_W - o.center_W).norm() <= o.radius_m) return true;
  return false;
}

std::vector<CrabStep> segmentSteps(Scenario world, double stop_distance_m, std::optional<std::size_t> max_steps) {
  world.planner.goal_tolerance_m = std::max(1.01 * goalToleranceFloor(world.field, world.planner),
                                            std::min(world.planner.goal_tolerance_m, 0.5 * stop_distance_m));
  const PlanResult path = plan(makeField(world), world.planner, world.start_W);
  std::vector<CrabStep> steps = discretizePath(path.path_W, world.step_r_m);
  if (max_steps && steps.size() > *max_steps) steps.resize(*max_steps);
  return steps;
}

WalkPlan segmentWalkPlan(const std::vector<CrabStep>& steps_W, const SegmentFrame& frame, const Eigen::Vector2d& com_B_m) {
  WalkPlan walk_plan;
  for (const CrabStep& s : steps_W) {
    CrabStep f = s;
    f.start_W = frame.toF(s.start_W);
    f.end_W = frame.toF(s.end_W);
    const Eigen::Vector2d d = f.end_W - f.start_W;
    f.r_m = d.norm();
    f.beta_rad = std::atan2(d.x(), d.y());
    walk_plan.steps.push_back(f);
  }
  // In F the body origin is at 0: standing, the CoM is at com_B.
  walk_plan.goal_W = walk_plan.steps.empty() ? com_B_m : walk_plan.steps.back().end_W;
  return walk_plan;
}

int nextStepsPerSegment(double off_plan_m, double replan_threshold_m, int steps_per_segment, int replan_every) {
  return off_plan_m > replan_threshold_m ? std::max(1, steps_per_segment / 2) : replan_every;
}

bool updateFromCamera(PoseFilter& filter, const Eigen::Vector2d& p_W_m, double sigma_m,
                      std::optional<double> heading_rad, double heading_sigma_rad) {
  if (heading_rad)
    return filter.updatePose(p_W_m, *heading_rad, std::max(sigma_m, kCameraPositionFloor_m),
                             std::max(heading_sigma_rad, kCameraHeadingFloor_rad));
  filter.updatePosition(p_W_m, std::max(sigma_m, kCameraPositionFloor_m));
  return false;
}

}  // namespace quadtrack::loop
