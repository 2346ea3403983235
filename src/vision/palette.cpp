#include "quadtrack/vision/palette.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/aruco/dictionary.hpp>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::vision {

namespace {

std::string rangeText(const std::array<double, 2>& r) { return fields::formatValue(r); }

// The hue range as one or two non-wrapping intervals.
std::vector<std::pair<double, double>> hueIntervals(const ColorClass& c) {
  if (c.hue_deg[0] <= c.hue_deg[1]) return {{c.hue_deg[0], c.hue_deg[1]}};
  return {{c.hue_deg[0], 360.0}, {0.0, c.hue_deg[1]}};
}

// Marker count of a predefined dictionary (cv::aruco::Dictionary::bytesList rows).
int arucoDictionarySize(ArucoDictionary dictionary) {
  return cv::aruco::getPredefinedDictionary(static_cast<int>(dictionary))->bytesList.rows;
}

bool overlaps(double a0, double a1, double b0, double b1) { return a0 <= b1 && b0 <= a1; }

bool hueOverlaps(const ColorClass& a, const ColorClass& b) {
  for (const auto& ia : hueIntervals(a)) {
    for (const auto& ib : hueIntervals(b)) {
      if (overlaps(ia.first, ia.second, ib.first, ib.second)) return true;
    }
  }
  return false;
}

// The checks of one class that its fields cannot make alone: a unique name,
// a hue range of non-zero width, saturation and value ranges in order, and
// colours no earlier class claims.
void validateClass(const Palette& palette, std::size_t i) {
  const ColorClass& c = palette.classes[i];
  const std::string key = std::string(fields::keyOf(&Palette::classes)) + "[" + std::to_string(i) + "]";
  const auto at = [&](auto member) { return fields::join(key, fields::keyOf(member)); };
  for (std::size_t j = 0; j < i; ++j) {
    if (palette.classes[j].name == c.name) {
      throw ParamError(at(&ColorClass::name), "a name not used by another class",
                       "'" + c.name + "', also palette[" + std::to_string(j) + "]");
    }
  }
  if (c.hue_deg[0] == c.hue_deg[1]) {
    throw ParamError(at(&ColorClass::hue_deg),
                     "a hue range of non-zero width (a range wraps through 0 when the first "
                     "is larger)",
                     "the empty range " + rangeText(c.hue_deg));
  }
  for (const auto member : {&ColorClass::saturation, &ColorClass::value}) {
    const std::array<double, 2>& range = c.*member;
    if (!(range[0] < range[1])) {
      throw ParamError(at(member), "[min, max] with min < max",
                       std::string(range[0] == range[1] ? "the empty range " : "the inverted range ") +
                           rangeText(range));
    }
  }
  for (std::size_t j = 0; j < i; ++j) {
    const ColorClass& o = palette.classes[j];
    if (hueOverlaps(c, o) &&
        overlaps(c.saturation[0], c.saturation[1], o.saturation[0], o.saturation[1]) &&
        overlaps(c.value[0], c.value[1], o.value[0], o.value[1])) {
      throw ParamError(at(&ColorClass::hue_deg),
                       "colours that no other class claims (hue, saturation and value ranges "
                       "overlap palette[" +
                           std::to_string(j) + "] '" + o.name + "')",
                       rangeText(c.hue_deg));
    }
  }
}

}  // namespace

const char* roleName(Role role) { return fields::nameOf(role); }

const char* objectShapeName(ObjectShape shape) { return fields::nameOf(shape); }

const char* markerKindName(MarkerKind kind) { return fields::nameOf(kind); }

const std::vector<std::string>& arucoDictionaryNames() {
  static const std::vector<std::string> names = fields::namesOf<ArucoDictionary>();
  return names;
}

bool ColorClass::hueContains(double hue) const {
  if (hue_deg[0] <= hue_deg[1]) return hue >= hue_deg[0] && hue <= hue_deg[1];
  return hue >= hue_deg[0] || hue <= hue_deg[1];
}

double ColorClass::hueCenter() const {
  const double width =
      hue_deg[0] <= hue_deg[1] ? hue_deg[1] - hue_deg[0] : 360.0 - hue_deg[0] + hue_deg[1];
  return std::fmod(hue_deg[0] + 0.5 * width, 360.0);
}

Palette defaultPalette() {
  Palette p;
  ColorClass red{"red", Role::kObstacle, {344, 8}, {150, 255}, {120, 255}};
  ColorClass green{"green", Role::kGoal, {100, 170}, {120, 255}, {80, 255}};
  ColorClass blue{"blue", Role::kRobot, {190, 250}, {120, 255}, {80, 255}};
  ColorClass yellow{"yellow", Role::kHeading, {45, 68}, {120, 255}, {120, 255}};
  p.classes = {red, green, blue, yellow};
  p.min_area_px = 150;
  return p;
}

void validate(const Palette& palette) {
  fields::validate(palette, "");
  for (std::size_t i = 0; i < palette.classes.size(); ++i) validateClass(palette, i);
  const auto has = [&](Role role) {
    return std::any_of(palette.classes.begin(), palette.classes.end(),
                       [&](const ColorClass& c) { return c.role == role; });
  };
  if (has(Role::kHeading) && !has(Role::kRobot)) {
    throw ParamError(fields::keyOf(&Palette::classes),
                     "a class of role 'robot' beside the 'heading' class (the heading disc marks "
                     "the robot's front)",
                     "a heading class and no robot class");
  }
  const RobotMarker& m = palette.robot_marker;
  if (m.kind == MarkerKind::kAruco) {
    const int size = arucoDictionarySize(m.aruco_dictionary);
    if (m.aruco_id >= size) {
      throw ParamError(fields::join(fields::keyOf(&Palette::robot_marker), fields::keyOf(&RobotMarker::aruco_id)),
                       std::string("a marker id of ") + fields::nameOf(m.aruco_dictionary) + " in [0, " +
                           std::to_string(size - 1) + "]",
                       std::to_string(m.aruco_id));
    }
  }
}

}  // namespace quadtrack::vision
