#include "quadtrack/net/pilot.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/loop/segment.hpp"
#include "quadtrack/vision/camera_window.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/image_run.hpp"
#include "quadtrack/vision/render.hpp"

namespace quadtrack::net {

const char* stopReasonName(StopReason r) { return fields::nameOf(r); }

int exitCode(StopReason r) {
  return r == StopReason::kGoal || r == StopReason::kStop || r == StopReason::kSignal ? 0 : 1;
}

RobotFix findRobot(const cv::Mat& bgr, const vision::CameraModel& camera, const vision::Palette& palette,
                   const Eigen::Vector2d& prediction_W, double prediction_heading_rad, double marker_radius_m,
                   double search_radius_m) {
  RobotFix out;
  const vision::Scene marker = vision::robotMarkerScene(prediction_W, prediction_heading_rad, palette, marker_radius_m);
  cv::Rect window;
  for (const vision::SceneDisc& d : marker.discs)
    window |= vision::windowAroundDisc(camera, d.center_W, d.radius_m + search_radius_m);
  for (const vision::SceneAruco& a : marker.arucos) window |= vision::windowAroundDisc(camera, a.center_W, a.side_m + search_radius_m);
  if (window.width < 8 || window.height < 8) return out;
  const vision::CameraModel cam = vision::windowCamera(camera, window);
  const vision::DetectionResult found = vision::detectObjects(bgr(window).clone(), palette, &cam);
  const bool heading_marker = palette.robot_marker.kind == vision::MarkerKind::kAruco ||
                              std::any_of(palette.classes.begin(), palette.classes.end(),
                                          [](const vision::ColorClass& c) { return c.role == vision::Role::kHeading; });
  if (heading_marker && found.robot.found() && found.robot.on_floor) {
    out.seen = out.heading_seen = true;
    out.p_W_m = found.robot.position;
    out.sigma_m = std::max(found.robot.position_std, 1e-4);
    out.heading_rad = found.robot.heading_rad;
    out.heading_sigma_rad = found.robot.heading_std_rad;
    return out;
  }
  if (palette.robot_marker.kind != vision::MarkerKind::kDiscs) return out;
  double best = 1e18;
  for (const vision::DetectedObject& o : found.objects) {
    if (o.role != vision::Role::kRobot || o.partial || !o.world) continue;
    const double d = (o.world->center_W - prediction_W).norm();
    if (d >= best) continue;
    best = d;
    out.seen = true;
    out.p_W_m = o.world->center_W;
    out.sigma_m = std::max(o.world->fit_rms_m, 1e-4) / std::sqrt(std::max(o.edge_points, 2) / 2.0);
  }
  return out;
}

struct Pilot::Impl {
  RobotDescription description;
  vision::CameraModel camera;
  vision::Palette palette;
  PilotParams params;
  Scenario world;  // goal and obstacles as detected
  bool world_known = false;
  bool redetect_asked = false;
  std::optional<loop::PoseFilter> filter;
  bool use_heading = false;
  std::optional<Walker> walker;
  loop::SegmentFrame frame;
  bool stand = false;
  long stand_left = 0;
  int steps_per_segment = 10;
  double first_frame_s = 0.0, last_seen_s = 0.0, t_start_s = 0.0;
  bool any_frame = false;
  long tick = 0;  // the next control tick, at t_start + tick / control_rate
  int steps_per_tick = 10;
  Eigen::Vector2d body_F_at_frame = Eigen::Vector2d::Zero();
  std::optional<StopReason> ended;
  std::optional<JointCommandMsg> last_command;
  std::uint64_t session = 0, sequence = 0;  // the server stamps its own session and numbering on sending
  PilotSummary summary;

  double tickTime(long n) const { return t_start_s + static_cast<double>(n) / params.link.control_rate_hz; }

  Eigen::Vector2d comEstimate() const {
    return loop::comOfPose(filter->pose(), description.robot.body.com_B_m.head<2>());
  }

