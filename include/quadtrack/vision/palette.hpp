#pragma once
// Colour classes of the recognition step (paper II.A: "the goal point and
// obstacles are separated and recognized by a color recognition method").
// Hue in degrees [0, 360], saturation and value 0-255 as in OpenCV's HSV.

#include <string>
#include <vector>

namespace quadtrack::vision {

// kHeading: the second disc of the two-disc robot marker, ahead of the
// robot's disc along the body's +x axis (its front).
// kUnknown is for detected objects only: a coloured object that no palette
// class dominates (a palette file cannot give it).
enum class Role { kObstacle, kGoal, kRobot, kHeading, kUnknown };

/// "obstacle", "goal", "robot", "heading", "unknown".
const char* roleName(Role role);

// What the class's objects are: discs lying flat on the floor (and the
// robot's marker), or balls resting on it, whose silhouette the camera sees
// from the side (detect fits the ball to the rays of its edges).
enum class ObjectShape { kDisc, kBall };

/// "disc", "ball".
const char* objectShapeName(ObjectShape shape);

struct ColorClass {
  std::string name;
  Role role = Role::kObstacle;
  double hue_deg[2] = {0.0, 0.0};   // [first, last]; wraps through 0 when first > last
  double saturation[2] = {0, 255};  // [min, max], 0-255
  double value[2] = {0, 255};       // [min, max], 0-255
  ObjectShape shape = ObjectShape::kDisc;  // palette YAML "shape" (optional)

  bool hueContains(double hue_deg) const;
  /// The hue at the middle of the (possibly wrapping) range, degrees in [0, 360).
  double hueCenter() const;
};

// How the robot shows its pose to the camera (palette YAML "robot_marker").
enum class MarkerKind { kDiscs, kAruco };

/// "discs", "aruco".
const char* markerKindName(MarkerKind kind);

struct RobotMarker {
  MarkerKind kind = MarkerKind::kDiscs;
  // discs: the robot-class disc at the body centre, a heading-class disc this
  // far ahead along the body's +x axis (centre to centre) [m].
  double heading_offset_m = 0.3;
  // aruco: a square marker of OpenCV's aruco module lying flat on the robot,
  // centred on the body, its image's columns (left to right) along body +x and
  // its rows (top to bottom) along body -y.
  std::string aruco_dictionary = "DICT_4X4_50";  // a cv::aruco::PREDEFINED_DICTIONARY_NAME
  int aruco_id = 0;
  double aruco_side_m = 0.2;  // outer side of the black square [m]
};

constexpr std::size_t kMaxColorClasses = 32;  // one bit each in the detector's tables

struct Palette {
  std::vector<ColorClass> classes;
  int min_area_px = 150;  // blobs smaller than this are rejected (detection.min_area_px)
  RobotMarker robot_marker;
};

/// Red obstacles, green goal, blue robot, yellow heading disc; the two-disc
/// marker 0.3 m apart; min_area_px 150 (docs/commands/vision.md "Palette YAML").
Palette defaultPalette();

/// The names of OpenCV's predefined ArUco dictionaries ("DICT_4X4_50", ...),
/// in the order of cv::aruco::PREDEFINED_DICTIONARY_NAME.
const std::vector<std::string>& arucoDictionaryNames();

/// Throws ParamError (keys "palette[i].hue", ..., "detection.min_area_px") for an
/// empty palette or one of more than kMaxColorClasses, empty or duplicate names, values outside
/// their ranges, a hue range of zero width, an empty or inverted saturation/value range, two
/// classes that claim the same colours, or a minimum area < 1; a heading class
/// without a robot class ("palette"); and for the robot marker
/// ("robot_marker.heading_offset_m", ".dictionary" listing the valid names,
/// ".id" beyond the dictionary, ".side_m") values out of their domain.
void validate(const Palette& palette);

}  // namespace quadtrack::vision
