#include "quadtrack/vision/walk_animation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "quadtrack/vision/video.hpp"
#include "quadtrack/walk/stability.hpp"

namespace quadtrack::vision {

namespace {

const cv::Scalar kWhite(255, 255, 255), kGrid(232, 232, 232), kPath(170, 170, 170),
    kObstacle(40, 40, 40), kBody(200, 140, 60), kLeg(60, 60, 60), kStance(30, 30, 200),
    kSwing(30, 160, 30), kPolygon(255, 215, 160), kGood(0, 150, 0), kBad(0, 0, 220),
    kFoothold(150, 150, 230);

struct View {
  Eigen::Vector2d center;
  double px_per_m;
  cv::Point2d origin;  // pixel of `center`

  cv::Point at(const Eigen::Vector2d& p) const {
    return cv::Point(static_cast<int>(std::lround(origin.x + (p.x() - center.x()) * px_per_m)),
                     static_cast<int>(std::lround(origin.y - (p.y() - center.y()) * px_per_m)));
  }
};

// The leg's joints (hip, joint 2, joint 3, foot) on the floor, from eq. (9)'s chain.
std::vector<Eigen::Vector2d> legPoints(const RobotLeg& leg, const Eigen::Vector3d& p_WB,
                                       const Eigen::Vector3d& q) {
  const Eigen::Vector3d th = q + leg.leg.theta_offset_rad;
  const Eigen::Vector3d& a = leg.leg.a_m;
  const Eigen::Vector3d u(std::cos(th(0)), std::sin(th(0)), 0.0);
  const Eigen::Vector3d j2 = a(0) * u;
  const Eigen::Vector3d j3 = j2 + a(1) * std::cos(th(1)) * u + Eigen::Vector3d(0, 0, -a(1) * std::sin(th(1)));
  const Eigen::Vector3d foot = footPosition(leg.leg, q);
  std::vector<Eigen::Vector2d> pts;
  for (const Eigen::Vector3d& p_H : {Eigen::Vector3d::Zero().eval(), j2, j3, foot})
    pts.push_back((p_WB + hipToBody(leg, p_H)).head<2>());
  return pts;
}

void drawWorld(cv::Mat& img, const View& v, const Scenario& sc,
               const std::vector<Eigen::Vector2d>& path, int line) {
  for (std::size_t i = 1; i < path.size(); ++i)
    cv::line(img, v.at(path[i - 1]), v.at(path[i]), kPath, line, cv::LINE_AA);
  for (const CircleObstacle& o : sc.obstacles)
    cv::circle(img, v.at(o.center_W), std::max(1, static_cast<int>(o.radius_m * v.px_per_m)),
               kObstacle, cv::FILLED, cv::LINE_AA);
}

void drawFrame(cv::Mat& img, const WalkVideoParams& p, const Scenario& sc,
               const std::vector<Eigen::Vector2d>& path, const RobotDescription& robot,
               const WalkResult& w, const WalkSample& s, const Eigen::Vector4d& arena,
               const char* speed) {
  img.setTo(kWhite);
  const Eigen::Vector2d com = s.com_W.head<2>();
  const View v{com, p.width_px / p.view_width_m, cv::Point2d(p.width_px / 2.0, p.height_px / 2.0)};
  // A 10 cm grid fixed to the floor shows the motion.
  const double half_w = 0.5 * p.view_width_m, half_h = half_w * p.height_px / p.width_px;
  for (double x = std::floor((com.x() - half_w) * 10) / 10; x <= com.x() + half_w; x += 0.1)
    cv::line(img, v.at({x, com.y() - half_h}), v.at({x, com.y() + half_h}), kGrid, 1);
  for (double y = std::floor((com.y() - half_h) * 10) / 10; y <= com.y() + half_h; y += 0.1)
    cv::line(img, v.at({com.x() - half_w, y}), v.at({com.x() + half_w, y}), kGrid, 1);
  drawWorld(img, v, sc, path, 2);
  for (const std::vector<Foothold>& fs : w.schedule.footholds)
    for (const Foothold& f : fs)
      if ((f.p_W.head<2>() - com).cwiseAbs().maxCoeff() < p.view_width_m)
        cv::circle(img, v.at(f.p_W.head<2>()), 3, kFoothold, cv::FILLED, cv::LINE_AA);
  std::vector<Eigen::Vector2d> stance;
  for (const LegSample& l : s.legs)
    if (l.stance) stance.push_back(l.p_W.head<2>());
  const std::vector<Eigen::Vector2d> hull = supportPolygon(stance);
  std::vector<cv::Point> poly;
  for (const Eigen::Vector2d& h : hull) poly.push_back(v.at(h));
  if (poly.size() >= 3) cv::fillConvexPoly(img, poly, kPolygon, cv::LINE_AA);
  if (poly.size() >= 2) cv::polylines(img, poly, true, kPolygon * 0.7, 2, cv::LINE_AA);
  // Body box (orientation constant, R_WB = I).
  const Eigen::Vector2d half = 0.5 * robot.robot.body.size_m.head<2>();
  const Eigen::Vector2d b = s.p_WB.head<2>();
  cv::rectangle(img, v.at(b + Eigen::Vector2d(-half.x(), half.y())),
                v.at(b + Eigen::Vector2d(half.x(), -half.y())), kBody, 3, cv::LINE_AA);
  cv::arrowedLine(img, v.at(b), v.at(b + Eigen::Vector2d(half.x(), 0.0)), kBody, 2, cv::LINE_AA);
  for (int i = 0; i < kWalkLegs; ++i) {
    const LegSample& l = s.legs[i];
    const std::vector<Eigen::Vector2d> pts = legPoints(robot.robot.legs[i], s.p_WB, l.q_rad);
    for (std::size_t k = 1; k < pts.size(); ++k)
      cv::line(img, v.at(pts[k - 1]), v.at(pts[k]), kLeg, 3, cv::LINE_AA);
    cv::circle(img, v.at(pts.front()), 5, kLeg, cv::FILLED, cv::LINE_AA);
    if (l.stance) {
      cv::circle(img, v.at(l.p_W.head<2>()), 8, kStance, cv::FILLED, cv::LINE_AA);
    } else {
      cv::circle(img, v.at(l.p_W.head<2>()), 8, kSwing, 3, cv::LINE_AA);
    }
  }
  const bool ok = s.margin_m >= robot.gait.min_margin_m;
  cv::circle(img, v.at(com), 7, ok ? kGood : kBad, cv::FILLED, cv::LINE_AA);
  cv::drawMarker(img, v.at(com), kWhite, cv::MARKER_CROSS, 10, 2);
  // Corner map of the whole arena.
  const int mw = p.width_px / 4;
  const double span = std::max(arena(1) - arena(0), arena(3) - arena(2));
  const View m{Eigen::Vector2d(0.5 * (arena(0) + arena(1)), 0.5 * (arena(2) + arena(3))),
               mw / span, cv::Point2d(p.width_px - mw / 2.0 - 10, mw / 2.0 + 10)};
  cv::rectangle(img, cv::Point(p.width_px - mw - 10, 10), cv::Point(p.width_px - 10, mw + 10),
                kWhite, cv::FILLED);
  cv::rectangle(img, cv::Point(p.width_px - mw - 10, 10), cv::Point(p.width_px - 10, mw + 10),
                kLeg, 1);
  drawWorld(img, m, sc, path, 1);
  cv::circle(img, m.at(com), 4, kBody, cv::FILLED, cv::LINE_AA);
  char text[160];
  std::snprintf(text, sizeof text, "t = %7.2f s   %s   margin %+.4f m   cycle %d", s.t_s, speed,
                s.margin_m, s.cycle);
  cv::putText(img, text, cv::Point(12, p.height_px - 16), cv::FONT_HERSHEY_SIMPLEX, 0.7,
              ok ? cv::Scalar(0, 0, 0) : kBad, 2, cv::LINE_AA);
  cv::putText(img, "quadtrack walk: stance feet filled, swing feet open, support polygon shaded",
              cv::Point(12, 28), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

}  // namespace

WalkVideoReport writeWalkAnimation(const std::string& path, const Scenario& scenario,
                                   const std::vector<Eigen::Vector2d>& path_W,
                                   const RobotDescription& robot, const WalkResult& walk,
                                   const WalkVideoParams& params) {
  WalkVideoReport report;
  if (walk.samples.size() < 2) {
    report.error = "no recorded samples";
    return report;
  }
  Mp4Writer writer(path, params.fps, cv::Size(params.width_px, params.height_px));
  if (!writer.error().empty()) {
    report.error = writer.error();
    return report;
  }
  Eigen::Vector4d arena(scenario.start_W.x(), scenario.start_W.x(), scenario.start_W.y(),
                        scenario.start_W.y());
  const auto grow = [&](const Eigen::Vector2d& q, double pad) {
    arena(0) = std::min(arena(0), q.x() - pad);
    arena(1) = std::max(arena(1), q.x() + pad);
    arena(2) = std::min(arena(2), q.y() - pad);
    arena(3) = std::max(arena(3), q.y() + pad);
  };
  grow(scenario.goal_W, 0.5);
  for (const CircleObstacle& o : scenario.obstacles) grow(o.center_W, o.radius_m + 0.2);
  for (const Eigen::Vector2d& q : path_W) grow(q, 0.3);

  cv::Mat img(params.height_px, params.width_px, CV_8UC3);
  const double t0 = walk.samples.front().t_s;
  const double frame_dt = 1.0 / params.fps;
  double next_detail = t0, next_lapse = t0 + params.detail_s;
  const double T = walk.schedule.gait.cycle_time_s;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    const WalkSample& s = walk.samples[k];
    const bool last = k + 1 == walk.samples.size();
    const char* speed = nullptr;
    if (s.t_s < t0 + params.detail_s) {
      if (s.t_s + 1e-9 < next_detail && !last) continue;
      next_detail += frame_dt;
      speed = "real time";
    } else {
      if (s.t_s + 1e-9 < next_lapse && !last) continue;
      next_lapse += T;
      speed = "time-lapse: one frame per cycle";
    }
    drawFrame(img, params, scenario, path_W, robot, walk, s, arena, speed);
    writer.write(img);
    ++report.frames;
  }
  // The last frame held for a second.
  for (int i = 0; i < static_cast<int>(params.fps); ++i, ++report.frames) writer.write(img);
  report.error = writer.finish();
  if (!report.error.empty()) return report;
  report.written = true;
  report.seconds = report.frames / params.fps;
  return report;
}

}  // namespace quadtrack::vision
