#pragma once
// A synthetic ceiling camera (docs/commands/vision.md): the floor and coloured discs seen
// through a CameraModel (perspective from H, the lens term when present),
// under uneven light, with a highlight and shading on each disc, lens blur
// and pixel noise. The test fixture of the recognition step, and the camera
// of a closed-loop simulation.
//
// Edges are anti-aliased exactly to first order: a pixel's coverage of a disc
// comes from the signed distance of its centre to the disc's rim, converted
// to pixels through the local Jacobian of the pixel -> floor map.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::vision {

using Bgr = std::array<std::uint8_t, 3>;

struct SceneDisc {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // [m]
  double radius_m = 0.1;
  Bgr color{0, 0, 255};
};

/// The largest lens blur rendered (its cost grows with sigma: a kernel of 6
/// sigma per pixel, 5000 px took 20 s).
constexpr double kMaxBlur_px = 20.0;
/// The most light a render's uneven light, shading or cast shadow takes away.
constexpr double kMaxLighting = 0.9;

/// An ArUco marker lying on the floor (on a white square one cell wider each
/// side), its image's columns along its +x at heading_rad from W's +x.
struct SceneAruco {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // [m]
  double heading_rad = 0.0;
  double side_m = 0.2;  // of the black square
  std::string dictionary = "DICT_4X4_50";
  int id = 0;
};

/// What the camera sees: discs (later over earlier), then ArUco markers.
struct Scene {
  std::vector<SceneDisc> discs;
  std::vector<SceneAruco> arucos;
};

struct RenderParams {
  double noise_sigma = 0.0;  // Gaussian pixel noise, grey levels (per channel)
  std::uint64_t seed = 0;    // of the noise
  double blur_px = 0.7;      // Gaussian lens blur, sigma in pixels (0: none)
  // Uneven light: the gain falls from 1 at the image centre to 1 - lighting at
  // the darkest corner (vignetting and a side-to-side gradient); at 0.3 and above
  // discs also get full shading and a specular highlight, scaled down below.
  double lighting = 0.3;
  // How much darker a disc's side away from the light is (the value drop at
  // its far rim), in [0, 0.9]; with warm_shading the shade also turns the hue
  // towards red (blue and green fall faster: channel x s^(2, 1.6, 0.4) for B,
  // G, R), as a camera sees a ball under warm light.
  double shading = 0.15;
  bool warm_shading = false;
  // The soft shadow each disc, as a ball on the floor, casts away from the
  // light: the floor's light drops by this much in its core, in [0, 0.9].
  double cast_shadow = 0.0;
  Bgr floor_color{176, 182, 186};  // a light grey floor, BGR

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using R = RenderParams;
    a(field("noise", &R::noise_sigma).nonNegative().flag("--noise")
          .doc("Gaussian pixel noise, sigma in grey levels"));
    a(field("seed", &R::seed).flag("--seed").doc("seed of the noise"));
    a(field("blur", &R::blur_px).unit("px").in(0.0, kMaxBlur_px).noun("a sigma").flag("--blur")
          .doc("lens blur, Gaussian sigma"));
    a(field("lighting", &R::lighting).in(0.0, kMaxLighting).noun("a number").flag("--lighting")
          .doc("uneven light: the darkest corner gets 1 - this of the light"));
    a(field("shading", &R::shading).in(0.0, kMaxLighting).noun("a number").flag("--shading")
          .doc("how much darker each disc's side away from the light is"));
    a(field("warm_shading", &R::warm_shading).flag("--warm-shading")
          .doc("the shade also turns the hue towards red"));
    a(field("cast_shadow", &R::cast_shadow).in(0.0, kMaxLighting).noun("a number")
          .flag("--cast-shadow").doc("darkness of the shadow each disc casts on the floor"));
  }
};

/// The markers a scene draws for the goal and the robot (render's flags).
struct MarkerParams {
  double radius_m = 0.15;          // goal and robot discs [m]; the heading disc has 0.7 of it
  double robot_heading_rad = 0.0;  // the robot's body +x from the floor's +x [rad]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    a(field("marker_radius", &MarkerParams::radius_m).unit("m").positive().flag("--marker-radius")
          .doc("radius of the goal and robot discs (the heading disc has 0.7 of it)"));
    a(field("robot_heading", &MarkerParams::robot_heading_rad).unit("rad")
          .flag("--robot-heading").doc("heading of the robot's marker, its body +x from the floor's +x"));
  }
};

/// Throws ParamError ("noise", "blur", "lighting", "shading", "cast_shadow":
/// the fields' keys, which the CLI turns into its flags) for values outside
/// their ranges.
void validate(const RenderParams& params);

/// The BGR colour rendered for a class: the middle of its hue range, and
/// saturation and value near the top of theirs (so that light and shading keep
/// them inside).
Bgr classColor(const ColorClass& color_class);

/// The robot's marker at body pose (p_W, heading_rad) as the palette's
/// robot_marker says: discs, a robot-class disc of marker_radius_m and, when
/// the palette has a heading class, a heading disc of 0.7 that radius
/// heading_offset_m ahead; or the ArUco marker. Throws ParamError ("palette")
/// without a robot class for discs, ("marker_radius") when the heading disc
/// would touch the robot's (offset < 1.7 radius + 2 cm), and validate(Palette)'s errors.
Scene robotMarkerScene(const Eigen::Vector2d& p_W, double heading_rad, const Palette& palette,
                       double marker_radius_m);

/// The scenario's obstacles in the first obstacle class's colour (a radius-0
/// point obstacle as a disc of marker_radius_m: a camera cannot see a point),
/// then the goal marker of marker_radius_m in the first goal class's colour,
/// then the robot's marker at the start (robotMarkerScene). Throws ParamError
/// ("palette") when the palette lacks a role it needs.
Scene scenarioScene(const Scenario& scenario, const Palette& palette, double marker_radius_m,
                    double robot_heading_rad = 0.0);

/// An 8-bit BGR image of camera.width_px x camera.height_px; later discs are
/// drawn over earlier ones; pixels that do not see the floor are black. Throws
/// ParamError for an invalid camera, parameters, or disc ("discs[i].radius").
cv::Mat renderScene(const CameraModel& camera, const std::vector<SceneDisc>& discs,
                    const RenderParams& params);
/// The same with ArUco markers (ParamError "arucos[i].side", ".dictionary", ".id").
cv::Mat renderScene(const CameraModel& camera, const Scene& scene, const RenderParams& params);

}  // namespace quadtrack::vision
