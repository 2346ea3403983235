#include "quadtrack/physics/arena_render.hpp"
#include "quadtrack/physics/simulation.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "quadtrack/common/format.hpp"
#include "src/physics/egl_context.hpp"

namespace quadtrack::physics {
namespace {

// The arena's MJCF numbers, at 10 significant digits (the robot's model.cpp writes 12).
std::string arenaNumber(double v) { return formatSignificant(v, 10); }
std::string arenaVector(const Eigen::Vector3d& v) {
  return arenaNumber(v.x()) + " " + arenaNumber(v.y()) + " " + arenaNumber(v.z());
}

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument("arena: " + field + ": expected " + expected);
}
void requireUnit(double v, const std::string& field) {
  require(std::isfinite(v) && v >= 0.0 && v <= 1.0, field, "a value in [0, 1], found " + arenaNumber(v));
}
void requireColour(const Eigen::Vector3d& c, const std::string& field) {
  for (int k = 0; k < 3; ++k) requireUnit(c(k), field + "[" + std::to_string(k) + "]");
}
void requireFinite(const Eigen::Vector3d& v, const std::string& field) {
  require(v.allFinite(), field, "finite numbers");
}

// Four points on the lamp's disc (perpendicular to its aim), for a penumbra.
constexpr int kLampPoints = 4;

std::array<Eigen::Vector3d, kLampPoints> lampPoints(const ArenaLight& light) {
  const Eigen::Vector3d axis = (light.aim_W_m - light.p_W_m).normalized();
  Eigen::Vector3d u = axis.cross(Eigen::Vector3d::UnitX());
  if (u.norm() < 0.1) u = axis.cross(Eigen::Vector3d::UnitY());
  u.normalize();
  const Eigen::Vector3d v = axis.cross(u);
  std::array<Eigen::Vector3d, kLampPoints> p;
  for (int k = 0; k < kLampPoints; ++k) {
    const double a = 2.0 * M_PI * (k + 0.5) / kLampPoints;
    p[static_cast<std::size_t>(k)] = light.p_W_m + light.radius_m * (std::cos(a) * u + std::sin(a) * v);
  }
  return p;
}

// A thin cylinder is drawn this tall, sunk into the floor up to its given top:
// a disc a few millimetres thick shadows itself in speckles (shadow acne).
constexpr double kMinDrawnHeight_m = 0.03;

// The centre height and half height of a cylinder as drawn.
std::pair<double, double> drawnCylinder(const ArenaObject& o) {
  const double half = 0.5 * std::max(o.height_m, kMinDrawnHeight_m);
  return {o.height_m - half, half};
}

// MuJoCo's spot shadow map spans at most 160 degrees (2 cutoff x shadowscale 1):
// a wider cone would have a shadowed rim where the map ends.
constexpr double kMaxCutoffDeg = 80.0;

// The spot's half angle: the floor the camera sees lies inside its cone, with 5 degrees to spare.
double lampCutoffDeg(const ArenaSpec& spec) {
  const ArenaView& v = spec.view;
  const Eigen::Vector3d axis = (spec.light.aim_W_m - spec.light.p_W_m).normalized();
  double widest = 0.0;
  // Corners and mid-sides of the image, as fractions of its width and height.
  static constexpr double kU[8] = {0, 0.5, 1, 1, 1, 0.5, 0, 0};
  static constexpr double kV[8] = {0, 0, 0, 0.5, 1, 1, 1, 0.5};
  for (int k = 0; k < 8; ++k) {
    const double u = kU[k], w = kV[k];
    const Eigen::Vector3d ray_C((u - 0.5) * v.width / v.f_px, (w - 0.5) * v.height / v.f_px, 1.0);
    const Eigen::Vector3d ray_W = v.R_CW.transpose() * ray_C;
    if (ray_W.z() >= -1e-6) return kMaxCutoffDeg;  // the view reaches the horizon
    const Eigen::Vector3d floor = v.p_W_camera_m - ray_W * (v.p_W_camera_m.z() / ray_W.z());
    const Eigen::Vector3d to = (floor - spec.light.p_W_m).normalized();
    widest = std::max(widest, std::acos(std::clamp(to.dot(axis), -1.0, 1.0)));
  }
  return std::clamp(widest * 180.0 / M_PI + 5.0, 10.0, kMaxCutoffDeg);
}

}  // namespace

