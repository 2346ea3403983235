#include "quadtrack/loop/lit_arena.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/vision/image_io.hpp"

namespace quadtrack::loop {
namespace {

// Under this share of its own pixels seen, an object is reported partial.
constexpr double kWholeShare = 0.97;

void requireIn(const char* key, double v, double lo, double hi) {
  if (!(std::isfinite(v) && v >= lo && v <= hi))
    throw ParamError(key, "a value in [" + formatNumber(lo) + ", " + formatNumber(hi) + "]",
                     formatNumber(v));
}

const vision::ColorClass* firstOfRole(const vision::Palette& palette, vision::Role role) {
  for (const vision::ColorClass& c : palette.classes)
    if (c.role == role) return &c;
  return nullptr;
}

const vision::ColorClass& requireRole(const vision::Palette& palette, vision::Role role) {
  const vision::ColorClass* c = firstOfRole(palette, role);
  if (!c) throw ParamError(fields::keyOf(&vision::Palette::classes), std::string("a class with role ") + vision::roleName(role), "none");
  return *c;
}

Eigen::Vector3d rgbOf(const vision::Bgr& c) { return Eigen::Vector3d(c[2], c[1], c[0]) / 255.0; }

}  // namespace

Eigen::Vector3d blackBodyRgb(double kelvin) {
  requireIn(fields::keyOf(&LitArenaParams::colour_temperature_K), kelvin, 1500.0, 15000.0);
  // Tanner Helland's fit to Mitchell Charity's black-body table (CIE 1964 10°, sRGB).
  const double t = kelvin / 100.0;
  double r, g, b;
  if (t <= 66.0) {
    r = 255.0;
    g = 99.4708025861 * std::log(t) - 161.1195681661;
  } else {
    r = 329.698727446 * std::pow(t - 60.0, -0.1332047592);
    g = 288.1221695283 * std::pow(t - 60.0, -0.0755148492);
  }
  if (t >= 66.0) b = 255.0;
  else if (t <= 19.0) b = 0.0;
  else b = 138.5177312231 * std::log(t - 10.0) - 305.0447927307;
  Eigen::Vector3d rgb(std::clamp(r, 0.0, 255.0), std::clamp(g, 0.0, 255.0), std::clamp(b, 0.0, 255.0));
  return rgb / rgb.maxCoeff();
}

void validate(const LitArenaParams& p) { fields::validate(p, ""); }

LitScene litScenarioScene(const Scenario& scenario, const vision::Palette& palette,
                          double marker_radius_m, double robot_heading_rad, physics::ArenaShape shape) {
  vision::validate(palette);
  requirePositive(fields::keyOf(&vision::MarkerParams::radius_m), marker_radius_m);
  requireFinite(fields::keyOf(&vision::MarkerParams::robot_heading_rad), robot_heading_rad);
  if (palette.robot_marker.kind != vision::MarkerKind::kDiscs)
    throw ParamError(fields::keyOf(&vision::Palette::classes), "robot_marker: discs (the mujoco engine draws no ArUco marker)",
                     vision::markerKindName(palette.robot_marker.kind));
  const vision::ColorClass& obstacle = requireRole(palette, vision::Role::kObstacle);
  const vision::ColorClass& goal = requireRole(palette, vision::Role::kGoal);
  requireRole(palette, vision::Role::kRobot);
  LitScene scene;
  for (const CircleObstacle& o : scenario.obstacles) {
    LitObject object;
    object.name = obstacle.name;
    object.role = vision::Role::kObstacle;
    object.shape = shape;
    object.center_W_m = o.center_W;
    object.radius_m = o.radius_m > 0.0 ? o.radius_m : marker_radius_m;
    object.color = vision::classColor(obstacle);
    scene.objects.push_back(object);
  }
  LitObject g;
  g.name = goal.name;
  g.role = vision::Role::kGoal;
  g.shape = shape;
  g.center_W_m = scenario.goal_W;
  g.radius_m = marker_radius_m;
  g.color = vision::classColor(goal);
  scene.objects.push_back(g);
  LitRobot robot;
  robot.p_W_m = scenario.start_W;
  robot.heading_rad = robot_heading_rad;
  robot.marker_radius_m = marker_radius_m;
  scene.robot = robot;
  return scene;
}

struct LitArenaRenderer::Impl {
  vision::CameraModel camera;
  vision::Palette palette;
  LitArenaParams params;
  vision::PinholePose pose;
  std::vector<LitObject> objects;  // the scene's, then the marker's discs
  std::size_t scene_objects = 0;
  std::optional<LitRobot> robot;
  std::unique_ptr<physics::ArenaRenderer> arena;
  cv::Mat map_x, map_y;      // camera pixel -> MuJoCo pixel (float)
  cv::Mat map_fast, map_frac;  // the same for cv::remap's fixed-point path
  std::uint64_t frame = 0;
  int render_w = 0, render_h = 0;

