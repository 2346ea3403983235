#include "quadtrack/loop/ceiling_camera.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <utility>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/camera_window.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/render.hpp"

namespace quadtrack::loop {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

using vision::kWindowEdgePx;
using vision::windowCamera;

int roleIndex(const vision::Palette& palette, vision::Role role) {
  for (std::size_t i = 0; i < palette.classes.size(); ++i)
    if (palette.classes[i].role == role) return static_cast<int>(i);
  throw ParamError(fields::keyOf(&vision::Palette::classes), std::string("a class with role ") + vision::roleName(role), "none");
}

}  // namespace

struct CeilingCamera::Impl {
  vision::CameraModel camera;
  vision::Palette palette;
  CeilingCameraParams params;
  std::vector<vision::SceneDisc> static_discs;
  bool measures_heading = false;
  std::vector<MovingDisc> moving;
  vision::Bgr obstacle_color;
  cv::Mat background;  // the static arena, no noise
  cv::Mat frame;       // the current frame without noise
  cv::Mat noise;       // a larger field of pixel noise, read at a random offset per window
  std::vector<cv::Rect> dirty;  // windows of frame that differ from background
  std::mt19937_64 rng;
  vision::DetectionWorkspace workspace;

  cv::Rect windowAround(const Eigen::Vector2d& c, double r) const {
    return vision::windowAroundDisc(camera, c, r);
  }

  vision::RenderParams renderParams() const {
    vision::RenderParams p;
    p.noise_sigma = 0.0;
    p.blur_px = params.blur_px;
    p.lighting = 0.0;
    return p;
  }

  // The robot's marker at a pose, and the floor discs that hold each of its parts.
  vision::Scene marker(const Eigen::Vector2d& p_W, double heading_rad) const {
    return vision::robotMarkerScene(p_W, heading_rad, palette, params.robot_marker_radius_m);
  }
  static std::vector<std::pair<Eigen::Vector2d, double>> extent(const vision::Scene& marker) {
    std::vector<std::pair<Eigen::Vector2d, double>> out;
    for (const vision::SceneDisc& d : marker.discs) out.emplace_back(d.center_W, d.radius_m);
    // An ArUco square on its white border one cell wider each side: within one side of its centre.
    for (const vision::SceneAruco& a : marker.arucos) out.emplace_back(a.center_W, a.side_m);
    return out;
  }

  // Re-renders a window of frame with the whole scene.
  void renderWindow(const cv::Rect& window, const vision::Scene& scene) {
    if (window.area() == 0) return;
    const cv::Rect grown = (window + cv::Size(2 * kWindowEdgePx, 2 * kWindowEdgePx)) - cv::Point(kWindowEdgePx, kWindowEdgePx);
    const cv::Rect outer = grown & cv::Rect(0, 0, camera.width_px, camera.height_px);
    const cv::Mat part = vision::renderScene(windowCamera(camera, outer), scene, renderParams());
    part(window - outer.tl()).copyTo(frame(window));
    dirty.push_back(window);
  }

  // The frame at time t: the static arena, the moving obstacles where they
  // are, the robot's marker on top (only the windows that changed).
  void draw(double t_s, const Eigen::Vector2d& robot_W, double robot_heading_rad) {
    for (const cv::Rect& w : dirty) background(w).copyTo(frame(w));
    dirty.clear();
    // The whole frame: the static discs, the moving obstacles where they are now, the robot's marker on top.
    vision::Scene scene = marker(robot_W, robot_heading_rad);
    std::vector<vision::SceneDisc> discs = static_discs;
    for (const MovingDisc& d : moving) discs.push_back(vision::SceneDisc{d.at(t_s), d.radius_m, obstacle_color});
    const auto robot_parts = Impl::extent(scene);
    discs.insert(discs.end(), scene.discs.begin(), scene.discs.end());
    scene.discs = std::move(discs);
    for (const MovingDisc& d : moving) renderWindow(windowAround(d.at(t_s), d.radius_m), scene);
    for (const auto& [centre, radius] : robot_parts) renderWindow(windowAround(centre, radius), scene);
  }