  // A segment as the closed loop plans it (loop/segment.hpp), from the estimate.
  void startSegment() {
    const loop::PoseFilter::Pose pose = filter->pose();
    const Eigen::Vector2d com_est = comEstimate();
    if (summary.segments > 0 && (com_est - world.goal_W).norm() <= params.stop_distance_m) {
      ended = StopReason::kGoal;
      return;
    }
    Scenario w = world;
    w.step_r_m = walkStepLength(description, world.step_r_m);
    w.start_W = com_est;
    const bool blocked = loop::startInsideObstacle(w);
    std::vector<CrabStep> steps;
    if (!blocked)
      steps = loop::segmentSteps(w, params.stop_distance_m, static_cast<std::size_t>(steps_per_segment));
    if (!blocked && steps.empty()) {
      ended = StopReason::kGoal;
      return;
    }
    frame = loop::SegmentFrame{pose.head<2>(), pose(2)};
    const WalkPlan walk_plan = loop::segmentWalkPlan(steps, frame, description.robot.body.com_B_m.head<2>());
    walker.emplace(description, planGait(description, walk_plan));
    ++summary.segments;
    if (summary.segments > 1) ++summary.replans;
    body_F_at_frame = walker->sample().p_WB.head<2>();
    stand = walk_plan.steps.empty();
    stand_left = stand ? std::lround(description.gait.cycle_time_s / description.controller.dt_s) : 0;
  }

  bool segmentDone() const { return !walker || (stand ? stand_left <= 0 : walker->finished()); }

  void endSegment() {
    const double off = (filter->pose().head<2>() - frame.toW(walker->sample().p_WB.head<2>())).norm();
    steps_per_segment = loop::nextStepsPerSegment(off, params.replan_threshold_m, steps_per_segment, params.replan_every);
  }

  bool withinLimits(const JointCommandMsg& c) const {
    const double max_speed = description.controller.max_joint_speed_rad_s;
    for (std::size_t i = 0; i < description.robot.legs.size(); ++i) {
      const LegParams& leg = description.robot.legs[i].leg;
      for (int j = 0; j < 3; ++j) {
        const double q = c.q_rad[3 * i + static_cast<std::size_t>(j)];
        const double qdot = c.qdot_rad_s[3 * i + static_cast<std::size_t>(j)];
        if (q < leg.q_min_rad(j) - 1e-9 || q > leg.q_max_rad(j) + 1e-9 || std::abs(qdot) > max_speed + 1e-9) return false;
      }
    }
    return true;
  }

  JointCommandMsg command(const Walker& w, bool standing, double stamp_s, std::uint64_t frame_sequence) {
    JointCommandMsg c;
    c.header = Header{session, ++sequence, stamp_s};
    const WalkSample& s = w.sample();
    for (std::size_t i = 0; i < description.robot.legs.size(); ++i) {
      for (int j = 0; j < 3; ++j) {
        c.q_rad.push_back(s.legs[i].q_rad(j));
        c.qdot_rad_s.push_back(standing ? 0.0 : s.legs[i].qdot_rad_s(j));
      }
      c.stance.push_back(standing || s.legs[i].stance);
    }
    c.frame_sequence = frame_sequence;
    return c;
  }

  // One control tick of a walker (the segment's, or a copy predicting further).
  void advance(Walker& w, bool standing, long& standing_left) const {
    for (int k = 0; k < steps_per_tick; ++k) {
      if (standing) {
        --standing_left;
      } else if (!w.finished()) {
        w.step();
      }
    }
  }

  // The walk predicted one frame period beyond the next frame, on a copy of
  // the walker: a robot whose next batch comes late (the frame drawn, sent,
  // worked on, the commands' way back) still has a command for now, and the
  // next frame's batch replaces these from its stamp on. The prediction stops
  // at the segment's end (the next segment is planned from the next frame's
  // estimate) and before a command outside the limits (none is ever sent).
  void predict(double until_s, std::uint64_t frame_sequence, std::vector<JointCommandMsg>& out) {
    Walker w = *walker;
    bool standing = stand;
    long standing_left = stand_left;
    for (long n = tick; tickTime(n) < until_s - 1e-9; ++n) {
      if (standing ? standing_left <= 0 : w.finished()) break;
      JointCommandMsg c = command(w, standing, tickTime(n), frame_sequence);
      if (!withinLimits(c)) break;
      out.push_back(std::move(c));
      advance(w, standing, standing_left);
    }
  }

