#include "quadtrack/loop/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/cpu_time.hpp"
#include "quadtrack/common/geometry.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/loop/segment.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/physics/walking_robot.hpp"

namespace quadtrack::loop {
namespace {

using Clock = std::chrono::steady_clock;

// A moving obstacle as the camera follows it: first and last sighting.
struct Track {
  bool seen = false;
  double t_first = 0.0, t_last = 0.0;
  Eigen::Vector2d first = Eigen::Vector2d::Zero(), last = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity() const {
    return t_last - t_first > 0.5 ? Eigen::Vector2d((last - first) / (t_last - t_first)) : Eigen::Vector2d::Zero();
  }
  Eigen::Vector2d at(double t) const { return last + velocity() * (t - t_last); }
};

}  // namespace

void validate(const ClosedLoopParams& p) { fields::validate(p, ""); }

void requireCameraSees(const vision::CameraModel& camera, const Scenario& scenario) {
  const double margin_px = 4.0;
  const auto sees = [&](const Eigen::Vector2d& p_W) {
    const auto px = vision::floorToPixel(camera, p_W);
    return px && px->x() >= margin_px && px->y() >= margin_px &&
           px->x() <= camera.width_px - 1 - margin_px && px->y() <= camera.height_px - 1 - margin_px;
  };
  // Keyed by the camera file's one section.
  if (!sees(scenario.start_W))
    throw ParamError(vision::kCameraSection, "a camera that sees the start", "start outside the image");
  if (!sees(scenario.goal_W))
    throw ParamError(vision::kCameraSection, "a camera that sees the goal", "goal outside the image");
}

ClosedLoopResult runClosedLoop(const RobotDescription& description, const physics::PhysicsParams& physics_params,
                               const Scenario& scenario, const std::vector<MovingDisc>& moving,
                               const std::vector<int>& moving_index, const vision::CameraModel& camera_model,
                               const vision::Palette& palette, const ClosedLoopParams& params) {
  validate(params);
  validate(scenario);
  const double cpu0 = cpuSeconds();
  const physics::PhysicsRobot robot = physics::physicsRobot(description, physics_params);
  std::vector<CircleObstacle> fixed;
  for (std::size_t i = 0; i < scenario.obstacles.size(); ++i)
    if (std::find(moving_index.begin(), moving_index.end(), static_cast<int>(i)) == moving_index.end())
      fixed.push_back(scenario.obstacles[i]);
  requireCameraSees(camera_model, scenario);
  CeilingCamera camera(camera_model, palette, fixed, scenario.goal_W, moving, params.camera);

  physics::Simulation sim(robot);
  std::vector<Eigen::Vector3d> home;
  for (const physics::PhysicsLeg& leg : robot.legs) home.push_back(leg.leg.home_rad);
  sim.reset(scenario.start_W, 0.0, home);
  sim.advanceTo(params.physics.settle_s);
  const double t0 = sim.time();
  const double dt = description.controller.dt_s;
  const double frame_dt = 1.0 / params.frame_rate_hz;
  physics::WalkMonitor monitor(robot, params.physics);

  ClosedLoopResult out;
  for (std::size_t i = 0; i < scenario.obstacles.size(); ++i) {
    const bool is_moving = std::find(moving_index.begin(), moving_index.end(), static_cast<int>(i)) != moving_index.end();
    out.clearances.push_back(ObstacleClearance{static_cast<int>(i), is_moving, std::numeric_limits<double>::infinity(), 0.0});
  }
  std::vector<Track> tracks(moving.size());
  auto movingCentre = [&](std::size_t i, double t) { return moving[i].at(t); };

  // The first frame: where the robot stands (heading 0 as placed).
  double t = 0.0;
  double render_ms = 0.0, detect_ms = 0.0, estimate_ms = 0.0;
  std::vector<Eigen::Vector2d> moving_prediction;
  for (const MovingDisc& d : moving) moving_prediction.push_back(d.center0_W_m);
  const bool use_heading = params.heading_feedback && camera.measuresHeading();
  out.heading_from_marker = use_heading;
  FrameMeasurement first = camera.capture(0.0, sim.state().p_WB_m.head<2>(), sim.state().yaw_rad(), scenario.start_W,
                                          0.0, moving_prediction);
  PoseFilter filter(PoseFilter::Pose(first.robot_seen ? first.robot_W_m.x() : scenario.start_W.x(),
                                     first.robot_seen ? first.robot_W_m.y() : scenario.start_W.y(),
                                     use_heading && first.heading_seen ? first.robot_heading_rad : 0.0),
                    params.filter);
  for (std::size_t i = 0; i < moving.size(); ++i)
    if (first.moving_seen[i]) tracks[i] = Track{true, 0.0, 0.0, first.moving_W_m[i], first.moving_W_m[i]};
  double next_frame = frame_dt;
  double error_sum = 0.0, heading_error_sum = 0.0;
  Eigen::Vector2d body_F_at_frame = Eigen::Vector2d::Zero();
  int steps_per_segment = params.replan_every;

  physics::JointCommand cmd;
  cmd.q_rad.resize(robot.legs.size());
  cmd.qdot_rad_s.resize(robot.legs.size());
  cmd.stance.resize(robot.legs.size());

  // One control sample: commands to the servos, measures, and a camera frame when one is due.
  auto controlSample = [&](const WalkSample& ws, const SegmentFrame& frame) {
    for (std::size_t i = 0; i < robot.legs.size(); ++i) {
      cmd.q_rad[i] = ws.legs[i].q_rad;
      cmd.qdot_rad_s[i] = ws.legs[i].qdot_rad_s;
      cmd.stance[i] = ws.legs[i].stance;
    }
    const Eigen::Vector2d com_W = frame.toW(ws.com_W.head<2>());
    cmd.com_W_m = Eigen::Vector3d(com_W.x(), com_W.y(), ws.com_W.z());
    const physics::SimState state = sim.state();
    monitor.observe(t, state, cmd, sim.positions());
    sim.command(cmd.q_rad, cmd.qdot_rad_s);
    for (ObstacleClearance& c : out.clearances) {
      const CircleObstacle& o = scenario.obstacles[static_cast<std::size_t>(c.obstacle)];
      Eigen::Vector2d centre = o.center_W;
      if (c.moving) {
        const auto at = std::find(moving_index.begin(), moving_index.end(), c.obstacle) - moving_index.begin();
        centre = movingCentre(static_cast<std::size_t>(at), t);
      }
      const double clearance = (state.com_body_W_m.head<2>() - centre).norm() - o.radius_m;
      if (clearance < c.min_clearance_m) c.min_clearance_m = clearance, c.t_s = t;
    }
    if (t + 1e-9 < next_frame) return;
    next_frame += frame_dt;

    // A camera frame: odometry since the last one, then the camera.
    const Clock::time_point e0 = Clock::now();
    const Eigen::Vector2d body_F = ws.p_WB.head<2>();
    // The body keeps F's axes in the gait: its displacement in F is the one in its own frame.
    filter.predict(body_F - body_F_at_frame);
    body_F_at_frame = body_F;
    double estimate = std::chrono::duration<double, std::milli>(Clock::now() - e0).count();
    for (std::size_t i = 0; i < moving.size(); ++i)
      moving_prediction[i] = tracks[i].seen ? tracks[i].at(t) : moving[i].center0_W_m;
    const FrameMeasurement m = camera.capture(t, state.p_WB_m.head<2>(), state.yaw_rad(), filter.pose().head<2>(),
                                              filter.pose()(2), moving_prediction);
    const Clock::time_point e1 = Clock::now();
    if (m.robot_seen) {
      const bool heading = use_heading && m.heading_seen;
      if (updateFromCamera(filter, m.robot_W_m, m.robot_sigma_m,
                           heading ? std::optional<double>(m.robot_heading_rad) : std::nullopt, m.robot_heading_sigma_rad))
        ++out.heading_measurements;
    } else {
      ++out.missed;
    }
    estimate += std::chrono::duration<double, std::milli>(Clock::now() - e1).count();
    for (std::size_t i = 0; i < moving.size(); ++i) {
      if (!m.moving_seen[i]) continue;
      if (!tracks[i].seen) tracks[i] = Track{true, t, t, m.moving_W_m[i], m.moving_W_m[i]};
      tracks[i].last = m.moving_W_m[i];
      tracks[i].t_last = t;
    }
    render_ms += m.render_ms;
    detect_ms += m.detect_ms;
    estimate_ms += estimate;
    ++out.frames;
    EstimateSample e{t, state.p_WB_m.head<2>(), filter.pose().head<2>(), state.yaw_rad(), filter.pose()(2), m.robot_seen};
    const double error = (e.estimate_W_m - e.true_W_m).norm();
    const double heading_error = std::abs(wrapAngle(e.estimate_heading_rad - e.true_heading_rad));
    out.max_estimation_error_m = std::max(out.max_estimation_error_m, error);
    out.max_heading_error_rad = std::max(out.max_heading_error_rad, heading_error);
    out.final_heading_error_rad = heading_error;
    out.max_yaw_rad = std::max(out.max_yaw_rad, std::abs(e.true_heading_rad));
    out.final_yaw_rad = e.true_heading_rad;
    error_sum += error;
    heading_error_sum += heading_error;
    out.estimates.push_back(e);
    if (params.animation_every > 0 && out.frames % params.animation_every == 0) {
      cv::Mat view = camera.lastImage();
      const auto px_true = vision::floorToPixel(camera_model, e.true_W_m);
      const auto px_est = vision::floorToPixel(camera_model, e.estimate_W_m);
      if (px_est) {
        cv::circle(view, cv::Point2d(px_est->x(), px_est->y()), 6, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
        const Eigen::Vector2d ahead = e.estimate_W_m + 0.3 * Eigen::Vector2d(std::cos(e.estimate_heading_rad), std::sin(e.estimate_heading_rad));
        if (const auto px_ahead = vision::floorToPixel(camera_model, ahead))
          cv::line(view, cv::Point2d(px_est->x(), px_est->y()), cv::Point2d(px_ahead->x(), px_ahead->y()), cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
      }
      (void)px_true;
      for (const Eigen::Vector2d& p : out.planned_W)
        if (const auto px = vision::floorToPixel(camera_model, p)) cv::circle(view, cv::Point2d(px->x(), px->y()), 1, cv::Scalar(40, 40, 40), cv::FILLED);
      cv::Mat small;
      cv::resize(view, small, cv::Size(view.cols / 2, view.rows / 2), 0, 0, cv::INTER_AREA);
      if (params.animation_sink)
        params.animation_sink(small);
      else
        out.animation.push_back(small);
    }
  };

  for (int segment = 0; segment < params.max_segments; ++segment) {
    const PoseFilter::Pose pose = filter.pose();
    const Eigen::Vector2d com_est = comOfPose(pose, robot.body.com_B_m.head<2>());
    if (segment > 0 && (!params.closed || (com_est - scenario.goal_W).norm() <= params.stop_distance_m)) break;
    // Plan from the estimate (the moving obstacles where they will be halfway through the segment).
    Scenario world = scenario;
    world.step_r_m = walkStepLength(description, scenario.step_r_m);
    // Open loop: the scenario's start, the camera never used.
    world.start_W = params.closed ? com_est : scenario.start_W;
    world.obstacles = fixed;
    const double segment_s = (steps_per_segment + 1) * description.gait.cycle_time_s;
    for (std::size_t i = 0; i < moving.size(); ++i) {
      const Track& track = tracks[i];
      if (!track.seen) continue;
      const Eigen::Vector2d v = track.velocity();
      world.obstacles.push_back(CircleObstacle{track.at(t + segment_s / 2), moving[i].radius_m + v.norm() * segment_s / 2});
    }
    // Already inside where an obstacle will pass: plan with it where it is
    // now, so that the field pushes the robot away; inside that too: stand.
    if (startInsideObstacle(world)) {
      world.obstacles = fixed;
      for (std::size_t i = 0; i < moving.size(); ++i)
        if (tracks[i].seen) world.obstacles.push_back(CircleObstacle{tracks[i].at(t), moving[i].radius_m});
    }
    const bool blocked = startInsideObstacle(world);
    std::vector<CrabStep> steps;
    if (!blocked)
      steps = segmentSteps(world, params.stop_distance_m,
                           params.closed ? std::optional<std::size_t>(static_cast<std::size_t>(steps_per_segment))
                                         : std::nullopt);
    if (!blocked && steps.empty()) break;  // already at the goal
    // The gait in the frame of the estimated body pose (the body at its origin, heading along x).
    const SegmentFrame frame = params.closed ? SegmentFrame{pose.head<2>(), pose(2)}
                                             : SegmentFrame{scenario.start_W - robot.body.com_B_m.head<2>(), 0.0};
    // (the CoM path starts at com_est = frame.toW(com_B): in F the body origin is at 0)
    const WalkPlan walk_plan = segmentWalkPlan(steps, frame, robot.body.com_B_m.head<2>());
    for (const CrabStep& s : steps) out.planned_W.push_back(s.end_W);
    const GaitSchedule schedule = planGait(description, walk_plan);
    Walker walker(description, schedule);
    ++out.segments;
    if (segment > 0) ++out.replans;
    body_F_at_frame = walker.sample().p_WB.head<2>();

    // The segment, one control sample at a time (standing one cycle when blocked).
    const bool stand = walk_plan.steps.empty();
    const long stand_samples = stand ? std::lround(description.gait.cycle_time_s / dt) : 0;
    for (long k = 0;; ++k) {
      if (k > 0) {
        if (stand ? k > stand_samples : walker.finished()) break;
        if (!stand) walker.step();
        t += dt;
        sim.advanceTo(t0 + t);
      }
      controlSample(walker.sample(), frame);
    }
    // How far the segment ended from where its plan put the body: shorter segments while off.
    const double off = (filter.pose().head<2>() - frame.toW(walker.sample().p_WB.head<2>())).norm();
    steps_per_segment = nextStepsPerSegment(off, params.replan_threshold_m, steps_per_segment, params.replan_every);
    if (!params.closed) break;
  }
  out.physics = monitor.finish();
  out.walk_time_s = t;
  const Eigen::Vector2d com_end = out.physics.report.final_com_W_m.head<2>();
  out.final_distance_m = (com_end - scenario.goal_W).norm();
  out.reached = out.final_distance_m <= WalkPlan{}.goal_tolerance_m;
  out.rejected = filter.rejected();
  if (out.frames > 0) {
    out.mean_estimation_error_m = error_sum / out.frames;
    out.mean_heading_error_rad = heading_error_sum / out.frames;
    out.mean_render_ms = render_ms / out.frames;
    out.mean_detect_ms = detect_ms / out.frames;
    out.mean_estimate_ms = estimate_ms / out.frames;
  }
  out.cpu_time_s = cpuSeconds() - cpu0;
  return out;
}

MovingObstacles movingObstacles(const Scenario& scenario) {
  MovingObstacles out;
  for (std::size_t i = 0; i < scenario.obstacles.size(); ++i) {
    const CircleObstacle& o = scenario.obstacles[i];
    if (o.velocity_W_m_s == Eigen::Vector2d::Zero()) continue;
    out.discs.push_back(MovingDisc{o.center_W, o.velocity_W_m_s, o.radius_m});
    out.index.push_back(static_cast<int>(i));
  }
  return out;
}

ClosedLoopResult runScenarioLoop(const RobotDescription& description, const physics::PhysicsParams& physics,
                                 const Scenario& scenario, const vision::CameraModel& camera,
                                 const vision::Palette& palette, const ClosedLoopParams& params) {
  const MovingObstacles moving = movingObstacles(scenario);
  return runClosedLoop(description, physics, scenario, moving.discs, moving.index, camera, palette, params);
}

}  // namespace quadtrack::loop