  // The marker's discs (robot, then heading) at the robot's pose.
  std::vector<LitObject> markerDiscs(const LitRobot& r) const {
    const vision::Scene discs =
        vision::robotMarkerScene(r.p_W_m, r.heading_rad, palette, r.marker_radius_m);
    std::vector<LitObject> out;
    const vision::ColorClass* heading = firstOfRole(palette, vision::Role::kHeading);
    for (std::size_t k = 0; k < discs.discs.size(); ++k) {
      LitObject o;
      const vision::ColorClass& c = k == 0 ? requireRole(palette, vision::Role::kRobot) : *heading;
      o.name = c.name;
      o.role = c.role;
      o.shape = physics::ArenaShape::kCylinder;
      o.center_W_m = discs.discs[k].center_W;
      o.radius_m = discs.discs[k].radius_m;
      o.height_m = r.marker_height_m;
      o.color = discs.discs[k].color;
      out.push_back(o);
    }
    return out;
  }

  physics::ArenaSpec spec() const {
    physics::ArenaSpec s;
    const Eigen::Vector3d lamp = blackBodyRgb(params.colour_temperature_K);
    // White balance: per-channel gains lamp^-wb, as the lamp's colour seen by the camera.
    Eigen::Vector3d seen = lamp.array().pow(1.0 - params.white_balance);
    seen /= seen.maxCoeff();
    for (const LitObject& o : objects) {
      physics::ArenaObject a;
      a.shape = o.shape;
      a.center_W_m = o.center_W_m;
      a.radius_m = o.radius_m;
      a.height_m = o.height_m;
      a.rgb = rgbOf(o.color);
      a.specular = params.specular;
      a.shininess = params.shininess;
      s.objects.push_back(a);
    }
    // The lamp over the floor the image centre sees, offset.
    const Eigen::Vector3d c_h = camera.H_image_floor.inverse() *
                                Eigen::Vector3d(0.5 * (camera.width_px - 1), 0.5 * (camera.height_px - 1), 1.0);
    const Eigen::Vector2d centre_W = c_h.hnormalized();
    s.light.aim_W_m << centre_W, 0.0;
    s.light.p_W_m << centre_W + params.light_offset_W_m, params.light_height_m;
    s.light.rgb = params.light_intensity * (1.0 - params.ambient) * seen;
    s.light.ambient_rgb = params.ambient * seen;
    s.light.specular = params.specular;
    s.light.radius_m = params.lamp_radius_m;
    s.light.shadows = params.shadows;
    s.floor = params.floor;
    s.view.R_CW = pose.R_CW;
    s.view.p_W_camera_m = pose.p_W_camera;
    return s;
  }

