#pragma once
// Colour classes of the recognition step (paper II.A: "the goal point and
// obstacles are separated and recognized by a color recognition method").
// Hue in degrees [0, 360], saturation and value 0-255 as in OpenCV's HSV.

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "quadtrack/common/fields.hpp"

namespace quadtrack::vision {

// kHeading: the second disc of the two-disc robot marker, ahead of the
// robot's disc along the body's +x axis (its front).
// kUnknown is for detected objects only: a coloured object that no palette
// class dominates (a palette file cannot give it).
enum class Role { kObstacle, kGoal, kRobot, kHeading, kUnknown };
inline constexpr std::array<fields::EnumName<Role>, 5> kRoleNames{{{Role::kObstacle, "obstacle"},
                                                                    {Role::kGoal, "goal"},
                                                                    {Role::kRobot, "robot"},
                                                                    {Role::kHeading, "heading"},
                                                                    {Role::kUnknown, "unknown"}}};
constexpr const auto& enumNames(Role) { return kRoleNames; }

/// "obstacle", "goal", "robot", "heading", "unknown".
const char* roleName(Role role);

// What the class's objects are: discs lying flat on the floor (and the
// robot's marker), or balls resting on it, whose silhouette the camera sees
// from the side (detect fits the ball to the rays of its edges).
enum class ObjectShape { kDisc, kBall };
inline constexpr std::array<fields::EnumName<ObjectShape>, 2> kObjectShapeNames{
    {{ObjectShape::kDisc, "disc"}, {ObjectShape::kBall, "ball"}}};
constexpr const auto& enumNames(ObjectShape) { return kObjectShapeNames; }

/// "disc", "ball".
const char* objectShapeName(ObjectShape shape);

struct ColorClass {
  std::string name;
  Role role = Role::kObstacle;
  std::array<double, 2> hue_deg = {0.0, 0.0};   // [first, last]; wraps through 0 when first > last
  std::array<double, 2> saturation = {0, 255};  // [min, max], 0-255
  std::array<double, 2> value = {0, 255};       // [min, max], 0-255
  ObjectShape shape = ObjectShape::kDisc;

  bool hueContains(double hue_deg) const;
  /// The hue at the middle of the (possibly wrapping) range, degrees in [0, 360).
  double hueCenter() const;

  /// A class of the palette file (docs/formats.md#palette); validate() checks
  /// what one field cannot alone (unique names, ranges of non-zero width in
  /// order, classes that do not overlap).
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using C = ColorClass;
    a(field("name", &C::name).nonEmpty().expect("a non-empty name").doc("the class's name, unique in the palette"));
    a(field("role", &C::role).except(Role::kUnknown).quoted()
          .doc("what its objects are (heading: the second disc of the robot's marker)"));
    a(field("hue", &C::hue_deg).unit("deg").in(0.0, 360.0).expect("[first, last] in degrees within [0, 360]")
          .doc("[first, last]; wraps through 0 when first > last"));
    a(field("saturation", &C::saturation).in(0.0, 255.0).expect("[min, max] within [0, 255]")
          .doc("[min, max] as in OpenCV's HSV"));
    a(field("value", &C::value).in(0.0, 255.0).expect("[min, max] within [0, 255]")
          .doc("[min, max] as in OpenCV's HSV"));
    a(field("shape", &C::shape).quoted().optional()
          .doc("disc: flat on the floor; ball: resting on it (detect fits the ball to its edges' rays)"));
  }
};

// How the robot shows its pose to the camera (palette YAML "robot_marker").
enum class MarkerKind { kDiscs, kAruco };
inline constexpr std::array<fields::EnumName<MarkerKind>, 2> kMarkerKindNames{
    {{MarkerKind::kDiscs, "discs"}, {MarkerKind::kAruco, "aruco"}}};
constexpr const auto& enumNames(MarkerKind) { return kMarkerKindNames; }

// OpenCV's predefined ArUco dictionaries, each the value of its
// cv::aruco::PREDEFINED_DICTIONARY_NAME (OpenCV 4.6), named as OpenCV names them.
enum class ArucoDictionary {
  k4X4_50, k4X4_100, k4X4_250, k4X4_1000, k5X5_50, k5X5_100, k5X5_250, k5X5_1000,
  k6X6_50, k6X6_100, k6X6_250, k6X6_1000, k7X7_50, k7X7_100, k7X7_250, k7X7_1000,
  kArucoOriginal, kApriltag16h5, kApriltag25h9, kApriltag36h10, kApriltag36h11
};
inline constexpr std::array<fields::EnumName<ArucoDictionary>, 21> kArucoDictionaryNames{{
    {ArucoDictionary::k4X4_50, "DICT_4X4_50"},       {ArucoDictionary::k4X4_100, "DICT_4X4_100"},
    {ArucoDictionary::k4X4_250, "DICT_4X4_250"},     {ArucoDictionary::k4X4_1000, "DICT_4X4_1000"},
    {ArucoDictionary::k5X5_50, "DICT_5X5_50"},       {ArucoDictionary::k5X5_100, "DICT_5X5_100"},
    {ArucoDictionary::k5X5_250, "DICT_5X5_250"},     {ArucoDictionary::k5X5_1000, "DICT_5X5_1000"},
    {ArucoDictionary::k6X6_50, "DICT_6X6_50"},       {ArucoDictionary::k6X6_100, "DICT_6X6_100"},
    {ArucoDictionary::k6X6_250, "DICT_6X6_250"},     {ArucoDictionary::k6X6_1000, "DICT_6X6_1000"},
    {ArucoDictionary::k7X7_50, "DICT_7X7_50"},       {ArucoDictionary::k7X7_100, "DICT_7X7_100"},
    {ArucoDictionary::k7X7_250, "DICT_7X7_250"},     {ArucoDictionary::k7X7_1000, "DICT_7X7_1000"},
    {ArucoDictionary::kArucoOriginal, "DICT_ARUCO_ORIGINAL"},
    {ArucoDictionary::kApriltag16h5, "DICT_APRILTAG_16h5"},
    {ArucoDictionary::kApriltag25h9, "DICT_APRILTAG_25h9"},
    {ArucoDictionary::kApriltag36h10, "DICT_APRILTAG_36h10"},
    {ArucoDictionary::kApriltag36h11, "DICT_APRILTAG_36h11"}}};