  void updateFilter(const cv::Mat& bgr, double stamp_s, FrameOutcome& out) {
    const Eigen::Vector2d body_F = walker->sample().p_WB.head<2>();
    filter->predict(body_F - body_F_at_frame);
    body_F_at_frame = body_F;
    const RobotFix fix = findRobot(bgr, camera, palette, filter->pose().head<2>(), filter->pose()(2),
                                   params.robot_marker_radius_m, params.search_radius_m);
    out.robot_seen = fix.seen;
    out.robot_W_m = fix.p_W_m;
    if (fix.seen)
      loop::updateFromCamera(*filter, fix.p_W_m, fix.sigma_m,
                             use_heading && fix.heading_seen ? std::optional<double>(fix.heading_rad) : std::nullopt,
                             fix.heading_sigma_rad);
    if (fix.seen) last_seen_s = stamp_s;
  }

  // The world as run --image reads it, when the frame shows the goal and the robot.
  std::optional<Scenario> detectWorld(const cv::Mat& bgr, vision::DetectionResult& d) const {
    d = vision::detectObjects(bgr, palette, &camera);
    Scenario base;
    base.field = params.planner.field;
    base.planner = params.planner.planner;
    base.step_r_m = params.step_r_m;
    try {
      return vision::scenarioFromDetections(d, base);
    } catch (const ParamError&) {
      return std::nullopt;  // not yet: the goal or the robot is not in view
    }
  }

  // redetect(): the goal and obstacles of this frame, if it shows them; the
  // estimate and the segment under way are kept, and the next segment starts
  // from the estimate (startSegment) in this world.
  bool redetectWorld(const cv::Mat& bgr) {
    vision::DetectionResult d;
    const std::optional<Scenario> found = detectWorld(bgr, d);
    if (!found) return false;
    world.goal_W = found->goal_W;
    world.obstacles = found->obstacles;
    summary.goal_W = world.goal_W;
    summary.obstacles = world.obstacles;
    ++summary.redetections;
    return true;
  }

