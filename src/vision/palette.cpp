#include "quadtrack/vision/palette.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/aruco/dictionary.hpp>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::vision {

namespace {

std::string rangeText(const double (&r)[2]) {
  return "[" + formatNumber(r[0]) + ", " + formatNumber(r[1]) + "]";
}

// The hue range as one or two non-wrapping intervals.
std::vector<std::pair<double, double>> hueIntervals(const ColorClass& c) {
  if (c.hue_deg[0] <= c.hue_deg[1]) return {{c.hue_deg[0], c.hue_deg[1]}};
  return {{c.hue_deg[0], 360.0}, {0.0, c.hue_deg[1]}};
}

// Marker count of predefined dictionary `index` (cv::aruco::Dictionary::bytesList rows).
int arucoDictionarySize(int index) {
  return cv::aruco::getPredefinedDictionary(index)->bytesList.rows;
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

}  // namespace

const char* roleName(Role role) {
  switch (role) {
    case Role::kObstacle:
      return "obstacle";
    case Role::kGoal:
      return "goal";
    case Role::kRobot:
      return "robot";
    case Role::kHeading:
      return "heading";
    case Role::kUnknown:
      return "unknown";
  }
  return "?";
}

const char* objectShapeName(ObjectShape shape) {
  return shape == ObjectShape::kBall ? "ball" : "disc";
}

const char* markerKindName(MarkerKind kind) {
  return kind == MarkerKind::kAruco ? "aruco" : "discs";
}

const std::vector<std::string>& arucoDictionaryNames() {
  // cv::aruco::PREDEFINED_DICTIONARY_NAME, OpenCV 4.6, in its order.
  static const std::vector<std::string> names = {
      "DICT_4X4_50",         "DICT_4X4_100",       "DICT_4X4_250",        "DICT_4X4_1000",
      "DICT_5X5_50",         "DICT_5X5_100",       "DICT_5X5_250",        "DICT_5X5_1000",
      "DICT_6X6_50",         "DICT_6X6_100",       "DICT_6X6_250",        "DICT_6X6_1000",
      "DICT_7X7_50",         "DICT_7X7_100",       "DICT_7X7_250",        "DICT_7X7_1000",
      "DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_16h5", "DICT_APRILTAG_25h9",  "DICT_APRILTAG_36h10",
      "DICT_APRILTAG_36h11"};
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
  if (palette.classes.empty()) {
    throw ParamError("palette", "a list of at least one colour class", "an empty list");
  }
  if (palette.classes.size() > kMaxColorClasses) {
    throw ParamError("palette", "at most " + std::to_string(kMaxColorClasses) + " colour classes",
                     std::to_string(palette.classes.size()));
  }
  for (std::size_t i = 0; i < palette.classes.size(); ++i) {
    const ColorClass& c = palette.classes[i];
    const std::string key = "palette[" + std::to_string(i) + "]";
    if (c.name.empty()) throw ParamError(key + ".name", "a non-empty name", "''");
    for (std::size_t j = 0; j < i; ++j) {
      if (palette.classes[j].name == c.name) {
        throw ParamError(key + ".name", "a name not used by another class",
                         "'" + c.name + "', also palette[" + std::to_string(j) + "]");
      }
    }
    for (double h : c.hue_deg) {
      if (!std::isfinite(h) || h < 0.0 || h > 360.0) {
        throw ParamError(key + ".hue", "[first, last] in degrees within [0, 360]",
                         rangeText(c.hue_deg));
      }
    }
    if (c.hue_deg[0] == c.hue_deg[1]) {
      throw ParamError(key + ".hue",
                       "a hue range of non-zero width (a range wraps through 0 when the first "
                       "is larger)",
                       "the empty range " + rangeText(c.hue_deg));
    }
    const struct {
      const char* name;
      const double (&range)[2];
    } channels[] = {{"saturation", c.saturation}, {"value", c.value}};
    for (const auto& ch : channels) {
      for (double v : ch.range) {
        if (!std::isfinite(v) || v < 0.0 || v > 255.0) {
          throw ParamError(key + "." + ch.name, "[min, max] within [0, 255]", rangeText(ch.range));
        }
      }
      if (!(ch.range[0] < ch.range[1])) {
        throw ParamError(
            key + "." + ch.name, "[min, max] with min < max",
            std::string(ch.range[0] == ch.range[1] ? "the empty range " : "the inverted range ") +
                rangeText(ch.range));
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      const ColorClass& o = palette.classes[j];
      if (hueOverlaps(c, o) &&
          overlaps(c.saturation[0], c.saturation[1], o.saturation[0], o.saturation[1]) &&
          overlaps(c.value[0], c.value[1], o.value[0], o.value[1])) {
        throw ParamError(key + ".hue",
                         "colours that no other class claims (hue, saturation and value ranges "
                         "overlap palette[" +
                             std::to_string(j) + "] '" + o.name + "')",
                         rangeText(c.hue_deg));
      }
    }
  }
  const auto has = [&](Role role) {
    return std::any_of(palette.classes.begin(), palette.classes.end(),
                       [&](const ColorClass& c) { return c.role == role; });
  };
  if (has(Role::kHeading) && !has(Role::kRobot)) {
    throw ParamError("palette",
                     "a class of role 'robot' beside the 'heading' class (the heading disc marks "
                     "the robot's front)",
                     "a heading class and no robot class");
  }
  const RobotMarker& m = palette.robot_marker;
  if (m.kind == MarkerKind::kDiscs) {
    requirePositive("robot_marker.heading_offset_m", m.heading_offset_m);
  } else {
    const std::vector<std::string>& names = arucoDictionaryNames();
    const auto it = std::find(names.begin(), names.end(), m.aruco_dictionary);
    if (it == names.end()) {
      std::string list;
      for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
      throw ParamError("robot_marker.dictionary", "one of OpenCV's ArUco dictionaries: " + list,
                       "'" + m.aruco_dictionary + "'");
    }
    const int size = arucoDictionarySize(static_cast<int>(it - names.begin()));
    if (m.aruco_id < 0 || m.aruco_id >= size) {
      throw ParamError("robot_marker.id",
                       "a marker id of " + m.aruco_dictionary + " in [0, " +
                           std::to_string(size - 1) + "]",
                       std::to_string(m.aruco_id));
    }
    requirePositive("robot_marker.side_m", m.aruco_side_m);
  }
  if (palette.min_area_px < 1) {
    throw ParamError("detection.min_area_px", "an integer >= 1",
                     std::to_string(palette.min_area_px));
  }
}

}  // namespace quadtrack::vision
