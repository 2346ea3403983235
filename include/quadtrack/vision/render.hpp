#pragma once
// A synthetic ceiling camera (issue 3): the floor and coloured discs seen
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
#include <opencv2/core/mat.hpp>
#include <vector>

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

/// The largest lens blur rendered (its cost grows with sigma).
constexpr double kMaxBlur_px = 20.0;

struct RenderParams {
  double noise_sigma = 0.0;  // Gaussian pixel noise, grey levels (per channel)
  std::uint64_t seed = 0;    // of the noise
  double blur_px = 0.7;      // Gaussian lens blur, sigma in pixels (0: none)
  // Uneven light: the gain falls from 1 at the image centre to 1 - lighting at
  // the darkest corner (vignetting and a side-to-side gradient); at 0.3 and above
  // discs also get full shading and a specular highlight, scaled down below.
  double lighting = 0.3;
  Bgr floor_color{176, 182, 186};  // a light grey floor, BGR
};

/// Throws ParamError ("--noise", "--blur", "--lighting") for negative or
/// non-finite values, a blur above kMaxBlur_px and a lighting outside [0, 0.9].
void validate(const RenderParams& params);

/// The BGR colour rendered for a class: the middle of its hue range, and
/// saturation and value near the top of theirs (so that light and shading keep
/// them inside).
Bgr classColor(const ColorClass& color_class);

/// The scenario's obstacles in the first obstacle class's colour (a radius-0
/// point obstacle as a disc of marker_radius_m: a camera cannot see a point),
/// then the goal and the robot (at the start) as markers of marker_radius_m in
/// the first goal and robot classes' colours. Throws ParamError ("palette")
/// when the palette lacks one of the three roles.
std::vector<SceneDisc> scenarioDiscs(const Scenario& scenario, const Palette& palette,
                                     double marker_radius_m);

/// An 8-bit BGR image of camera.width_px x camera.height_px; later discs are
/// drawn over earlier ones; pixels that do not see the floor are black. Throws
/// ParamError for an invalid camera, parameters, or disc ("discs[i].radius").
cv::Mat renderScene(const CameraModel& camera, const std::vector<SceneDisc>& discs,
                    const RenderParams& params);

}  // namespace quadtrack::vision