  cv::Mat noisy(const cv::Rect& window) {
    cv::Mat out;
    if (params.noise_sigma <= 0) return frame(window).clone();
    std::uniform_int_distribution<int> ox(0, noise.cols - window.width), oy(0, noise.rows - window.height);
    cv::Mat shaped;
    frame(window).convertTo(shaped, CV_16SC3);
    const int oy_px = oy(rng);  // drawn before ox, as gcc's right-to-left arguments did (common/random.hpp)
    const int ox_px = ox(rng);
    shaped += noise(cv::Rect(ox_px, oy_px, window.width, window.height));
    shaped.convertTo(out, CV_8UC3);  // saturates to 0..255
    return out;
  }
};

CeilingCamera::CeilingCamera(const vision::CameraModel& camera, const vision::Palette& palette,
                             const std::vector<CircleObstacle>& static_obstacles,
                             const Eigen::Vector2d& goal_W, const std::vector<MovingDisc>& moving,
                             const CeilingCameraParams& params)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  vision::validate(camera);
  vision::validate(palette);
  m.camera = camera;
  m.palette = palette;
  m.params = params;
  m.moving = moving;
  m.rng.seed(params.seed);
  m.obstacle_color = vision::classColor(palette.classes[static_cast<std::size_t>(roleIndex(palette, vision::Role::kObstacle))]);
  m.measures_heading = palette.robot_marker.kind == vision::MarkerKind::kAruco;
  for (const vision::ColorClass& c : palette.classes) m.measures_heading |= c.role == vision::Role::kHeading;
  if (palette.robot_marker.kind == vision::MarkerKind::kDiscs) roleIndex(palette, vision::Role::kRobot);
  m.marker(Eigen::Vector2d::Zero(), 0.0);  // throws now for a marker radius the palette's marker cannot take
  const vision::Bgr goal_color =
      vision::classColor(palette.classes[static_cast<std::size_t>(roleIndex(palette, vision::Role::kGoal))]);
  for (const CircleObstacle& o : static_obstacles)
    m.static_discs.push_back(vision::SceneDisc{o.center_W, drawnObstacleRadius(o.radius_m, params), m.obstacle_color});
  m.static_discs.push_back(vision::SceneDisc{goal_W, params.goal_marker_radius_m, goal_color});
  m.background = vision::renderScene(camera, m.static_discs, m.renderParams());
  m.frame = m.background.clone();
  // Noise: a field a bit larger than the image, read at a random offset per
  // window (every window's noise is Gaussian with noise_sigma).
  m.noise.create(camera.height_px + 64, camera.width_px + 64, CV_16SC3);
  cv::RNG cv_rng(params.seed ^ 0x9e3779b97f4a7c15ULL);
  cv::Mat real(m.noise.size(), CV_32FC3);
  cv_rng.fill(real, cv::RNG::NORMAL, 0.0, std::max(params.noise_sigma, 0.0));
  real.convertTo(m.noise, CV_16SC3);  // rounded to whole grey levels
}

CeilingCamera::~CeilingCamera() = default;

std::vector<std::string> obstaclesDrawnLarger(const std::vector<CircleObstacle>& obstacles,
                                              const CeilingCameraParams& params) {
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const CircleObstacle& o = obstacles[i];
    const double drawn = drawnObstacleRadius(o.radius_m, params);
    if (!(drawn > o.radius_m)) continue;
    lines.push_back("obstacles[" + std::to_string(i) + "] at (" + formatNumber(o.center_W.x()) + ", " +
                    formatNumber(o.center_W.y()) + ") m has radius " + formatNumber(o.radius_m) +
                    " m; the camera draws it with radius " + formatNumber(drawn) +
                    " m, so a detector sees (and serve plans around) the larger disc");
  }
  return lines;
}

const vision::CameraModel& CeilingCamera::camera() const { return impl_->camera; }

bool CeilingCamera::measuresHeading() const { return impl_->measures_heading; }