  // The MuJoCo view and the map from camera pixels to its pixels.
  void makeView(physics::ArenaSpec* s) {
    const double f_camera = std::sqrt(pose.K(0, 0) * pose.K(1, 1));
    double scale = params.supersample;
    Eigen::Matrix3d A;  // floor -> camera axes: [r1 r2 t]
    A.col(0) = pose.R_CW.col(0);
    A.col(1) = pose.R_CW.col(1);
    A.col(2) = -pose.R_CW * pose.p_W_camera;
    const Eigen::Matrix3d H_inv = camera.H_image_floor.inverse();
    // Where each camera pixel looks, as a direction in camera axes.
    map_x.create(camera.height_px, camera.width_px, CV_32F);
    map_y.create(camera.height_px, camera.width_px, CV_32F);
    std::vector<Eigen::Vector3d> rays(static_cast<std::size_t>(camera.width_px) * camera.height_px);
    std::vector<char> valid(rays.size(), 0);
    // A H^-1 maps the camera's ideal pixels to directions in camera axes
    // through the floor point H puts there: the warp keeps the floor exact.
    const Eigen::Matrix3d G = A * H_inv;
    double extent_x = 0.0, extent_y = 0.0;  // the largest |x/z|, |y/z| seen
    for (int v = 0; v < camera.height_px; ++v) {
      for (int u = 0; u < camera.width_px; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * camera.width_px + u;
        const auto ideal = vision::undistortPixel(camera, Eigen::Vector2d(u, v));
        if (!ideal) continue;
        Eigen::Vector3d ray = G * ideal->homogeneous();
        if (ray.z() < 0.0) ray = -ray;
        if (ray.z() < 1e-6 * ray.norm()) continue;
        rays[i] = ray / ray.z();
        valid[i] = 1;
        extent_x = std::max(extent_x, std::abs(rays[i].x()));
        extent_y = std::max(extent_y, std::abs(rays[i].y()));
      }
    }
    const auto size_for = [&](double f, double extent) {
      return 2 * static_cast<int>(std::ceil(f * extent)) + 4;
    };
    while (size_for(scale * f_camera, extent_x) > physics::kMaxArenaView ||
           size_for(scale * f_camera, extent_y) > physics::kMaxArenaView) {
      scale *= 0.9;
    }
    const double f = scale * f_camera;
    render_w = std::max(16, size_for(f, extent_x));
    render_h = std::max(16, size_for(f, extent_y));
    const double cx = 0.5 * (render_w - 1), cy = 0.5 * (render_h - 1);
    for (int v = 0; v < camera.height_px; ++v) {
      float* mx = map_x.ptr<float>(v);
      float* my = map_y.ptr<float>(v);
      for (int u = 0; u < camera.width_px; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * camera.width_px + u;
        mx[u] = valid[i] ? static_cast<float>(cx + f * rays[i].x()) : -10.0f;
        my[u] = valid[i] ? static_cast<float>(cy + f * rays[i].y()) : -10.0f;
      }
    }
    cv::convertMaps(map_x, map_y, map_fast, map_frac, CV_16SC2);
    s->view.width = render_w;
    s->view.height = render_h;
    s->view.f_px = f;
  }

  cv::Mat warp(const physics::RgbImage& image) const {
    const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
    cv::Mat bgr, out;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::remap(bgr, out, map_fast, map_frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    return out;
  }

  // The label image (0 floor, 1 + i object i) on the camera's pixels.
  cv::Mat labels() {
    std::vector<int> l = arena->renderObjectLabels();
    const cv::Mat rendered(render_h, render_w, CV_32S, l.data());
    cv::Mat out;
    cv::remap(rendered, out, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
    return out;
  }

  void place() {
    for (std::size_t i = 0; i < objects.size(); ++i) arena->setObjectPose(i, objects[i].center_W_m);
  }
};

LitArenaRenderer::LitArenaRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                                   const LitScene& scene, const LitArenaParams& params)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  vision::validate(camera);
  vision::validate(palette);
  validate(params);
  m.camera = camera;
  m.camera.H_image_floor = vision::normalizedHomography(camera.H_image_floor, camera.width_px, camera.height_px);
  m.palette = palette;
  m.params = params;
  m.pose = vision::pinholePose(camera);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const LitObject& o = scene.objects[i];
    const std::string key = "objects[" + std::to_string(i) + "]";
    requirePositive(key + ".radius", o.radius_m);
    requireFinite(key + ".center", o.center_W_m.norm());
    if (o.shape == physics::ArenaShape::kCylinder) requirePositive(key + ".height", o.height_m);
  }
  m.objects = scene.objects;
  m.scene_objects = scene.objects.size();
  m.robot = scene.robot;
  if (scene.robot) {
    if (palette.robot_marker.kind != vision::MarkerKind::kDiscs)
      throw ParamError(fields::keyOf(&vision::Palette::classes), "robot_marker: discs (the mujoco engine draws no ArUco marker)",
                       vision::markerKindName(palette.robot_marker.kind));
    requirePositive("robot.marker_height", scene.robot->marker_height_m);
    for (const LitObject& o : m.markerDiscs(*scene.robot)) m.objects.push_back(o);
  }
  physics::ArenaSpec spec = m.spec();
  m.makeView(&spec);
  try {
    m.arena = std::make_unique<physics::ArenaRenderer>(spec);
  } catch (const std::invalid_argument& e) {
    throw ParamError("arena", "a scene MuJoCo can draw", e.what());
  }
}

LitArenaRenderer::~LitArenaRenderer() = default;

const vision::PinholePose& LitArenaRenderer::pinhole() const { return impl_->pose; }

std::string LitArenaRenderer::description() const {
  return impl_->arena->description() + ", render " + std::to_string(impl_->render_w) + "x" +
         std::to_string(impl_->render_h);
}

