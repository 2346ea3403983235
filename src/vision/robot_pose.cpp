#include "quadtrack/vision/robot_pose.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/detect.hpp"

namespace quadtrack::vision {

namespace {

// A heading disc belongs to a robot disc when their floor distance is within
// this fraction of heading_offset_m of it.
constexpr double kOffsetTolerance = 0.25;
// Without a camera (no metres): within this many times the two pixel radii.
constexpr double kPixelReach = 3.0;

struct Point {
  Eigen::Vector2d at = Eigen::Vector2d::Zero();
  double sigma = 0.0;  // of the centre, per axis
};

std::string where(const Eigen::Vector2d& p, bool on_floor) {
  std::ostringstream s;
  s.precision(on_floor ? 4 : 5);
  s << "(" << p.x() << ", " << p.y() << (on_floor ? ") m" : ") px");
  return s.str();
}

// An object's centre and its standard deviation from the circle fit: the
// Gauss-Newton covariance of a circle through N points spread around the rim
// with residual rms sigma is 2 sigma^2 / N per centre coordinate. A blob that
// is not a disc gets its radius / 2 (its centre is only its centroid).
Point objectCentre(const DetectedObject& o, bool on_floor) {
  const double rms = on_floor ? o.world->fit_rms_m : o.fit_rms_px;
  const double radius = on_floor ? o.world->radius_m : o.radius_px;
  Point p;
  p.at = on_floor ? o.world->center_W : o.center_px;
  p.sigma = o.circular && o.edge_points >= 3 ? rms * std::sqrt(2.0 / o.edge_points) : 0.5 * radius;
  return p;
}

RobotPose discPose(const DetectionResult& d, const Palette& palette, const CameraModel* camera) {
  RobotPose pose;
  pose.marker = MarkerKind::kDiscs;
  pose.on_floor = camera != nullptr;
  const bool has_heading_class =
      std::any_of(palette.classes.begin(), palette.classes.end(),
                  [](const ColorClass& c) { return c.role == Role::kHeading; });
  if (!has_heading_class) {
    pose.message = "the palette has no class of role 'heading'";
    return pose;
  }
  std::vector<const DetectedObject*> robots, headings;
  for (const DetectedObject& o : d.objects) {
    if (camera && !o.world) continue;
    if (o.role == Role::kRobot) robots.push_back(&o);
    if (o.role == Role::kHeading) headings.push_back(&o);
  }
  const double offset = palette.robot_marker.heading_offset_m;
  struct Marker {
    const DetectedObject *robot, *heading;
  };
  std::vector<Marker> markers;
  for (const DetectedObject* r : robots) {
    const DetectedObject* best = nullptr;
    double best_miss = INFINITY;
    for (const DetectedObject* h : headings) {
      double miss;
      if (camera) {
        miss = std::abs((h->world->center_W - r->world->center_W).norm() - offset);
        if (miss > kOffsetTolerance * offset) continue;
      } else {
        miss = (h->center_px - r->center_px).norm();
        if (miss > kPixelReach * (r->radius_px + h->radius_px)) continue;
      }
      if (miss < best_miss) {
        best_miss = miss;
        best = h;
      }
    }
    if (best) markers.push_back({r, best});
  }
  if (markers.empty()) {
    std::ostringstream s;
    if (robots.empty()) {
      s << "no robot disc in view";
    } else {
      s << "no heading disc ";
      if (camera) s << formatNumber(offset) << " m (+-" << 100 * kOffsetTolerance << " %) ";
      s << "from the robot disc '" << robots.front()->name << "' at "
        << where(camera ? robots.front()->world->center_W : robots.front()->center_px,
                 pose.on_floor);
    }
    pose.message = s.str();
    return pose;
  }
  const auto describe = [&](const Marker& m) {
    return "'" + m.robot->name + "' + '" + m.heading->name + "' at " +
           where(objectCentre(*m.robot, pose.on_floor).at, pose.on_floor);
  };
  if (markers.size() > 1) {
    pose.status = RobotPose::Status::kAmbiguous;
    std::string list;
    for (const Marker& m : markers) list += (list.empty() ? "" : " and ") + describe(m);
    pose.message = std::to_string(markers.size()) + " robot markers (discs " + list + ")";
    return pose;
  }
  const Point r = objectCentre(*markers.front().robot, pose.on_floor);
  const Point h = objectCentre(*markers.front().heading, pose.on_floor);
  const Eigen::Vector2d ahead = h.at - r.at;
  pose.status = RobotPose::Status::kFound;
  pose.position = r.at;
  pose.heading_rad = std::atan2(ahead.y(), ahead.x());
  pose.position_std = r.sigma;
  // Each centre moves the direction by its error across the line over the distance.
  pose.heading_std_rad = std::hypot(r.sigma, h.sigma) / std::max(ahead.norm(), 1e-12);
  pose.message = "discs " + describe(markers.front());
  return pose;
}

RobotPose arucoPose(const cv::Mat& bgr, const Palette& palette, const CameraModel* camera) {
  const RobotMarker& m = palette.robot_marker;
  RobotPose pose;
  pose.marker = MarkerKind::kAruco;
  pose.on_floor = camera != nullptr;
  const std::vector<std::string>& names = arucoDictionaryNames();
  const int index =
      static_cast<int>(std::find(names.begin(), names.end(), m.aruco_dictionary) - names.begin());
  const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(index);
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dictionary, corners, ids, params);