const char* arenaShapeName(ArenaShape shape) {
  return fields::nameOf(shape);
}

void validate(const ArenaSpec& spec) {
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    const ArenaObject& o = spec.objects[i];
    const std::string key = "objects[" + std::to_string(i) + "].";
    require(o.center_W_m.allFinite(), key + "center_W_m", "finite numbers");
    require(std::isfinite(o.radius_m) && o.radius_m > 0.0, key + "radius_m", "> 0, found " + arenaNumber(o.radius_m));
    require(o.shape == ArenaShape::kBall || (std::isfinite(o.height_m) && o.height_m > 0.0),
            key + "height_m", "> 0, found " + arenaNumber(o.height_m));
    requireColour(o.rgb, key + "rgb");
    requireUnit(o.specular, key + "specular");
    requireUnit(o.shininess, key + "shininess");
  }
  const ArenaLight& l = spec.light;
  requireFinite(l.p_W_m, "light.p_W_m");
  requireFinite(l.aim_W_m, "light.aim_W_m");
  require(l.p_W_m.z() > 0.0, "light.p_W_m", "a lamp above the floor (z > 0), found z = " + arenaNumber(l.p_W_m.z()));
  require((l.aim_W_m - l.p_W_m).norm() > 1e-6, "light.aim_W_m", "a point away from the lamp");
  for (int k = 0; k < 3; ++k)
    require(std::isfinite(l.rgb(k)) && l.rgb(k) >= 0.0 && l.rgb(k) <= 4.0, "light.rgb",
            "values in [0, 4], found " + arenaNumber(l.rgb(k)));
  requireColour(l.ambient_rgb, "light.ambient_rgb");
  requireUnit(l.specular, "light.specular");
  require(std::isfinite(l.radius_m) && l.radius_m >= 0.0, "light.radius_m", ">= 0");
  const ArenaFloor& f = spec.floor;
  requireColour(f.rgb, "floor.rgb");
  requireUnit(f.tile_contrast, "floor.tile_contrast");
  requireUnit(f.speckle, "floor.speckle");
  require(std::isfinite(f.tile_m) && f.tile_m > 0.0, "floor.tile_m", "> 0");
  require(std::isfinite(f.half_size_m) && f.half_size_m > 0.0, "floor.half_size_m", "> 0");
  const ArenaView& v = spec.view;
  require(v.width >= 16 && v.height >= 16 && v.width <= kMaxArenaView && v.height <= kMaxArenaView,
          "view.width", "a size in 16 .. " + std::to_string(kMaxArenaView) + " px, found " +
                            std::to_string(v.width) + "x" + std::to_string(v.height));
  require(std::isfinite(v.f_px) && v.f_px > 0.0, "view.f_px", "> 0");
  requireFinite(v.p_W_camera_m, "view.p_W_camera_m");
  const Eigen::Matrix3d RRt = v.R_CW * v.R_CW.transpose();
  require(v.R_CW.allFinite() && (RRt - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
              v.R_CW.determinant() > 0.0,
          "view.R_CW", "a rotation");
}