void LitArenaRenderer::setObjectCenter(std::size_t i, const Eigen::Vector2d& center_W_m) {
  Impl& m = *impl_;
  if (i >= m.scene_objects) throw std::out_of_range("lit arena: no object " + std::to_string(i));
  requireFinite("object.center", center_W_m.norm());
  m.objects[i].center_W_m = center_W_m;
}

void LitArenaRenderer::setRobotPose(const Eigen::Vector2d& p_W_m, double heading_rad) {
  Impl& m = *impl_;
  if (!m.robot) throw std::logic_error("lit arena: the scene has no robot");
  m.robot->p_W_m = p_W_m;
  m.robot->heading_rad = heading_rad;
  const std::vector<LitObject> discs = m.markerDiscs(*m.robot);
  for (std::size_t k = 0; k < discs.size(); ++k) m.objects[m.scene_objects + k] = discs[k];
}

LitFrame LitArenaRenderer::render(bool truth) {
  Impl& m = *impl_;
  m.place();
  LitFrame out;
  cv::Mat image = m.warp(m.arena->render());
  if (m.params.blur_px > 0.0) cv::GaussianBlur(image, image, cv::Size(), m.params.blur_px);
  if (m.params.noise_sigma > 0.0) {
    cv::Mat noisy(image.size(), CV_32FC3);
    cv::RNG rng(m.params.seed + m.frame);
    rng.fill(noisy, cv::RNG::NORMAL, 0.0, m.params.noise_sigma);
    cv::Mat real;
    image.convertTo(real, CV_32FC3);
    real += noisy;
    real.convertTo(image, CV_8UC3);  // rounds and saturates
  }
  ++m.frame;
  out.bgr = image;
  out.robot = m.robot;
  for (const LitObject& o : m.objects) {
    LitObjectTruth t;
    t.object = o;
    const auto px = vision::floorToPixel(m.camera, o.center_W_m);
    if (px) t.center_px = *px;
    out.objects.push_back(t);
  }
  if (!truth) return out;
  const cv::Mat all = m.labels();
  for (std::size_t i = 0; i < m.objects.size(); ++i)
    out.objects[i].visible_px = cv::countNonZero(all == static_cast<int>(i) + 1);
  for (std::size_t i = 0; i < m.objects.size(); ++i) {
    for (std::size_t j = 0; j < m.objects.size(); ++j) m.arena->setObjectVisible(j, j == i);
    const cv::Mat alone = m.labels() == static_cast<int>(i) + 1;
    LitObjectTruth& t = out.objects[i];
    t.unoccluded_px = cv::countNonZero(alone);
    const int w = alone.cols, h = alone.rows;
    const bool at_border = cv::countNonZero(alone.row(0)) + cv::countNonZero(alone.row(h - 1)) +
                               cv::countNonZero(alone.col(0)) + cv::countNonZero(alone.col(w - 1)) > 0;
    t.partial = at_border || t.visible_px < kWholeShare * t.unoccluded_px || t.unoccluded_px == 0;
  }
  for (std::size_t j = 0; j < m.objects.size(); ++j) m.arena->setObjectVisible(j, true);
  return out;
}