constexpr const auto& enumNames(ArucoDictionary) { return kArucoDictionaryNames; }

/// "discs", "aruco".
const char* markerKindName(MarkerKind kind);

struct RobotMarker {
  MarkerKind kind = MarkerKind::kDiscs;
  // discs: the robot-class disc at the body centre, a heading-class disc this
  // far ahead along the body's +x axis (centre to centre) [m].
  double heading_offset_m = 0.3;
  double offset_tolerance = 0.25;  // a heading disc this fraction of heading_offset_m off still counts
  // aruco: a square marker of OpenCV's aruco module lying flat on the robot,
  // centred on the body, its image's columns (left to right) along body +x and
  // its rows (top to bottom) along body -y.
  ArucoDictionary aruco_dictionary = ArucoDictionary::k4X4_50;
  int aruco_id = 0;
  double aruco_side_m = 0.2;  // outer side of the black square [m]

  /// `robot_marker` (docs/commands/vision.md#the-robots-pose): its `type`
  /// says which keys it has; validate() checks the id against the dictionary.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using M = RobotMarker;
    a(fields::variant(
        "type", &M::kind,
        fields::alternative(MarkerKind::kDiscs,
                            "two discs: the robot class's at the body centre, the heading class's ahead of it",
                            field("heading_offset_m", &M::heading_offset_m).unit("m").positive().optional()
                                .doc("the heading disc's centre this far ahead of the robot disc's along body +x"),
                            field("offset_tolerance", &M::offset_tolerance).interval(0.0, 1.0, true, true)
                                .noun("a fraction").optional().doc("how far off heading_offset_m a heading disc may lie")),
        fields::alternative(MarkerKind::kAruco, "a square ArUco marker lying flat on the robot, centred on the body",
                            field("dictionary", &M::aruco_dictionary).noun("OpenCV's ArUco dictionaries")
                                .doc("one of cv::aruco::PREDEFINED_DICTIONARY_NAME"),
                            field("id", &M::aruco_id).in(0, std::numeric_limits<double>::infinity())
                                .noun("a marker id").doc("the marker's id in its dictionary"),
                            field("side_m", &M::aruco_side_m).unit("m").positive()
                                .doc("outer side of the black square")))
          .doc("the kind of marker, which says the other keys"));
  }
};

constexpr std::size_t kMaxColorClasses = 32;  // one bit each in the detector's tables

struct Palette {
  std::vector<ColorClass> classes;
  int min_area_px = 150;  // blobs smaller than this are rejected [px]
  RobotMarker robot_marker;

  /// The palette file (docs/formats.md#palette); validate() checks across
  /// classes and fields.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = Palette;
    static_assert(kMaxColorClasses == 32, "the count's expected text below");
    a(field("palette", &P::classes).in(1, static_cast<double>(kMaxColorClasses))
          .expect("1 to 32 colour classes").doc("the colour classes"));
    a(fields::group<P>("detection", "the detector's settings",
                       field("min_area_px", &P::min_area_px).unit("px").in(1, 1e8)
                           .expect("an integer in [1, 1e8]").optional()
                           .doc("blobs smaller than this are rejected"))
          .optional());
    a(field("robot_marker", &P::robot_marker).optional().doc("how the robot shows its pose to the camera"));
  }
};

/// Red obstacles, green goal, blue robot, yellow heading disc; the two-disc
/// marker 0.3 m apart; min_area_px 150 (docs/commands/vision.md "Palette YAML").
Palette defaultPalette();

/// The names of OpenCV's predefined ArUco dictionaries ("DICT_4X4_50", ...),
/// in the order of cv::aruco::PREDEFINED_DICTIONARY_NAME (kArucoDictionaryNames').
const std::vector<std::string>& arucoDictionaryNames();

/// Throws ParamError keyed by the YAML path ("palette[i].hue", ...,
/// "detection.min_area_px", "robot_marker.side_m") for a field out of its
/// domain (the descriptions above), and for duplicate names, a hue range of
/// zero width, an empty or inverted saturation/value range, two classes that
/// claim the same colours, a heading class without a robot class ("palette"),
/// or an ArUco id beyond its dictionary ("robot_marker.id").
void validate(const Palette& palette);

}  // namespace quadtrack::vision
