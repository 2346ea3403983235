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
        if (miss > palette.robot_marker.offset_tolerance * offset) continue;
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
      if (camera) s << formatNumber(offset) << " m (+-" << 100 * palette.robot_marker.offset_tolerance << " %) ";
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

// Bilinear grey level at (x, y), clamped to the image.
double greyAt(const cv::Mat& grey, double x, double y) {
  x = std::clamp(x, 0.0, grey.cols - 1.001);
  y = std::clamp(y, 0.0, grey.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = grey.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = grey.ptr<std::uint8_t>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

struct SquareFit {
  bool ok = false;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double theta = 0.0;
  double position_std = 0.0, theta_std = 0.0;
};

// The marker's black square fitted to sub-pixel points of its outer edge.
// Along each side of the detected quad (away from the corners, which blur
// rounds), the grey profile across the side is searched for the crossing
// half-way between the black inside and the white margin outside; the points
// go to the floor (exact for the square's straight sides under perspective,
// and through the lens), and Gauss-Newton fits the square's centre and angle
// (and, without a camera, its half side) to their distances from its sides.
// The covariance is sigma^2 (J'J)^-1 with sigma from the residuals.
SquareFit fitMarkerSquare(const cv::Mat& grey, const std::array<Eigen::Vector2d, 4>& q_px,
                          const CameraModel* camera, double side_m) {
  constexpr double kReachPx = 3.0, kStepPx = 0.25, kCornerMargin = 0.15;
  constexpr double kMinContrast = 20.0;
  const Eigen::Vector2d mid = 0.25 * (q_px[0] + q_px[1] + q_px[2] + q_px[3]);
  std::vector<Eigen::Vector2d> points;
  std::vector<int> sides;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = q_px[static_cast<std::size_t>(k)];
    const Eigen::Vector2d b = q_px[static_cast<std::size_t>((k + 1) % 4)];
    const Eigen::Vector2d along = (b - a).normalized();
    Eigen::Vector2d normal(along.y(), -along.x());
    if (normal.dot(0.5 * (a + b) - mid) < 0.0) normal = -normal;  // outwards
    const int n = std::max(4, static_cast<int>((b - a).norm()));
    for (int i = 0; i <= n; ++i) {
      const double t = kCornerMargin + (1.0 - 2.0 * kCornerMargin) * i / n;
      const Eigen::Vector2d base = a + t * (b - a);
      constexpr int kSamples = static_cast<int>(2.0 * kReachPx / kStepPx) + 1;
      std::array<double, kSamples> g;
      for (int j = 0; j < kSamples; ++j) {
        const Eigen::Vector2d p = base + (-kReachPx + j * kStepPx) * normal;
        g[static_cast<std::size_t>(j)] = greyAt(grey, p.x(), p.y());
      }
      const double inner = *std::min_element(g.begin(), g.begin() + 4);
      const double outer = *std::max_element(g.end() - 4, g.end());
      if (outer - inner < kMinContrast) continue;
      const double level = 0.5 * (inner + outer);
      double best = NAN;
      for (int j = 0; j + 1 < kSamples; ++j) {
        const double u = g[static_cast<std::size_t>(j)], w = g[static_cast<std::size_t>(j + 1)];
        if (u < level && w >= level) {
          const double at = -kReachPx + (j + (level - u) / (w - u)) * kStepPx;
          if (!(std::abs(at) >= std::abs(best))) best = at;
        }
      }
      if (std::isnan(best)) continue;
      const Eigen::Vector2d e = base + best * normal;
      if (camera) {
        const auto f = pixelToFloor(*camera, e);
        if (!f) continue;
        points.push_back(*f);
      } else {
        points.push_back(e);
      }
      sides.push_back(k);
    }
  }
  SquareFit fit;
  const bool fit_half = camera == nullptr;
  const int params = fit_half ? 4 : 3;
  if (static_cast<int>(points.size()) < 4 * params) return fit;

  // Start: the quad's corners (in the fit's frame).
  std::array<Eigen::Vector2d, 4> q;
  for (std::size_t k = 0; k < 4; ++k) {
    q[k] = camera ? pixelToFloor(*camera, q_px[k]).value_or(Eigen::Vector2d::Zero()) : q_px[k];
  }
  // Without a camera the image's v points down: the marker's +y is -v.
  const double flip = camera ? 1.0 : -1.0;
  Eigen::Vector2d c = 0.25 * (q[0] + q[1] + q[2] + q[3]);
  const Eigen::Vector2d x_dir = (q[1] - q[0]) + (q[2] - q[3]);
  double theta = std::atan2(x_dir.y(), x_dir.x());
  double half = camera ? 0.5 * side_m
                       : 0.125 * ((q[1] - q[0]).norm() + (q[2] - q[1]).norm() +
                                  (q[3] - q[2]).norm() + (q[0] - q[3]).norm());
  // Outward normals of the sides TL-TR, TR-BR, BR-BL, BL-TL in the marker's frame.
  const std::array<Eigen::Vector2d, 4> normals = {
      Eigen::Vector2d(0.0, flip), Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(0.0, -flip),
      Eigen::Vector2d(-1.0, 0.0)};
  std::vector<char> use(points.size(), 1);
  Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
  double ssr = 0.0;
  int used = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int iteration = 0; iteration < 6; ++iteration) {
      const Eigen::Matrix2d R = Eigen::Rotation2D<double>(theta).toRotationMatrix();
      Eigen::Matrix2d dR;
      dR << -std::sin(theta), -std::cos(theta), std::cos(theta), -std::sin(theta);
      JtJ.setZero();
      Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
      ssr = 0.0;
      used = 0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (!use[i]) continue;
        const Eigen::Vector2d& n0 = normals[static_cast<std::size_t>(sides[i])];
        const Eigen::Vector2d d = points[i] - c;
        const double r = (R * n0).dot(d) - half;
        Eigen::Vector4d J;
        J << -(R * n0).x(), -(R * n0).y(), (dR * n0).dot(d), fit_half ? -1.0 : 0.0;
        JtJ += J * J.transpose();
        Jtr += J * r;
        ssr += r * r;
        ++used;
      }
      if (!fit_half) JtJ(3, 3) = 1.0;  // the half side is known: a fixed parameter
      const Eigen::Vector4d step = JtJ.ldlt().solve(-Jtr);
      if (!step.allFinite()) return fit;
      c += step.head<2>();
      theta += step(2);
      if (fit_half) half += step(3);
    }
    if (pass == 1) break;
    // Leave out points beyond 3 robust sigmas (a speck of noise, a corner's blur).
    std::vector<double> abs_r;
    const Eigen::Matrix2d R = Eigen::Rotation2D<double>(theta).toRotationMatrix();
    std::vector<double> residual(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      residual[i] = (R * normals[static_cast<std::size_t>(sides[i])]).dot(points[i] - c) - half;
      abs_r.push_back(std::abs(residual[i]));
    }
    std::nth_element(abs_r.begin(), abs_r.begin() + abs_r.size() / 2, abs_r.end());
    const double robust = 1.4826 * abs_r[abs_r.size() / 2];
    for (std::size_t i = 0; i < points.size(); ++i) {
      use[i] = std::abs(residual[i]) <= 3.0 * robust + 1e-12;
    }
  }
  if (used <= params) return fit;
  const double sigma2 = ssr / (used - params);
  Eigen::Matrix4d cov = sigma2 * JtJ.inverse();
  fit.ok = cov.allFinite();
  fit.center = c;
  fit.theta = theta;
  fit.position_std = std::sqrt(std::max(cov(0, 0), cov(1, 1)));
  fit.theta_std = std::sqrt(cov(2, 2));
  return fit;
}