std::string arenaMjcf(const ArenaSpec& spec) {
  validate(spec);
  const ArenaView& v = spec.view;
  const ArenaLight& l = spec.light;
  const ArenaFloor& f = spec.floor;
  const double fovy_deg = 2.0 * std::atan(0.5 * v.height / v.f_px) * 180.0 / M_PI;
  const double far = 2.0 * ((v.p_W_camera_m - l.aim_W_m).norm() + f.half_size_m);
  const double extent = 2.0 * f.half_size_m;
  // The near plane a tenth of the camera's height up (nothing is that close to a
  // ceiling camera): a far near plane keeps the depth buffer fine enough to
  // tell a 2 mm disc from the floor under it.
  const double near = std::max(0.05, 0.1 * v.p_W_camera_m.z());
  std::ostringstream x;
  x << "<mujoco model=\"quadtrack arena\">\n"
    << "  <compiler angle=\"radian\"/>\n"
    << "  <statistic center=\"" << arenaVector(l.aim_W_m) << "\" extent=\"" << arenaNumber(extent) << "\"/>\n"
    << "  <visual>\n"
    << "    <global offwidth=\"" << kMaxArenaView << "\" offheight=\"" << kMaxArenaView << "\" fovy=\""
    << arenaNumber(fovy_deg) << "\"/>\n"
    << "    <quality shadowsize=\"4096\" offsamples=\"8\"/>\n"
    // The headlight only as the ambient term: the lamp is the light.
    << "    <headlight ambient=\"" << arenaVector(l.ambient_rgb) << "\" diffuse=\"0 0 0\" specular=\"0 0 0\"/>\n"
    // znear and zfar are in units of the extent; the shadow map spans the whole cone (scale 1).
    << "    <map znear=\"" << arenaNumber(near / extent) << "\" zfar=\"" << arenaNumber(far / extent)
    << "\" shadowscale=\"1\"/>\n"
    << "  </visual>\n"
    << "  <asset>\n";
  const Eigen::Vector3d dark = f.rgb * (1.0 - f.tile_contrast);
  x << "    <texture name=\"floor\" type=\"2d\" builtin=\"checker\" width=\"1024\" height=\"1024\" rgb1=\""
    << arenaVector(f.rgb) << "\" rgb2=\"" << arenaVector(dark) << "\" mark=\"random\" random=\"" << arenaNumber(f.speckle)
    << "\" markrgb=\"" << arenaVector(f.rgb * 0.9) << "\"/>\n"
    // A 2x2 checker per texture: it repeats once every two tiles.
    << "    <material name=\"floor\" texture=\"floor\" texuniform=\"true\" texrepeat=\""
    << arenaNumber(0.5 / f.tile_m) << " " << arenaNumber(0.5 / f.tile_m)
    << "\" specular=\"0.05\" shininess=\"0.1\" reflectance=\"0\"/>\n";
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    const ArenaObject& o = spec.objects[i];
    x << "    <material name=\"object" << i << "\" rgba=\"" << arenaVector(o.rgb) << " 1\" specular=\""
      << arenaNumber(o.specular) << "\" shininess=\"" << arenaNumber(o.shininess) << "\" reflectance=\"0\"/>\n";
  }
  x << "  </asset>\n  <worldbody>\n";
  const double distance = (l.aim_W_m - l.p_W_m).norm();
  const Eigen::Vector3d dir = (l.aim_W_m - l.p_W_m) / distance;
  const Eigen::Vector3d each = l.rgb / kLampPoints;
  // Inverse-square falloff, 1 at the aim point: a low lamp lights the floor unevenly.
  const double a2 = 1.0 / (distance * distance);
  const double cutoff_deg = lampCutoffDeg(spec);
  for (const Eigen::Vector3d& p : lampPoints(l)) {
    x << "    <light pos=\"" << arenaVector(p) << "\" dir=\"" << arenaVector(dir) << "\" diffuse=\"" << arenaVector(each)
      << "\" specular=\"" << arenaVector(Eigen::Vector3d::Constant(l.specular / kLampPoints))
      << "\" ambient=\"0 0 0\" castshadow=\"" << (l.shadows ? "true" : "false")
      << "\" cutoff=\"" << arenaNumber(cutoff_deg) << "\" exponent=\"0\" attenuation=\"0 0 " << arenaNumber(a2)
      << "\"/>\n";
  }
  x << "    <geom name=\"floor\" type=\"plane\" size=\"" << arenaNumber(f.half_size_m) << " " << arenaNumber(f.half_size_m)
    << " 0.1\" material=\"floor\"/>\n";
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    const ArenaObject& o = spec.objects[i];
    const bool ball = o.shape == ArenaShape::kBall;
    const double z = ball ? o.radius_m : drawnCylinder(o).first;
    x << "    <body name=\"object" << i << "\" mocap=\"true\" pos=\"" << arenaNumber(o.center_W_m.x()) << " "
      << arenaNumber(o.center_W_m.y()) << " " << arenaNumber(z) << "\">\n      <geom type=\""
      << (ball ? "sphere" : "cylinder") << "\" size=\"" << arenaNumber(o.radius_m);
    if (!ball) x << " " << arenaNumber(drawnCylinder(o).second);
    x << "\" material=\"object" << i << "\" contype=\"0\" conaffinity=\"0\"/>\n    </body>\n";
  }
  // MuJoCo's camera looks along its -z with y up: x = C's x, y = -C's y.
  const Eigen::Vector3d cx = v.R_CW.row(0).transpose(), cy = -v.R_CW.row(1).transpose();
  x << "    <camera name=\"ceiling\" pos=\"" << arenaVector(v.p_W_camera_m) << "\" xyaxes=\"" << arenaVector(cx) << " "
    << arenaVector(cy) << "\" fovy=\"" << arenaNumber(fovy_deg) << "\"/>\n";
  x << "  </worldbody>\n</mujoco>\n";
  return x.str();
}