namespace {

template <typename Archive>
void describeTruth(Archive& a, const LitFrame& frame, const vision::PinholePose& pose,
                   const LitArenaParams& params) {
  using outputs::field;
  using outputs::object;
  a(object("image", [&](auto& i) {
    i(field("width", frame.bgr.cols).unit("px"));
    i(field("height", frame.bgr.rows).unit("px"));
  }));
  a(object("pinhole", [&](auto& p) {
     p(field("K", pose.K).unit("px"));
     p(field("R_CW", pose.R_CW).doc("world to camera rotation"));
     p(field("p_W_camera", pose.p_W_camera).unit("m"));
     p(field("rms_px", pose.rms_px).unit("px").doc("of the pinhole against the homography"));
   }).doc("the camera MuJoCo rendered with"));
  a(object("light", [&](auto& l) {
    l(field("height", params.light_height_m).unit("m"));
    l(field("offset", params.light_offset_W_m).unit("m"));
    l(field("colour_temperature", params.colour_temperature_K).unit("K"));
    l(field("white_balance", params.white_balance));
    l(field("intensity", params.light_intensity));
    l(field("ambient", params.ambient));
    l(field("lamp_radius", params.lamp_radius_m).unit("m"));
    l(field("shadows", params.shadows));
  }));
  a(object("sensor", [&](auto& n) {
    n(field("noise", params.noise_sigma).unit("grey levels"));
    n(field("seed", params.seed));
    n(field("blur", params.blur_px).unit("px"));
  }));
  a(outputs::list("objects", frame.objects, [](auto& o, const LitObjectTruth& t) {
     const LitObject& obj = t.object;
     o(field("name", obj.name));
     o(field("role", obj.role));
     o(field("shape", std::string(physics::arenaShapeName(obj.shape))).choices({"ball", "cylinder"}));
     o(field("center", obj.center_W_m).unit("m"));
     o(field("radius", obj.radius_m).unit("m"));
     o(field("height", obj.shape == physics::ArenaShape::kBall ? 2.0 * obj.radius_m : obj.height_m).unit("m"));
     o(field("color_bgr", obj.color).in(0, 255));
     o(field("visible_px", t.visible_px).nonNegative().doc("camera pixels where it is seen"));
     o(field("unoccluded_px", t.unoccluded_px).nonNegative().doc("pixels it would cover alone"));
     o(field("partial", t.partial).doc("cut by the image border or covered by another object"));
     o(field("pixel", t.center_px)
           .unit("px")
           .doc("null: the contact point is behind the camera or beyond the lens model's fold"));
   }).doc("scene order; the robot's marker discs last"));
  const LitRobot robot = frame.robot.value_or(LitRobot{});
  a(object("robot", [&](auto& r) {
     r(field("position", robot.p_W_m).unit("m"));
     r(field("heading", robot.heading_rad).unit("rad"));
     r(field("marker_radius", robot.marker_radius_m).unit("m"));
   })
        .nullUnless(frame.robot.has_value())
        .doc("null: the scene has no robot"));
}

}  // namespace

nlohmann::json litFrameTruthJson(const LitFrame& frame, const vision::PinholePose& pose,
                                 const LitArenaParams& params) {
  return io::outputJson([&](auto& a) { describeTruth(a, frame, pose, params); });
}

io::OutputFormat truthOutputFormat() {
  return {"render-truth", "quadtrack render --engine mujoco --truth",
          "The ground truth of a frame rendered by MuJoCo under a lamp (docs/commands/vision.md, "
          "render --engine mujoco).",
          [] {
            const LitFrame frame;
            const vision::PinholePose pose;
            const LitArenaParams params;
            return io::OutputSchema::described([&](io::OutputSchema& a) { describeTruth(a, frame, pose, params); });
          }};
}

std::string LitRenderSummary::text() const {
  std::string t = "render: wrote " + image + " (" + std::to_string(width_px) + "x" +
                  std::to_string(height_px) + "), " + std::to_string(objects) + " objects by MuJoCo";
  if (outside > 0) t += ", " + std::to_string(outside) + " of them centred outside the image";
  t += "\n";
  if (!truth.empty()) t += "wrote " + truth + " (ground truth)\n";
  return t;
}

LitRenderSummary renderLitScenario(const Scenario& scenario, const vision::CameraModel& camera,
                                   const vision::Palette& palette, double marker_radius_m,
                                   double robot_heading_rad, physics::ArenaShape shape,
                                   const LitArenaParams& params, const std::string& image_path,
                                   const std::string& truth_path) {
  const LitScene scene = litScenarioScene(scenario, palette, marker_radius_m, robot_heading_rad, shape);
  LitArenaRenderer renderer(camera, palette, scene, params);
  const LitFrame frame = renderer.render(!truth_path.empty());
  vision::writeImage(image_path, frame.bgr);
  if (!truth_path.empty())
    io::writeFileAtomic(truth_path, litFrameTruthJson(frame, renderer.pinhole(), params).dump(1) + "\n");
  LitRenderSummary summary;
  summary.image = image_path;
  summary.truth = truth_path;
  summary.width_px = frame.bgr.cols;
  summary.height_px = frame.bgr.rows;
  summary.objects = frame.objects.size();
  summary.pinhole_rms_px = renderer.pinhole().rms_px;
  for (const LitObjectTruth& t : frame.objects) {
    const bool inside = t.center_px && t.center_px->x() >= 0 && t.center_px->y() >= 0 &&
                        t.center_px->x() <= camera.width_px - 1 && t.center_px->y() <= camera.height_px - 1;
    if (!inside) ++summary.outside;
  }
  return summary;
}

}  // namespace quadtrack::loop