  // Corners in the fit's frame (floor metres, or pixels), TL, TR, BR, BL of
  // the marker image: body (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2).
  std::vector<std::array<Eigen::Vector2d, 4>> found;
  std::size_t off_floor = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] != m.aruco_id) continue;
    std::array<Eigen::Vector2d, 4> q;
    bool ok = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d px(corners[i][k].x, corners[i][k].y);
      if (camera) {
        const auto f = pixelToFloor(*camera, px);
        ok = ok && f.has_value();
        if (f) q[k] = *f;
      } else {
        q[k] = px;
      }
    }
    if (ok) {
      found.push_back(q);
    } else {
      ++off_floor;
    }
  }
  const std::string name = m.aruco_dictionary + " id " + std::to_string(m.aruco_id);
  const auto centre = [](const std::array<Eigen::Vector2d, 4>& q) {
    return Eigen::Vector2d(0.25 * (q[0] + q[1] + q[2] + q[3]));
  };
  if (found.empty()) {
    pose.message = "no ArUco marker " + name + " in view" +
                   (off_floor ? " (one whose corners do not see the floor)" : "");
    return pose;
  }
  if (found.size() > 1) {
    pose.status = RobotPose::Status::kAmbiguous;
    std::string list;
    for (const auto& q : found)
      list += (list.empty() ? "" : " and ") + where(centre(q), pose.on_floor);
    pose.message =
        std::to_string(found.size()) + " robot markers (ArUco " + name + " at " + list + ")";
    return pose;
  }
  const std::array<Eigen::Vector2d, 4>& q = found.front();
  const Eigen::Vector2d c = centre(q);
  // The unit square's corners (side 1); the fit is rigid with a camera (the
  // side is known in metres) and a similarity without one.
  const std::array<Eigen::Vector2d, 4> unit = {
      Eigen::Vector2d(-0.5, 0.5), Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(0.5, -0.5),
      Eigen::Vector2d(-0.5, -0.5)};
  const double side = camera ? m.aruco_side_m : 0.0;
  // Without a camera the image's v points down: the marker's +y is -v.
  const double flip = camera ? 1.0 : -1.0;
  double dot = 0.0, cross = 0.0, model2 = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d a(unit[k].x(), flip * unit[k].y());
    const Eigen::Vector2d b = q[k] - c;
    dot += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
    model2 += a.squaredNorm();
  }
  const double theta = std::atan2(cross, dot);
  const double scale = camera ? side : std::hypot(dot, cross) / model2;
  const Eigen::Matrix2d R = Eigen::Rotation2D<double>(theta).toRotationMatrix();
  double ssr = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d a(unit[k].x(), flip * unit[k].y());
    ssr += (c + scale * (R * a) - q[k]).squaredNorm();
  }
  // 8 coordinates, 3 parameters (rigid) or 4 (similarity).
  const double sigma = std::sqrt(ssr / (camera ? 5.0 : 4.0));
  pose.status = RobotPose::Status::kFound;
  pose.position = c;
  pose.heading_rad = theta;
  pose.position_std = sigma / 2.0;                          // mean of 4 corners
  pose.heading_std_rad = sigma / (scale * std::sqrt(2.0));  // sum of |corner|^2 = 2 side^2
  pose.message = "ArUco " + name + " at " + where(c, pose.on_floor);
  return pose;
}

}  // namespace

const char* poseStatusName(RobotPose::Status status) {
  switch (status) {
    case RobotPose::Status::kFound:
      return "found";
    case RobotPose::Status::kNotInView:
      return "not in view";
    case RobotPose::Status::kAmbiguous:
      return "ambiguous";
  }
  return "?";
}

RobotPose estimateRobotPose(const cv::Mat& bgr, const DetectionResult& detections,
                            const Palette& palette, const CameraModel* camera) {
  validate(palette);
  if (palette.robot_marker.kind == MarkerKind::kAruco) return arucoPose(bgr, palette, camera);
  return discPose(detections, palette, camera);
}

}  // namespace quadtrack::vision