  // The first frame that shows the goal and the robot: the world, the filter's start.
  bool findWorld(const cv::Mat& bgr, double stamp_s) {
    vision::DetectionResult d;
    const std::optional<Scenario> found = detectWorld(bgr, d);
    if (!found) return false;
    world = *found;
    redetect_asked = false;  // this is a first look
    use_heading = d.robot.found() && d.robot.on_floor;
    const double heading = use_heading ? d.robot.heading_rad : 0.0;
    // start_W is the marker's centre: the body origin.
    filter.emplace(loop::PoseFilter::Pose(world.start_W.x(), world.start_W.y(), heading), params.filter);
    world_known = true;
    last_seen_s = t_start_s = stamp_s;
    summary.goal_W = world.goal_W;
    summary.obstacles = world.obstacles;
    return true;
  }
};

Pilot::Pilot(const RobotDescription& description, const vision::CameraModel& camera, const vision::Palette& palette,
             const PilotParams& params)
    : impl_(std::make_unique<Impl>()) {
  validate(params.link);
  vision::validate(camera);
  vision::validate(palette);
  fields::validate(params, "");
  Impl& m = *impl_;
  m.description = description;
  m.camera = camera;
  m.palette = palette;
  m.params = params;
  m.steps_per_segment = params.replan_every;
  const double per_tick = 1.0 / params.link.control_rate_hz / description.controller.dt_s;
  m.steps_per_tick = static_cast<int>(std::lround(per_tick));
  if (m.steps_per_tick < 1 || std::abs(per_tick - m.steps_per_tick) > 1e-6)
    throw ParamError("link.control_rate", "a rate whose period is a whole number of controller.dt steps",
                     formatNumber(params.link.control_rate_hz) + " Hz with dt " +
                         formatNumber(description.controller.dt_s) + " s");
}

Pilot::~Pilot() = default;

FrameOutcome Pilot::onFrame(const cv::Mat& bgr, std::uint64_t frame_sequence, double stamp_s, double period_s) {
  Impl& m = *impl_;
  FrameOutcome out;
  ++m.summary.frames;
  if (m.ended) return out;
  if (!m.any_frame) m.any_frame = true, m.first_frame_s = stamp_s;
  if (bgr.type() != CV_8UC3 || bgr.cols != m.camera.width_px || bgr.rows != m.camera.height_px)
    throw ParamError("frame", std::to_string(m.camera.width_px) + "x" + std::to_string(m.camera.height_px) + " BGR8",
                     std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows));
  if (!m.world_known) {
    if (!m.findWorld(bgr, stamp_s)) {
      ++m.summary.frames_without_robot;
      if (stamp_s - m.first_frame_s > m.params.link.pose_timeout_s) out.ended = m.ended = StopReason::kPoseLost;
      return out;
    }
    out.robot_seen = true;
    out.robot_W_m = m.world.start_W;
    m.startSegment();
    out.replanned = true;
  } else {
    m.updateFilter(bgr, stamp_s, out);
    if (!out.robot_seen) ++m.summary.frames_without_robot;
    if (m.redetect_asked && m.redetectWorld(bgr)) {
      m.redetect_asked = false;
      out.world_redetected = true;
    }
    if (stamp_s - m.last_seen_s > m.params.link.pose_timeout_s) m.ended = StopReason::kPoseLost;
  }
  out.world_known = true;
  // The control ticks up to the next frame.
  while (!m.ended && m.tickTime(m.tick) < stamp_s + period_s - 1e-9) {
    if (m.segmentDone()) {
      if (m.walker) m.endSegment();
      const int before = m.summary.segments;
      m.startSegment();
      if (m.ended) break;
      out.replanned |= m.summary.segments > before;
    }
    const double t = m.tickTime(m.tick);
    if (t >= stamp_s - 1e-9) {
      JointCommandMsg c = m.command(*m.walker, m.stand, t, frame_sequence);
      if (!m.withinLimits(c)) {
        m.ended = StopReason::kLimits;
        break;
      }
      m.last_command = c;
      out.commands.push_back(std::move(c));
    }
    m.advance(*m.walker, m.stand, m.stand_left);
    ++m.tick;
  }
  if (!m.ended && m.walker && !out.commands.empty()) m.predict(stamp_s + 2.0 * period_s, frame_sequence, out.commands);
  if (!out.commands.empty()) out.commands.back().last_for_frame = true;
  m.summary.commands += out.commands.size();
  m.summary.pose_known = true;
  m.summary.pose_W = m.filter->pose();
  m.summary.distance_to_goal_m = (m.comEstimate() - m.world.goal_W).norm();
  out.ended = m.ended;
  return out;
}

void Pilot::resume() {
  Impl& m = *impl_;
  m.world_known = false;
  m.redetect_asked = false;  // the world is looked for afresh anyway
  m.any_frame = false;
  m.filter.reset();
  m.walker.reset();
  m.stand = false;
  m.tick = 0;
  m.steps_per_segment = m.params.replan_every;
}

void Pilot::redetect() { impl_->redetect_asked = true; }

void Pilot::end(StopReason reason) {
  if (!impl_->ended) impl_->ended = reason;
}

std::optional<StopReason> Pilot::ended() const { return impl_->ended; }

JointCommandMsg Pilot::holdCommand(double stamp_s) const {
  const Impl& m = *impl_;
  JointCommandMsg c;
  c.header = Header{m.session, ++impl_->sequence, stamp_s};
  for (std::size_t i = 0; i < m.description.robot.legs.size(); ++i) {
    const Eigen::Vector3d q = m.last_command ? Eigen::Vector3d(m.last_command->q_rad[3 * i], m.last_command->q_rad[3 * i + 1],
                                                               m.last_command->q_rad[3 * i + 2])
                                             : m.description.robot.legs[i].leg.home_rad;
    for (int j = 0; j < 3; ++j) {
      c.q_rad.push_back(q(j));
      c.qdot_rad_s.push_back(0.0);
    }
    c.stance.push_back(true);
  }
  c.last_for_frame = true;
  return c;
}

const PilotSummary& Pilot::summary() const { return impl_->summary; }

std::optional<loop::PoseFilter::Pose> Pilot::pose() const {
  if (!impl_->filter) return std::nullopt;
  return impl_->filter->pose();
}

}  // namespace quadtrack::net