RobotPose arucoPose(const cv::Mat& bgr, const Palette& palette, const CameraModel* camera) {
  const RobotMarker& m = palette.robot_marker;
  RobotPose pose;
  pose.marker = MarkerKind::kAruco;
  pose.on_floor = camera != nullptr;
  // ArucoDictionary's values are OpenCV's PREDEFINED_DICTIONARY_NAME.
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(static_cast<int>(m.aruco_dictionary));
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dictionary, corners, ids, params);

  // Corners in the fit's frame (floor metres, or pixels), TL, TR, BR, BL of
  // the marker image: body (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2).
  std::vector<std::array<Eigen::Vector2d, 4>> found, found_px;
  std::size_t off_floor = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] != m.aruco_id) continue;
    std::array<Eigen::Vector2d, 4> q, q_px;
    bool ok = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d px(corners[i][k].x, corners[i][k].y);
      q_px[k] = px;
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
      found_px.push_back(q_px);
    } else {
      ++off_floor;
    }
  }
  const std::string name = std::string(fields::nameOf(m.aruco_dictionary)) + " id " + std::to_string(m.aruco_id);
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
  const SquareFit fit = fitMarkerSquare(grey, found_px.front(), camera, m.aruco_side_m);
  if (!fit.ok) {
    pose.message = "the ArUco marker " + name + " at " +
                   where(centre(found.front()), pose.on_floor) + " has too few sharp edges";
    return pose;
  }
  const Eigen::Vector2d c = fit.center;
  pose.status = RobotPose::Status::kFound;
  pose.position = c;
  pose.heading_rad = std::remainder(fit.theta, 2.0 * M_PI);
  pose.position_std = fit.position_std;
  pose.heading_std_rad = fit.theta_std;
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
