#pragma once
// The ceiling camera's frames under a real light (docs/commands/vision.md
// "render --engine mujoco"): MuJoCo draws the arena (physics/arena_render.hpp:
// a lamp at a chosen height and colour temperature, soft shadows, specular
// highlights, balls and cylinders of the palette's colours, a textured floor)
// through the pinhole behind the camera file's H (vision::pinholePose); the
// frame is then warped onto the camera file's pixels (so that the floor is
// exactly where H and the lens put it), blurred, and given sensor noise. The
// renderer keeps the MuJoCo model and GL context between frames: move the
// objects and the robot's marker, render again. Each frame comes with its
// ground truth.
//
// Frames and units: W the floor frame, metres; pixels as camera.hpp.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/io/output_json.hpp"
#include "quadtrack/physics/arena_render.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/vision/render.hpp"

namespace quadtrack::loop {

struct LitArenaParams {
  // The lamp: this high above the floor [m], offset on the floor from the
  // point the image centre sees [m] (shadows fall away from it).
  double light_height_m = 5.0;
  Eigen::Vector2d light_offset_W_m = Eigen::Vector2d(-1.5, -1.0);
  double colour_temperature_K = 5000.0;  // of the lamp, 1500 .. 15000 K
  // The share of the lamp's colour cast that the camera's white balance
  // removes, [0, 1]: at 1 a white floor stays grey at any temperature.
  double white_balance = 0.7;
  double light_intensity = 1.0;  // at the floor under the lamp's aim, (0, 4]
  double ambient = 0.3;          // the light that fills shadows, [0, 1]
  double lamp_radius_m = 0.1;    // the lamp's size: the shadows' penumbra
  bool shadows = true;
  // Objects' surfaces (MuJoCo material), [0, 1].
  double specular = 0.5;
  double shininess = 0.6;
  physics::ArenaFloor floor;
  // The sensor.
  double noise_sigma = 2.0;  // Gaussian pixel noise, grey levels per channel
  std::uint64_t seed = 0;    // of the noise (frame k uses seed + k)
  double blur_px = 0.5;      // Gaussian lens blur, sigma [px]
  double supersample = 1.25; // MuJoCo's image has this many pixels per camera pixel (per side)

  /// render --engine mujoco's settings (its flags); the floor's look is not one.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = LitArenaParams;
    const auto unitInterval = [](auto f) { return f.in(0.0, 1.0).optional(); };
    a(field("light_height", &P::light_height_m).unit("m").in(0.05, 100.0).optional()
          .flag("--light-height").doc("the lamp's height above the floor"));
    a(field("light_offset", &P::light_offset_W_m).unit("m").optional()
          .doc("the lamp's offset on the floor from the point the image centre sees"));
    a(field("colour_temperature", &P::colour_temperature_K).unit("K").in(1500.0, 15000.0)
          .optional().flag("--colour-temperature").doc("the lamp's colour temperature"));
    a(unitInterval(field("white_balance", &P::white_balance)).flag("--white-balance")
          .doc("share of the lamp's colour cast that the camera's white balance removes"));
    a(field("light_intensity", &P::light_intensity).interval(0.0, 4.0, true, false).optional()
          .flag("--light-intensity").doc("at the floor under the lamp's aim"));
    a(unitInterval(field("ambient", &P::ambient)).flag("--ambient")
          .doc("the light that fills shadows"));
    a(field("lamp_radius", &P::lamp_radius_m).unit("m").in(0.0, 2.0).optional()
          .flag("--lamp-radius").doc("the lamp's size: the shadows' penumbra"));
    a(field("shadows", &P::shadows).optional().flag("--no-shadows").doc("the lamp casts shadows"));
    a(unitInterval(field("specular", &P::specular)).flag("--specular")
          .doc("objects' specular reflection (MuJoCo material)"));
    a(unitInterval(field("shininess", &P::shininess)).flag("--shininess")
          .doc("objects' shininess (MuJoCo material)"));
    a(field("noise", &P::noise_sigma).unit("grey levels").in(0.0, 64.0).optional().flag("--noise")
          .doc("Gaussian pixel noise per channel"));
    a(field("seed", &P::seed).optional().flag("--seed").doc("seed of the noise (frame k: seed + k)"));
    a(field("blur", &P::blur_px).unit("px").in(0.0, vision::kMaxBlur_px).optional().flag("--blur")
          .doc("Gaussian lens blur sigma"));
    a(field("supersample", &P::supersample).in(0.5, 3.0).optional().flag("--supersample")
          .doc("MuJoCo's pixels per camera pixel (per side)"));
  }
};

/// Throws ParamError keyed by the field (the Describe keys: "light_height",
/// "colour_temperature", "noise", ...) for values out of their ranges.
void validate(const LitArenaParams& params);

