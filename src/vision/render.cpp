#include "quadtrack/vision/render.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/aruco/dictionary.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::vision {

namespace {

constexpr double kFullEffectsLighting = 0.3;  // lighting at which shading and highlight are full
constexpr double kShadowOffset = 0.6;         // of the radius, away from the light
constexpr double kShadowRadius = 1.1;         // of the radius: the shadow's core
constexpr double kShadowSoftness = 0.5;       // of the radius: its soft edge
constexpr double kWarmGamma[3] = {2.0, 1.6, 0.4};  // B, G, R: the shade's exponents
constexpr double kHighlight = 0.5;            // peak blend towards white
constexpr double kHighlightOffset = 0.35;     // of the radius, towards the light
constexpr double kHighlightSigma = 0.22;      // of the radius
constexpr int kBoxRimSamples = 72;  // points of a disc's rim that bound its pixel box
constexpr int kBoxMargin = 3;  // px around a disc's projected rim
constexpr double kMarkerGap_m = 0.02;  // between the robot's disc and its heading disc
constexpr double kHeadingDiscScale = 0.7;  // heading disc radius / robot disc radius
constexpr double kArucoWhite = 235.0, kArucoBlack = 25.0;  // grey levels of the printed marker

const Eigen::Vector2d kLightDirection_W = Eigen::Vector2d(-1.0, 1.0).normalized();

// Floor point of every pixel centre; false where the pixel does not see the floor.
struct PixelFloorMap {
  cv::Mat xy;     // CV_64FC2
  cv::Mat valid;  // CV_8U
};

PixelFloorMap floorMap(const CameraModel& camera) {
  PixelFloorMap m{cv::Mat(camera.height_px, camera.width_px, CV_64FC2),
             cv::Mat(camera.height_px, camera.width_px, CV_8U)};
  const Eigen::Matrix3d H_inv = camera.H_image_floor.inverse();
  for (int v = 0; v < camera.height_px; ++v) {
    cv::Vec2d* xy = m.xy.ptr<cv::Vec2d>(v);
    std::uint8_t* ok = m.valid.ptr<std::uint8_t>(v);
    for (int u = 0; u < camera.width_px; ++u) {
      std::optional<Eigen::Vector2d> p;
      if (camera.lens) {
        p = pixelToFloor(camera, Eigen::Vector2d(u, v));
      } else {
        const Eigen::Vector3d f = H_inv * Eigen::Vector3d(u, v, 1.0);
        if (f.z() > 0.0) p = f.hnormalized();
      }
      ok[u] = p.has_value();
      xy[u] = p ? cv::Vec2d(p->x(), p->y()) : cv::Vec2d(0.0, 0.0);
    }
  }
  return m;
}

// The pixel box that a disc can cover, or an empty rectangle.
cv::Rect discBox(const CameraModel& camera, const SceneDisc& disc) {
  const cv::Rect frame(0, 0, camera.width_px, camera.height_px);
  double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
  for (int k = 0; k < kBoxRimSamples; ++k) {
    const double a = 2.0 * M_PI * k / kBoxRimSamples;
    const auto p = floorToPixel(
        camera, disc.center_W + disc.radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
    if (!p) return frame;  // part of it behind the camera: search everywhere
    u0 = std::min(u0, p->x());
    v0 = std::min(v0, p->y());
    u1 = std::max(u1, p->x());
    v1 = std::max(v1, p->y());
  }
  // The rim's chords bulge by under a pixel between samples for any disc that fits in an image.
  const cv::Rect box(static_cast<int>(std::floor(u0)) - kBoxMargin,
                     static_cast<int>(std::floor(v0)) - kBoxMargin,
                     static_cast<int>(std::ceil(u1 - u0)) + 2 * kBoxMargin + 1,
                     static_cast<int>(std::ceil(v1 - v0)) + 2 * kBoxMargin + 1);
  return box & frame;
}

// d(floor)/d(pixel) by differences of neighbouring pixel centres.
Eigen::Matrix2d pixelJacobian(const PixelFloorMap& m, int u, int v) {
  const int u1 = u + 1 < m.xy.cols ? u + 1 : u - 1;
  const int v1 = v + 1 < m.xy.rows ? v + 1 : v - 1;
  const cv::Vec2d p = m.xy.at<cv::Vec2d>(v, u);
  const cv::Vec2d pu = (m.xy.at<cv::Vec2d>(v, u1) - p) * (u1 > u ? 1.0 : -1.0);
  const cv::Vec2d pv = (m.xy.at<cv::Vec2d>(v1, u) - p) * (v1 > v ? 1.0 : -1.0);
  Eigen::Matrix2d J;
  J << pu[0], pv[0], pu[1], pv[1];
  return J;
}

const ColorClass& firstOfRole(const Palette& palette, Role role) {
  for (const ColorClass& c : palette.classes) {
    if (c.role == role) return c;
  }
  throw ParamError(fields::keyOf(&Palette::classes), std::string("a class with role '") + roleName(role) + "'", "none");
}

// The marker's cells, one pixel each (255 white, 0 black), black border included.
cv::Mat arucoBitmap(const SceneAruco& a, const std::string& key) {
  requirePositive(key + ".side", a.side_m);
  requireFinite(key + ".center", a.center_W.norm());
  requireFinite(key + ".heading", a.heading_rad);
  const std::vector<std::string>& names = arucoDictionaryNames();
  const auto it = std::find(names.begin(), names.end(), a.dictionary);
  if (it == names.end()) {
    throw ParamError(key + ".dictionary", "one of OpenCV's ArUco dictionaries",
                     "'" + a.dictionary + "'");
  }
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(static_cast<int>(it - names.begin()));
  if (a.id < 0 || a.id >= dictionary->bytesList.rows) {
    throw ParamError(key + ".id", "an id of " + a.dictionary, std::to_string(a.id));
  }
  cv::Mat bitmap;
  dictionary->drawMarker(a.id, dictionary->markerSize + 2, bitmap, 1);
  return bitmap;
}

// The marker with its white margin, anti-aliased by 4 x 4 samples per pixel
// (each mapped to the floor through the local pixel -> floor Jacobian).
void drawAruco(const CameraModel& camera, const PixelFloorMap& map, const SceneAruco& a,
               const cv::Mat& bitmap, cv::Mat* image) {
  constexpr int kSamples = 4;
  const int cells = bitmap.cols;
  const double cell_m = a.side_m / cells;
  const double half = 0.5 * a.side_m, half_margin = half + cell_m;
  const cv::Rect box = discBox(camera, {a.center_W, std::sqrt(2.0) * half_margin, Bgr{}});
  const Eigen::Matrix2d R_BW = Eigen::Rotation2D<double>(-a.heading_rad).toRotationMatrix();
  for (int v = box.y; v < box.y + box.height; ++v) {
    for (int u = box.x; u < box.x + box.width; ++u) {
      if (!map.valid.at<std::uint8_t>(v, u)) continue;
      const cv::Vec2d xy = map.xy.at<cv::Vec2d>(v, u);
      const Eigen::Matrix2d J = pixelJacobian(map, u, v);
      double covered = 0.0, shade = 0.0;
      for (int i = 0; i < kSamples; ++i) {
        for (int j = 0; j < kSamples; ++j) {
          const Eigen::Vector2d d((i + 0.5) / kSamples - 0.5, (j + 0.5) / kSamples - 0.5);
          const Eigen::Vector2d b = R_BW * (Eigen::Vector2d(xy[0], xy[1]) + J * d - a.center_W);
          if (std::abs(b.x()) >= half_margin || std::abs(b.y()) >= half_margin) continue;
          covered += 1.0;
          if (std::abs(b.x()) >= half || std::abs(b.y()) >= half) {
            shade += kArucoWhite;
            continue;
          }
          const int col = std::clamp(static_cast<int>((b.x() + half) / cell_m), 0, cells - 1);
          const int row = std::clamp(static_cast<int>((half - b.y()) / cell_m), 0, cells - 1);
          shade += bitmap.at<std::uint8_t>(row, col) ? kArucoWhite : kArucoBlack;
        }
      }
      if (covered == 0.0) continue;
      const double n = kSamples * kSamples;
      cv::Vec3f& px = image->at<cv::Vec3f>(v, u);
      for (int c = 0; c < 3; ++c) {
        px[c] = static_cast<float>((1.0 - covered / n) * px[c] + shade / n);
      }
    }
  }
}

}  // namespace

void validate(const RenderParams& params) { fields::validate(params, ""); }

Bgr classColor(const ColorClass& c) {
  const float s =
      static_cast<float>((c.saturation[0] + 0.8 * (c.saturation[1] - c.saturation[0])) / 255.0);
  const float v = static_cast<float>((c.value[0] + 0.92 * (c.value[1] - c.value[0])) / 255.0);
  cv::Mat hsv(1, 1, CV_32FC3, cv::Scalar(c.hueCenter(), s, v)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3f f = bgr.at<cv::Vec3f>(0, 0);
  return {cv::saturate_cast<std::uint8_t>(255.0f * f[0]),
          cv::saturate_cast<std::uint8_t>(255.0f * f[1]),
          cv::saturate_cast<std::uint8_t>(255.0f * f[2])};
}

Scene robotMarkerScene(const Eigen::Vector2d& p_W, double heading_rad, const Palette& palette,
                       double marker_radius_m) {
  validate(palette);
  requireFinite("robot.heading", heading_rad);
  requireFinite("robot.position", p_W.norm());
  const RobotMarker& m = palette.robot_marker;
  Scene scene;
  const Eigen::Vector2d ahead(std::cos(heading_rad), std::sin(heading_rad));
  if (m.kind == MarkerKind::kAruco) {
    scene.arucos.push_back({p_W, heading_rad, m.aruco_side_m, fields::nameOf(m.aruco_dictionary), m.aruco_id});
    return scene;
  }
  requirePositive(fields::keyOf(&MarkerParams::radius_m), marker_radius_m);
  scene.discs.push_back({p_W, marker_radius_m, classColor(firstOfRole(palette, Role::kRobot))});
  const ColorClass* heading = nullptr;
  for (const ColorClass& c : palette.classes) {
    if (!heading && c.role == Role::kHeading) heading = &c;
  }
  if (heading) {
    const double clear = (1.0 + kHeadingDiscScale) * marker_radius_m + kMarkerGap_m;
    if (m.heading_offset_m < clear) {
      throw ParamError(fields::keyOf(&MarkerParams::radius_m),
                       "a radius whose heading disc (" + formatNumber(kHeadingDiscScale) +
                           " of it, robot_marker.heading_offset_m = " +
                           formatNumber(m.heading_offset_m) +
                           " m ahead) stays 2 cm clear of the robot's: at most " +
                           formatNumber((m.heading_offset_m - kMarkerGap_m) / (1.0 + kHeadingDiscScale)),
                       formatNumber(marker_radius_m));
    }
    scene.discs.push_back(
        {p_W + m.heading_offset_m * ahead, kHeadingDiscScale * marker_radius_m, classColor(*heading)});
  }
  return scene;
}

Scene scenarioScene(const Scenario& scenario, const Palette& palette, double marker_radius_m,
                    double robot_heading_rad) {
  requirePositive(fields::keyOf(&MarkerParams::radius_m), marker_radius_m);
  const Bgr obstacle = classColor(firstOfRole(palette, Role::kObstacle));
  const Bgr goal = classColor(firstOfRole(palette, Role::kGoal));
  Scene scene;
  for (const CircleObstacle& o : scenario.obstacles) {
    scene.discs.push_back({o.center_W, o.radius_m > 0.0 ? o.radius_m : marker_radius_m, obstacle});
  }
  scene.discs.push_back({scenario.goal_W, marker_radius_m, goal});
  const Scene robot =
      robotMarkerScene(scenario.start_W, robot_heading_rad, palette, marker_radius_m);
  scene.discs.insert(scene.discs.end(), robot.discs.begin(), robot.discs.end());
  scene.arucos = robot.arucos;
  return scene;
}

cv::Mat renderScene(const CameraModel& camera, const std::vector<SceneDisc>& discs,
                    const RenderParams& params) {
  return renderScene(camera, Scene{discs, {}}, params);
}

cv::Mat renderScene(const CameraModel& camera, const Scene& scene, const RenderParams& params) {
  validate(camera);
  validate(params);
  const std::vector<SceneDisc>& discs = scene.discs;
  for (std::size_t i = 0; i < discs.size(); ++i) {
    requirePositive("discs[" + std::to_string(i) + "].radius", discs[i].radius_m);
    requireFinite("discs[" + std::to_string(i) + "].center", discs[i].center_W.norm());
  }
  std::vector<cv::Mat> bitmaps;
  for (std::size_t i = 0; i < scene.arucos.size(); ++i) {
    bitmaps.push_back(arucoBitmap(scene.arucos[i], "arucos[" + std::to_string(i) + "]"));
  }
  const PixelFloorMap map = floorMap(camera);
  cv::Mat image(camera.height_px, camera.width_px, CV_32FC3,
                cv::Scalar(params.floor_color[0], params.floor_color[1], params.floor_color[2]));
  const double effects = std::min(1.0, params.lighting / kFullEffectsLighting);

  if (params.cast_shadow > 0.0) {
    for (const SceneDisc& disc : discs) {
      const Eigen::Vector2d centre_W =
          disc.center_W - kShadowOffset * disc.radius_m * kLightDirection_W;
      const double core = kShadowRadius * disc.radius_m, soft = kShadowSoftness * disc.radius_m;
      const cv::Rect box = discBox(camera, {centre_W, core + soft, Bgr{}});
      for (int v = box.y; v < box.y + box.height; ++v) {
        for (int u = box.x; u < box.x + box.width; ++u) {
          if (!map.valid.at<std::uint8_t>(v, u)) continue;
          const cv::Vec2d xy = map.xy.at<cv::Vec2d>(v, u);
          const double t = std::clamp(
              (core + soft - (Eigen::Vector2d(xy[0], xy[1]) - centre_W).norm()) / soft, 0.0, 1.0);
          const double smooth = t * t * (3.0 - 2.0 * t);
          image.at<cv::Vec3f>(v, u) *= static_cast<float>(1.0 - params.cast_shadow * smooth);
        }
      }
    }
  }

  for (const SceneDisc& disc : discs) {
    const cv::Rect box = discBox(camera, disc);
    const Eigen::Vector2d spot_W =
        disc.center_W + kHighlightOffset * disc.radius_m * kLightDirection_W;
    for (int v = box.y; v < box.y + box.height; ++v) {
      for (int u = box.x; u < box.x + box.width; ++u) {
        if (!map.valid.at<std::uint8_t>(v, u)) continue;
        const cv::Vec2d xy = map.xy.at<cv::Vec2d>(v, u);
        const Eigen::Vector2d p(xy[0], xy[1]);
        const Eigen::Vector2d d = p - disc.center_W;
        const double rho = d.norm();
        // Signed distance to the rim in pixels: metres over the metres per
        // pixel along the rim's normal.
        const Eigen::Vector2d normal =
            rho > 0.0 ? Eigen::Vector2d(d / rho) : Eigen::Vector2d::UnitX();
        const double m_per_px = (pixelJacobian(map, u, v).transpose() * normal).norm();
        if (!(m_per_px > 0.0)) continue;
        const double coverage = std::clamp(0.5 - (rho - disc.radius_m) / m_per_px, 0.0, 1.0);
        if (coverage <= 0.0) continue;
        const double shade =
            1.0 - params.shading * effects * 0.5 * (1.0 - d.dot(kLightDirection_W) / disc.radius_m);
        const double glint = kHighlight * effects *
                             std::exp(-(p - spot_W).squaredNorm() /
                                      (2.0 * std::pow(kHighlightSigma * disc.radius_m, 2)));
        cv::Vec3f& px = image.at<cv::Vec3f>(v, u);
        for (int c = 0; c < 3; ++c) {
          const double channel_shade =
              params.warm_shading ? std::pow(shade, kWarmGamma[c]) : shade;
          const double surface =
              (1.0 - glint) * channel_shade * disc.color[static_cast<std::size_t>(c)] +
              glint * 255.0;
          px[c] = static_cast<float>((1.0 - coverage) * px[c] + coverage * surface);
        }
      }
    }
  }

  for (std::size_t i = 0; i < scene.arucos.size(); ++i) {
    drawAruco(camera, map, scene.arucos[i], bitmaps[i], &image);
  }

  // Light falls off towards the corners, more on the -u side of the image.
  const double cx = 0.5 * (camera.width_px - 1), cy = 0.5 * (camera.height_px - 1);
  const double half_diagonal = std::hypot(cx, cy);
  for (int v = 0; v < camera.height_px; ++v) {
    cv::Vec3f* row = image.ptr<cv::Vec3f>(v);
    const std::uint8_t* ok = map.valid.ptr<std::uint8_t>(v);
    for (int u = 0; u < camera.width_px; ++u) {
      if (!ok[u]) {
        row[u] = cv::Vec3f(0.0f, 0.0f, 0.0f);
        continue;
      }
      const double rho2 =
          (std::pow(u - cx, 2) + std::pow(v - cy, 2)) / (half_diagonal * half_diagonal);
      const double side = 0.5 * (1.0 - (u - cx) / std::max(cx, 1.0));  // 1 at u = 0
      row[u] *= static_cast<float>(1.0 - params.lighting * rho2 * (0.6 + 0.4 * side));
    }
  }
  if (params.blur_px > 0.0) cv::GaussianBlur(image, image, cv::Size(0, 0), params.blur_px);
  if (params.noise_sigma > 0.0) {
    cv::Mat noise(image.size(), CV_32FC3);
    cv::RNG rng(params.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, params.noise_sigma);
    image += noise;
  }
  cv::Mat out;
  image.convertTo(out, CV_8UC3);  // rounds and saturates
  return out;
}

}  // namespace quadtrack::vision
