#pragma once
// Colour classes of the recognition step (paper II.A: "the goal point and
// obstacles are separated and recognized by a color recognition method").
// Hue in degrees [0, 360], saturation and value 0-255 as in OpenCV's HSV.

#include <string>
#include <vector>

namespace quadtrack::vision {

enum class Role { kObstacle, kGoal, kRobot };

/// "obstacle", "goal", "robot".
const char* roleName(Role role);

struct ColorClass {
  std::string name;
  Role role = Role::kObstacle;
  double hue_deg[2] = {0.0, 0.0};   // [first, last]; wraps through 0 when first > last
  double saturation[2] = {0, 255};  // [min, max], 0-255
  double value[2] = {0, 255};       // [min, max], 0-255

  bool hueContains(double hue_deg) const;
  /// The hue at the middle of the (possibly wrapping) range, degrees in [0, 360).
  double hueCenter() const;
};

constexpr std::size_t kMaxColorClasses = 32;  // one bit each in the detector's tables

struct Palette {
  std::vector<ColorClass> classes;
  int min_area_px = 150;  // blobs smaller than this are rejected (detection.min_area_px)
};

/// Red obstacles, green goal, blue robot; min_area_px 150 (README "Palette YAML").
Palette defaultPalette();

/// Throws ParamError (keys "palette[i].hue", ..., "detection.min_area_px") for an
/// empty palette or one of more than kMaxColorClasses, empty or duplicate names, values outside
/// their ranges, a hue range of zero width, an empty or inverted saturation/value range, two
/// classes that claim the same colours, or a minimum area < 1.
void validate(const Palette& palette);

}  // namespace quadtrack::vision