bool CeilingCamera::sees(const Eigen::Vector2d& p_W, double margin_px) const {
  const auto px = vision::floorToPixel(impl_->camera, p_W);
  return px && px->x() >= margin_px && px->y() >= margin_px &&
         px->x() <= impl_->camera.width_px - 1 - margin_px && px->y() <= impl_->camera.height_px - 1 - margin_px;
}

FrameMeasurement CeilingCamera::capture(double t_s, const Eigen::Vector2d& robot_W, double robot_heading_rad,
                                        const Eigen::Vector2d& robot_prediction_W,
                                        double robot_prediction_heading_rad,
                                        const std::vector<Eigen::Vector2d>& moving_prediction_W) {
  Impl& m = *impl_;
  FrameMeasurement out;
  const Clock::time_point t_render = Clock::now();
  m.draw(t_s, robot_W, robot_heading_rad);
  out.render_ms = msSince(t_render);

  const Clock::time_point t_detect = Clock::now();
  // The detector in a window around a prediction (the union of windows around
  // its parts); the object of that role nearest to it.
  auto detectIn = [&](const std::vector<std::pair<Eigen::Vector2d, double>>& parts) {
    cv::Rect window;
    for (const auto& [centre, radius] : parts) window |= m.windowAround(centre, radius + m.params.search_radius_m);
    std::optional<std::pair<vision::DetectionResult, cv::Rect>> found;
    if (window.width < 8 || window.height < 8) return found;
    const vision::CameraModel cam = windowCamera(m.camera, window);
    found.emplace(vision::detectObjects(m.noisy(window), m.palette, &cam, &m.workspace), window);
    return found;
  };
  auto nearest = [](const vision::DetectionResult& found, const Eigen::Vector2d& prediction, vision::Role role,
                    bool& seen, Eigen::Vector2d& where, double* sigma) {
    seen = false;
    double best = 1e18;
    for (const vision::DetectedObject& o : found.objects) {
      if (o.role != role || o.partial || !o.world) continue;
      const double d = (o.world->center_W - prediction).norm();
      if (d >= best) continue;
      best = d;
      seen = true;
      where = o.world->center_W;
      // The centre of a circle through n edge points of rms r is known to about r / sqrt(n / 2).
      if (sigma) *sigma = std::max(o.world->fit_rms_m, 1e-4) / std::sqrt(std::max(o.edge_points, 2) / 2.0);
    }
  };
  if (const auto robot = detectIn(Impl::extent(m.marker(robot_prediction_W, robot_prediction_heading_rad)))) {
    const vision::RobotPose& pose = robot->first.robot;
    if (m.measures_heading && pose.found() && pose.on_floor) {
      out.robot_seen = out.heading_seen = true;
      out.robot_W_m = pose.position;
      out.robot_sigma_m = std::max(pose.position_std, 1e-4);
      out.robot_heading_rad = pose.heading_rad;
      out.robot_heading_sigma_rad = pose.heading_std_rad;
    } else if (m.palette.robot_marker.kind == vision::MarkerKind::kDiscs) {
      // The robot's disc alone (its heading disc hidden, or none in the palette).
      nearest(robot->first, robot_prediction_W, vision::Role::kRobot, out.robot_seen, out.robot_W_m,
              &out.robot_sigma_m);
    }
  }
  out.moving_seen.assign(m.moving.size(), false);
  out.moving_W_m.assign(m.moving.size(), Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < m.moving.size() && i < moving_prediction_W.size(); ++i) {
    bool seen = false;
    if (const auto found = detectIn({{moving_prediction_W[i], m.moving[i].radius_m}}))
      nearest(found->first, moving_prediction_W[i], vision::Role::kObstacle, seen, out.moving_W_m[i], nullptr);
    out.moving_seen[i] = seen;
  }
  out.detect_ms = msSince(t_detect);
  return out;
}

cv::Mat CeilingCamera::render(double t_s, const Eigen::Vector2d& robot_W, double robot_heading_rad) {
  impl_->draw(t_s, robot_W, robot_heading_rad);
  return lastImage();
}

cv::Mat CeilingCamera::lastImage() {
  return impl_->noisy(cv::Rect(0, 0, impl_->camera.width_px, impl_->camera.height_px));
}

}  // namespace quadtrack::loop