struct ArenaRenderer::Impl {
  EglContext egl{"arena rendering"};  // first: it outlives MuJoCo's GL context
  mjModel* m = nullptr;
  mjData* d = nullptr;
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext gl;
  bool scene_made = false, gl_made = false;
  ArenaSpec spec;
  std::vector<int> body_of_object;   // model body id per object
  std::vector<int> geom_of_object;   // model geom id per object
  std::vector<double> object_z;      // centre height per object
  std::vector<std::uint8_t> buffer;  // bottom-up pixels

  ~Impl() {
    egl.tryMakeCurrent();
    if (gl_made) mjr_freeContext(&gl);
    if (scene_made) mjv_freeScene(&scene);
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }

  void makeCurrent() const { egl.makeCurrent(); }

  // The scene at the current state, in colours or (segmented) in the ids
  // MuJoCo gives each scene geom; the hidden group 5 is not drawn.
  mjrRect updateScene(bool segmented) {
    makeCurrent();
    mj_kinematics(m, d);
    option.geomgroup[5] = 0;
    scene.flags[mjRND_SEGMENT] = scene.flags[mjRND_IDCOLOR] = segmented ? 1 : 0;
    mjv_updateScene(m, d, &option, nullptr, &camera, mjCAT_ALL, &scene);
    return mjrRect{0, 0, spec.view.width, spec.view.height};
  }

  void readBack(const mjrRect& viewport) {
    buffer.resize(static_cast<std::size_t>(3 * viewport.width * viewport.height));
    mjr_readPixels(buffer.data(), nullptr, viewport, &gl);
  }
};