struct LitObject {
  std::string name;                   // its palette class, or a name of its own (off-palette)
  vision::Role role = vision::Role::kObstacle;
  physics::ArenaShape shape = physics::ArenaShape::kBall;
  Eigen::Vector2d center_W_m = Eigen::Vector2d::Zero();  // contact point on the floor
  double radius_m = 0.1;
  double height_m = 0.004;            // a cylinder's (a ball's is its diameter)
  vision::Bgr color{0, 0, 255};       // as vision::classColor gives a class's
};

/// The robot's marker: the palette's two discs (robot class at the body
/// centre, heading class ahead), flat cylinders lying on the floor.
struct LitRobot {
  Eigen::Vector2d p_W_m = Eigen::Vector2d::Zero();
  double heading_rad = 0.0;
  double marker_radius_m = 0.15;  // the robot disc's; the heading disc has 0.7 of it
  double marker_height_m = 0.002;
};

struct LitScene {
  std::vector<LitObject> objects;
  std::optional<LitRobot> robot;
};

/// The scenario as render draws it (obstacles in the first obstacle class's
/// colour, a point obstacle as a disc of marker_radius_m, the goal, the robot's
/// marker at the start), objects as `shape`. Throws ParamError ("palette")
/// for a palette without those roles or with an ArUco marker.
LitScene litScenarioScene(const Scenario& scenario, const vision::Palette& palette,
                          double marker_radius_m, double robot_heading_rad,
                          physics::ArenaShape shape);

/// What a frame shows of one object.
struct LitObjectTruth {
  LitObject object;
  std::optional<Eigen::Vector2d> center_px;  // its contact point in the image; empty off the floor
  int visible_px = 0;     // camera pixels where it is seen
  int unoccluded_px = 0;  // pixels it would cover alone
  // Cut by the image border or covered by another object (under 97 % of it seen).
  bool partial = false;
};

struct LitFrame {
  cv::Mat bgr;  // the camera's size, 8-bit BGR
  std::vector<LitObjectTruth> objects;  // scene order; the robot's marker discs last
  std::optional<LitRobot> robot;
};

/// The frame's ground truth as JSON (docs/schemas/render-truth.schema.json).
nlohmann::json litFrameTruthJson(const LitFrame& frame, const vision::PinholePose& pose,
                                 const LitArenaParams& params);
/// `render --engine mujoco --truth`'s file (litFrameTruthJson).
io::OutputFormat truthOutputFormat();

class LitArenaRenderer {
 public:
  /// Throws ParamError for an invalid camera (or one no pinhole explains),
  /// palette or parameters, std::runtime_error when offscreen rendering
  /// cannot work on this machine. `palette` gives the robot marker's classes.
  LitArenaRenderer(const vision::CameraModel& camera, const vision::Palette& palette,
                   const LitScene& scene, const LitArenaParams& params = {});
  ~LitArenaRenderer();
  LitArenaRenderer(const LitArenaRenderer&) = delete;
  LitArenaRenderer& operator=(const LitArenaRenderer&) = delete;

  /// Moves object i of the scene (not the marker's discs).
  void setObjectCenter(std::size_t i, const Eigen::Vector2d& center_W_m);
  /// Moves the robot's marker (the scene must have a robot).
  void setRobotPose(const Eigen::Vector2d& p_W_m, double heading_rad);

  /// The next frame. With `truth`, also each object's visible and unoccluded
  /// pixels (one segmentation render per object: slower).
  LitFrame render(bool truth = true);

  const vision::PinholePose& pinhole() const;
  /// "EGL x.y, <renderer>, render WxH".
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What `render --engine mujoco` did.
struct LitRenderSummary {
  std::string image, truth;  // the files written (truth empty: none asked)
  int width_px = 0, height_px = 0;
  std::size_t objects = 0;   // the marker's discs included
  int outside = 0;           // objects whose contact point is outside the image
  double pinhole_rms_px = 0.0;
  /// "render: wrote IMG (WxH), N objects by MuJoCo under a 3000 K lamp 3 m up[, ...]\n"
  std::string text() const;
};

/// The scenario's frame under the lamp (litScenarioScene, then one render),
/// written to `image_path` (format by extension), and its ground truth JSON to
/// `truth_path` unless empty. Throws ParamError and io::InputError as the
/// parts do, std::runtime_error when offscreen rendering cannot work here.
LitRenderSummary renderLitScenario(const Scenario& scenario, const vision::CameraModel& camera,
                                   const vision::Palette& palette, double marker_radius_m,
                                   double robot_heading_rad, physics::ArenaShape shape,
                                   const LitArenaParams& params, const std::string& image_path,
                                   const std::string& truth_path);

/// RGB of a black body at `kelvin` (1500 .. 15000 K), the largest channel 1
/// (a fit to the CIE 1931 colours of the Planckian locus, sRGB primaries).
Eigen::Vector3d blackBodyRgb(double kelvin);

}  // namespace quadtrack::loop
