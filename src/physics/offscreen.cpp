#include "quadtrack/physics/offscreen.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "quadtrack/physics/simulation.hpp"
#include "src/physics/egl_context.hpp"

namespace quadtrack::physics {

struct OffscreenRenderer::Impl {
  EglContext egl{"offscreen rendering"};  // first: it outlives MuJoCo's GL context
  std::unique_ptr<Simulation> sim;  // the model and a data to set states into
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext gl;
  bool scene_made = false, gl_made = false;
  ViewParams view;

  ~Impl() {
    egl.tryMakeCurrent();
    if (gl_made) mjr_freeContext(&gl);
    if (scene_made) mjv_freeScene(&scene);
  }
};

OffscreenRenderer::OffscreenRenderer(const PhysicsRobot& robot, const ViewParams& view) {
  if (view.width < 16 || view.height < 16 || view.width > 1280 || view.height > 960)
    throw std::invalid_argument("offscreen rendering: image size outside 16x16 .. 1280x960");
  impl_ = std::make_unique<Impl>();  // the EGL context, once the view is known good
  Impl& r = *impl_;
  r.view = view;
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
  description_ = r.egl.description();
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
