#include "quadtrack/vision/overlay.hpp"

#include <cmath>
#include <optional>
#include <iomanip>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace quadtrack::vision {

namespace {

constexpr int kShift = 4;  // fractional bits of the drawing coordinates
constexpr double kSubpixel = 1 << kShift;
constexpr int kOutlineSamples = 96;  // vertices of a drawn disc outline

cv::Point fixedPoint(const Eigen::Vector2d& p) {
  return {cvRound(p.x() * kSubpixel), cvRound(p.y() * kSubpixel)};
}

cv::Scalar roleColor(Role role) {
  switch (role) {
    case Role::kObstacle:
      return {0, 255, 255};
    case Role::kGoal:
      return {255, 0, 255};
    case Role::kRobot:
      return {255, 255, 0};
    case Role::kHeading:
      return {255, 255, 0};
    case Role::kUnknown:
      return {200, 200, 200};
  }
  return {255, 255, 255};
}

void label(cv::Mat& image, const std::string& text, cv::Point at, const cv::Scalar& color) {
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double scale = 0.45;
  cv::putText(image, text, at, font, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(image, text, at, font, scale, color, 1, cv::LINE_AA);
}

// The outline of a floor circle in the image; empty when part of it is behind the camera.
std::vector<cv::Point> projectedCircle(const CameraModel& camera, const Eigen::Vector2d& c,
                                       double r) {
  std::vector<cv::Point> poly;
  for (int k = 0; k < kOutlineSamples; ++k) {
    const double a = 2.0 * M_PI * k / kOutlineSamples;
    const auto p = floorToPixel(camera, c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    if (!p) return {};
    poly.push_back(fixedPoint(*p));
  }
  return poly;
}

// An arrow from the robot's centre along its heading, 0.4 m long on the floor
// (40 px without a camera).
void drawRobotPose(cv::Mat& out, const RobotPose& pose, const CameraModel* camera) {
  if (!pose.found()) return;
  const Eigen::Vector2d ahead(std::cos(pose.heading_rad), std::sin(pose.heading_rad));
  std::optional<Eigen::Vector2d> from = pose.position, to = pose.position + 40.0 * ahead;
  if (pose.on_floor && camera) {
    from = floorToPixel(*camera, pose.position);
    to = floorToPixel(*camera, pose.position + 0.4 * ahead);
  }
  if (!from || !to) return;
  const cv::Point a = fixedPoint(*from), b = fixedPoint(*to);
  cv::arrowedLine(out, a, b, cv::Scalar(0, 0, 0), 4, cv::LINE_AA, kShift, 0.2);
  cv::arrowedLine(out, a, b, roleColor(Role::kRobot), 2, cv::LINE_AA, kShift, 0.2);
}

}  // namespace

cv::Mat drawDetections(const cv::Mat& bgr, const DetectionResult& result,
                       const CameraModel* camera) {
  cv::Mat out = bgr.clone();
  for (const DetectedObject& o : result.objects) {
    const cv::Scalar color = roleColor(o.role);
    const int thickness = o.partial ? 1 : 2;
    std::vector<cv::Point> outline;
    if (camera && o.world) outline = projectedCircle(*camera, o.world->center_W, o.world->radius_m);
    if (!outline.empty()) {
      cv::polylines(out, std::vector<std::vector<cv::Point>>{outline}, true, color, thickness,
                    cv::LINE_AA, kShift);
    } else {
      cv::circle(out, fixedPoint(o.center_px), cvRound(o.radius_px * kSubpixel), color, thickness,
                 cv::LINE_AA, kShift);
    }
    cv::drawMarker(out, cv::Point(cvRound(o.center_px.x()), cvRound(o.center_px.y())), color,
                   cv::MARKER_CROSS, 8, 1, cv::LINE_AA);
    std::ostringstream text;
    text << std::fixed << std::setprecision(1) << o.name << " r=" << o.radius_px << "px";
    if (o.world) {
      text << std::setprecision(2) << " (" << o.world->center_W.x() << ", " << o.world->center_W.y()
           << ") m r=" << o.world->radius_m << " m";
    }
    if (o.partial) text << " partial";
    if (o.split) text << " split";
    label(out, text.str(),
          cv::Point(cvRound(o.center_px.x() + o.radius_px * 0.7 + 4),
                    cvRound(o.center_px.y() - o.radius_px * 0.7)),
          color);
  }
  drawRobotPose(out, result.robot, camera);
  return out;
}

cv::Mat drawPlan(const cv::Mat& bgr, const DetectionResult& result, const CameraModel& camera,
                 const std::vector<Eigen::Vector2d>& path_W,
                 const std::vector<Eigen::Vector2d>& step_ends_W) {
  cv::Mat out = drawDetections(bgr, result, &camera);
  std::vector<cv::Point> line;
  for (const Eigen::Vector2d& p : path_W) {
    if (const auto px = floorToPixel(camera, p)) line.push_back(fixedPoint(*px));
  }
  if (line.size() >= 2) {
    cv::polylines(out, std::vector<std::vector<cv::Point>>{line}, false, cv::Scalar(0, 0, 0), 4,
                  cv::LINE_AA, kShift);
    cv::polylines(out, std::vector<std::vector<cv::Point>>{line}, false, cv::Scalar(0, 165, 255), 2,
                  cv::LINE_AA, kShift);
  }
  for (const Eigen::Vector2d& p : step_ends_W) {
    if (const auto px = floorToPixel(camera, p)) {
      cv::circle(out, fixedPoint(*px), 2 * static_cast<int>(kSubpixel), cv::Scalar(255, 255, 255),
                 cv::FILLED, cv::LINE_AA, kShift);
    }
  }
  return out;
}

}  // namespace quadtrack::vision
