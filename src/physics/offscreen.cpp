#include "quadtrack/physics/offscreen.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "quadtrack/physics/simulation.hpp"

namespace quadtrack::physics {
namespace {

std::string eglError(const std::string& what) {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
  return "offscreen rendering: " + what + " (EGL error " + code + ")";
}

}  // namespace

struct OffscreenRenderer::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::unique_ptr<Simulation> sim;  // the model and a data to set states into
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext gl;
  bool scene_made = false, gl_made = false;
  ViewParams view;

  ~Impl() {
    if (gl_made) mjr_freeContext(&gl);
    if (scene_made) mjv_freeScene(&scene);
    if (context != EGL_NO_CONTEXT) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(display, context);
    }
    if (display != EGL_NO_DISPLAY) eglTerminate(display);
  }
};

OffscreenRenderer::OffscreenRenderer(const PhysicsRobot& robot, const ViewParams& view)
    : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.view = view;
  if (view.width < 16 || view.height < 16 || view.width > 1280 || view.height > 960)
    throw std::invalid_argument("offscreen rendering: image size outside 16x16 .. 1280x960");
  // The surfaceless platform needs no display server (EGL_MESA_platform_surfaceless).
  auto get_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_display) throw std::runtime_error(eglError("no eglGetPlatformDisplayEXT"));
  r.display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint major = 0, minor = 0;
  if (r.display == EGL_NO_DISPLAY || !eglInitialize(r.display, &major, &minor))
    throw std::runtime_error(eglError("no surfaceless EGL display"));
  const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                              EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_DEPTH_SIZE, 24, EGL_NONE};
  EGLConfig config;
  EGLint count = 0;
  if (!eglChooseConfig(r.display, attributes, &config, 1, &count) || count < 1)
    throw std::runtime_error(eglError("no OpenGL-capable EGL configuration"));
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(eglError("EGL cannot bind OpenGL"));
  r.context = eglCreateContext(r.display, config, EGL_NO_CONTEXT, nullptr);
  if (r.context == EGL_NO_CONTEXT || !eglMakeCurrent(r.display, EGL_NO_SURFACE, EGL_NO_SURFACE, r.context))
    throw std::runtime_error(eglError("no OpenGL context"));

  r.sim = std::make_unique<Simulation>(robot);
  const mjModel* m = static_cast<const mjModel*>(r.sim->model());
  mjv_defaultScene(&r.scene);
  mjv_defaultCamera(&r.camera);
  mjv_defaultOption(&r.option);
  mjr_defaultContext(&r.gl);
  mjv_makeScene(m, &r.scene, 2000);
  r.scene_made = true;
  mjr_makeContext(m, &r.gl, mjFONTSCALE_100);
  r.gl_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &r.gl);
  if (r.gl.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("offscreen rendering: MuJoCo has no offscreen buffer");
  r.camera.type = mjCAMERA_TRACKING;
  r.camera.trackbodyid = mj_name2id(m, mjOBJ_BODY, "torso");
  r.camera.distance = view.distance_m;
  r.camera.azimuth = view.azimuth_deg;
  r.camera.elevation = view.elevation_deg;
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  description_ = "EGL " + std::to_string(major) + "." + std::to_string(minor) + ", " +
                 (renderer ? renderer : "unknown OpenGL renderer");
}

OffscreenRenderer::~OffscreenRenderer() = default;

RgbImage OffscreenRenderer::render(const std::vector<double>& qpos) {
  Impl& r = *impl_;
  r.sim->setPositions(qpos);
  const mjModel* m = static_cast<const mjModel*>(r.sim->model());
  mjData* d = static_cast<mjData*>(r.sim->mutableData());
  const mjrRect viewport{0, 0, r.view.width, r.view.height};
  mjv_updateScene(m, d, &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
  mjr_render(viewport, &r.scene, &r.gl);
  RgbImage image;
  image.width = r.view.width;
  image.height = r.view.height;
  std::vector<std::uint8_t> bottom_up(static_cast<std::size_t>(3 * image.width * image.height));
  mjr_readPixels(bottom_up.data(), nullptr, viewport, &r.gl);
  image.rgb.resize(bottom_up.size());
  const std::size_t row = static_cast<std::size_t>(3 * image.width);
  for (int y = 0; y < image.height; ++y)
    std::memcpy(&image.rgb[static_cast<std::size_t>(y) * row],
                &bottom_up[static_cast<std::size_t>(image.height - 1 - y) * row], row);
  return image;
}

}  // namespace quadtrack::physics