ArenaRenderer::ArenaRenderer(const ArenaSpec& spec) {
  const std::string xml = arenaMjcf(spec);  // validates
  impl_ = std::make_unique<Impl>();         // the EGL context, once the spec is known good
  Impl& r = *impl_;
  r.spec = spec;

  char error[1000] = "";
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const char* file = "arena.xml";
  if (mj_makeEmptyFileVFS(&vfs, file, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("arena rendering: MuJoCo's virtual file system is full");
  std::memcpy(vfs.filedata[vfs.nfile - 1], xml.data(), xml.size());
  routeMujocoMessages();
  r.m = mj_loadXML(file, &vfs, error, sizeof error);
  mj_deleteVFS(&vfs);
  if (!r.m) throw std::runtime_error(std::string("arena rendering: MuJoCo refused the model: ") + error);
  r.d = mj_makeData(r.m);
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    const std::string name = "object" + std::to_string(i);
    const int body = mj_name2id(r.m, mjOBJ_BODY, name.c_str());
    r.body_of_object.push_back(body);
    r.geom_of_object.push_back(r.m->body_geomadr[body]);
    const ArenaObject& o = spec.objects[i];
    r.object_z.push_back(o.shape == ArenaShape::kBall ? o.radius_m : drawnCylinder(o).first);
  }
  mj_forward(r.m, r.d);

  mjv_defaultScene(&r.scene);
  mjv_defaultCamera(&r.camera);
  mjv_defaultOption(&r.option);
  mjr_defaultContext(&r.gl);
  mjv_makeScene(r.m, &r.scene, 1000);
  r.scene_made = true;
  mjr_makeContext(r.m, &r.gl, mjFONTSCALE_100);
  r.gl_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &r.gl);
  if (r.gl.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("arena rendering: MuJoCo has no offscreen buffer");
  r.camera.type = mjCAMERA_FIXED;
  r.camera.fixedcamid = mj_name2id(r.m, mjOBJ_CAMERA, "ceiling");
  r.scene.flags[mjRND_SKYBOX] = 0;
  r.scene.flags[mjRND_SHADOW] = spec.light.shadows ? 1 : 0;
  description_ = r.egl.description();
}

ArenaRenderer::~ArenaRenderer() = default;

std::size_t ArenaRenderer::objectCount() const { return impl_->spec.objects.size(); }
const ArenaView& ArenaRenderer::view() const { return impl_->spec.view; }

void ArenaRenderer::setObjectPose(std::size_t i, const Eigen::Vector2d& center_W_m, double yaw_rad) {
  Impl& r = *impl_;
  if (i >= r.body_of_object.size()) throw std::out_of_range("arena: no object " + std::to_string(i));
  if (!center_W_m.allFinite() || !std::isfinite(yaw_rad))
    throw std::invalid_argument("arena: object pose: expected finite numbers");
  const int mocap = r.m->body_mocapid[r.body_of_object[i]];
  mjtNum* p = r.d->mocap_pos + 3 * mocap;
  p[0] = center_W_m.x();
  p[1] = center_W_m.y();
  p[2] = r.object_z[i];
  mjtNum* q = r.d->mocap_quat + 4 * mocap;
  q[0] = std::cos(0.5 * yaw_rad);
  q[1] = q[2] = 0.0;
  q[3] = std::sin(0.5 * yaw_rad);
  r.spec.objects[i].center_W_m = center_W_m;
}

void ArenaRenderer::setObjectVisible(std::size_t i, bool visible) {
  Impl& r = *impl_;
  if (i >= r.geom_of_object.size()) throw std::out_of_range("arena: no object " + std::to_string(i));
  // Group 5 is not drawn (mjvOption.geomgroup), group 0 is.
  r.m->geom_group[r.geom_of_object[i]] = visible ? 0 : 5;
}

RgbImage ArenaRenderer::render() {
  Impl& r = *impl_;
  const mjrRect viewport = r.updateScene(false);
  const ArenaView& v = r.spec.view;
  mjr_render(viewport, &r.scene, &r.gl);
  r.readBack(viewport);
  RgbImage image;
  image.width = v.width;
  image.height = v.height;
  image.rgb.resize(r.buffer.size());
  const std::size_t row = static_cast<std::size_t>(3 * v.width);
  for (int y = 0; y < v.height; ++y)
    std::memcpy(&image.rgb[static_cast<std::size_t>(y) * row],
                &r.buffer[static_cast<std::size_t>(v.height - 1 - y) * row], row);
  return image;
}

std::vector<int> ArenaRenderer::renderObjectLabels() {
  Impl& r = *impl_;
  const mjrRect viewport = r.updateScene(true);
  const ArenaView& v = r.spec.view;
  // segid + 1 is the colour of scene geom segid; its model geom tells the object.
  std::vector<int> label_of_segid(static_cast<std::size_t>(r.scene.ngeom) + 1, 0);
  for (int g = 0; g < r.scene.ngeom; ++g) {
    const mjvGeom& geom = r.scene.geoms[g];
    if (geom.segid < 0 || geom.objtype != mjOBJ_GEOM) continue;
    for (std::size_t i = 0; i < r.geom_of_object.size(); ++i) {
      if (r.geom_of_object[i] == geom.objid)
        label_of_segid[static_cast<std::size_t>(geom.segid) + 1] = static_cast<int>(i) + 1;
    }
  }
  mjr_render(viewport, &r.scene, &r.gl);
  r.readBack(viewport);
  r.scene.flags[mjRND_SEGMENT] = r.scene.flags[mjRND_IDCOLOR] = 0;
  std::vector<int> labels(static_cast<std::size_t>(v.width * v.height), 0);
  for (int y = 0; y < v.height; ++y) {
    const std::uint8_t* in = &r.buffer[static_cast<std::size_t>(3 * (v.height - 1 - y) * v.width)];
    for (int x = 0; x < v.width; ++x) {
      const std::size_t id = in[3 * x] | (in[3 * x + 1] << 8) | (in[3 * x + 2] << 16);
      // Multisampled edges blend two ids into a colour of neither: floor.
      if (id < label_of_segid.size())
        labels[static_cast<std::size_t>(y * v.width + x)] = label_of_segid[id];
    }
  }
  return labels;
}

}  // namespace quadtrack::physics
