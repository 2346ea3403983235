#include "quadtrack/vision/palette.hpp"

#include <doctest/doctest.h>

#include <string>

#include "quadtrack/io/input_error.hpp"

#include "quadtrack/vision/vision_config.hpp"

using namespace quadtrack::vision;

namespace {

void bad(const std::string& yaml, const char* message) {
  CHECK_THROWS_WITH_AS(parsePalette(yaml, "P.yaml"), doctest::Contains(message),
                       quadtrack::io::InputError);
}

const char* kBuiltinPalette = R"(palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
  - {name: yellow, role: heading, hue: [45, 68], saturation: [120, 255], value: [120, 255]}
detection: {min_area_px: 150}
robot_marker: {type: discs, heading_offset_m: 0.3}
)";

}  // namespace

TEST_CASE("the palette of docs/formats.md, and examples/config/palette.yaml, are the built-in default") {
  const Palette example =
      loadPalette(std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/palette.yaml");
  CHECK(example.classes.size() == 4);
  CHECK(example.robot_marker.kind == MarkerKind::kDiscs);
  CHECK(example.robot_marker.heading_offset_m == 0.3);
  CHECK(example.classes[0].hue_deg[0] == 344.0);
  const Palette file = parsePalette(kBuiltinPalette, "P.yaml");
  const Palette builtin = defaultPalette();
  REQUIRE(file.classes.size() == builtin.classes.size());
  for (std::size_t i = 0; i < file.classes.size(); ++i) {
    CHECK(file.classes[i].name == builtin.classes[i].name);
    CHECK(file.classes[i].role == builtin.classes[i].role);
    for (int k = 0; k < 2; ++k) {
      CHECK(file.classes[i].hue_deg[k] == builtin.classes[i].hue_deg[k]);
      CHECK(file.classes[i].saturation[k] == builtin.classes[i].saturation[k]);
      CHECK(file.classes[i].value[k] == builtin.classes[i].value[k]);
    }
  }
  CHECK(file.min_area_px == builtin.min_area_px);
  CHECK(file.robot_marker.heading_offset_m == builtin.robot_marker.heading_offset_m);
}

TEST_CASE("robot marker: discs or an ArUco marker, and its bad input named") {
  const std::string classes = R"(palette:
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
)";
  const Palette aruco = parsePalette(
      classes + "robot_marker: {type: aruco, dictionary: DICT_5X5_100, id: 7, side_m: 0.25}\n",
      "P.yaml");
  CHECK(aruco.robot_marker.kind == MarkerKind::kAruco);
  CHECK(aruco.robot_marker.aruco_dictionary == ArucoDictionary::k5X5_100);
  CHECK(aruco.robot_marker.aruco_id == 7);
  CHECK(aruco.robot_marker.aruco_side_m == 0.25);
  bad(classes + "robot_marker: {type: aruco, dictionary: DICT_9X9_50, id: 0, side_m: 0.2}\n",
      "P.yaml:3: key 'robot_marker.dictionary': expected one of OpenCV's ArUco dictionaries: "
      "DICT_4X4_50, DICT_4X4_100");
  bad(classes + "robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 50, side_m: 0.2}\n",
      "key 'robot_marker.id': expected a marker id of DICT_4X4_50 in [0, 49], found 50");
  bad(classes + "robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 0, side_m: 0}\n",
      "key 'robot_marker.side_m'");
  bad(classes + "robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 0, side_m: -0.1}\n",
      "key 'robot_marker.side_m'");
  bad(classes + "robot_marker: {type: aruco, dictionary: DICT_4X4_50, side_m: 0.2}\n", "id");
  bad(classes + "robot_marker: {type: discs, heading_offset_m: 0}\n",
      "key 'robot_marker.heading_offset_m'");
  bad(classes + "robot_marker: {type: discs, side_m: 0.2}\n", "side_m");
  bad(classes + "robot_marker: {type: discs, offset_tolerance: 1}\n",
      "key 'robot_marker.offset_tolerance': expected a fraction in (0, 1), found '1'");
  CHECK(parsePalette(classes + "robot_marker: {type: discs, offset_tolerance: 0.1}\n", "P.yaml")
            .robot_marker.offset_tolerance == 0.1);
  bad(classes + "robot_marker: {type: square}\n", "'discs' or 'aruco'");
  // A heading disc needs a robot disc to be ahead of.
  bad(R"(palette:
  - {name: yellow, role: heading, hue: [45, 68], saturation: [120, 255], value: [120, 255]}
)",
      "key 'palette': expected a class of role 'robot' beside the 'heading' class");
}

TEST_CASE("a hue range wraps through 0 when its first value is larger") {
  const ColorClass red = defaultPalette().classes[0];
  CHECK(red.hueContains(350.0));
  CHECK(red.hueContains(0.0));
  CHECK(red.hueContains(8.0));
  CHECK_FALSE(red.hueContains(20.0));
  CHECK_FALSE(red.hueContains(300.0));
  CHECK(red.hueCenter() == doctest::Approx(356.0));
  const ColorClass green = defaultPalette().classes[1];
  CHECK(green.hueContains(120.0));
  CHECK_FALSE(green.hueContains(90.0));
  CHECK(green.hueCenter() == doctest::Approx(135.0));
}

TEST_CASE("the detection section is optional, its minimum area defaults to 150 px") {
  const Palette p = parsePalette(
      "palette:\n  - {name: lime, role: goal, hue: [60, 100], "
      "saturation: [100, 255], value: [80, 255]}\n",
      "P.yaml");
  CHECK(p.min_area_px == 150);
  CHECK(p.classes.size() == 1);
}

TEST_CASE("bad palettes name the file, the line and the key") {
  const std::string head = "palette:\n";
  const std::string ok_green =
      "  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}\n";
  const auto item = [&](const std::string& body) { return head + "  - {" + body + "}\n"; };
  CHECK_NOTHROW(parsePalette(head + ok_green, "P.yaml"));
  bad(item("name: g, role: goal, hue: [100, 100], saturation: [120, 255], value: [80, 255]"),
      "P.yaml:2: key 'palette[0].hue': expected a hue range of non-zero width");
  bad(item("name: g, role: goal, hue: [100, 170], saturation: [200, 120], value: [80, 255]"),
      "key 'palette[0].saturation': expected [min, max] with min < max, found the inverted range "
      "[200, 120]");
  bad(item("name: g, role: goal, hue: [100, 170], saturation: [120, 255], value: [90, 90]"),
      "found the empty range [90, 90]");
  bad(item("name: g, role: wall, hue: [100, 170], saturation: [120, 255], value: [80, 255]"),
      "key 'palette[0].role': expected one of 'obstacle', 'goal', 'robot'");
  bad(item("name: g, role: goal, hue: [100, 400], saturation: [120, 255], value: [80, 255]"),
      "within [0, 360]");
  bad(item("name: g, role: goal, hue: [100, 170], saturation: [120, 256], value: [80, 255]"),
      "within [0, 255]");
  bad(item("name: g, role: goal, hue: [100, 170], value: [80, 255]"),
      "key 'palette[0].saturation'");
  bad(head + ok_green + ok_green, "key 'palette[1].name'");
  bad(head + ok_green +
          "  - {name: teal, role: goal, hue: [160, 190], saturation: [100, 255], value: [80, "
          "255]}\n",
      "P.yaml:3: key 'palette[1].hue': expected colours that no other class claims");
  bad("palette: []\n", "key 'palette'");
  bad(head + ok_green + "detection: {min_area_px: 0}\n", "key 'detection.min_area_px'");
  bad(head + ok_green + "detection: {min_area: 10}\n", "unknown key 'min_area'");
}

TEST_CASE("classes that share a hue but not their saturation or value ranges are allowed") {
  // Brown is dark orange: same hue, told apart by value.
  const std::string yaml =
      "palette:\n"
      "  - {name: orange, role: obstacle, hue: [15, 40], saturation: [150, 255], value: [160, "
      "255]}\n"
      "  - {name: brown, role: obstacle, hue: [15, 40], saturation: [150, 255], value: [60, "
      "150]}\n";
  CHECK_NOTHROW(parsePalette(yaml, "P.yaml"));
}

TEST_CASE("a palette written by paletteYaml reads back to the same palette") {
  Palette p = defaultPalette();
  CHECK(quadtrack::fields::equal(parsePalette(paletteYaml(p), "P.yaml"), p));
  // The built-in writes as the format's minimal file: no detection or marker
  // section while they hold their defaults.
  CHECK(paletteYaml(p).find("detection") == std::string::npos);
  CHECK(paletteYaml(p).find("robot_marker") == std::string::npos);
  p.min_area_px = 90;
  p.classes[0].shape = ObjectShape::kBall;
  p.classes[1].hue_deg = {100.25, 170.125};
  p.robot_marker.kind = MarkerKind::kAruco;
  p.robot_marker.aruco_dictionary = ArucoDictionary::kApriltag36h11;
  p.robot_marker.aruco_id = 29;
  p.robot_marker.aruco_side_m = 0.1 + 1e-12;
  const std::string text = paletteYaml(p);
  CHECK(text.find("detection: {min_area_px: 90}") != std::string::npos);
  CHECK(text.find("type: aruco, dictionary: DICT_APRILTAG_36h11, id: 29") != std::string::npos);
  const Palette back = parsePalette(text, "P.yaml");
  CHECK(quadtrack::fields::equal(back, p));
  CHECK(back.robot_marker.aruco_side_m == p.robot_marker.aruco_side_m);
  CHECK_FALSE(quadtrack::fields::equal(back, defaultPalette()));
}

TEST_CASE("the robot marker's keys are its type's") {
  const std::string classes = R"(palette:
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
)";
  bad(classes + "robot_marker: {type: discs, heading_offset_m: 0.3, id: 2}\n",
      "P.yaml:3: key 'robot_marker.id': expected one of the keys {type, heading_offset_m, "
      "offset_tolerance}, found unknown key 'id'");
  bad(classes + "robot_marker: {heading_offset_m: 0.3}\n",
      "key 'robot_marker.type': expected a value (the key is required)");
  bad(classes + "robot_marker: [discs]\n", "key 'robot_marker': expected a mapping containing 'type'");
  bad(classes + "robot_marker: {type: square}\n",
      "key 'robot_marker.type': expected 'discs' or 'aruco', found 'square'");
  // A detection's role `unknown` is not a palette's.
  bad("palette:\n  - {name: g, role: unknown, hue: [100, 170], saturation: [120, 255], value: [80, 255]}\n",
      "key 'palette[0].role': expected one of 'obstacle', 'goal', 'robot', 'heading', found 'unknown'");
  bad("palette:\n  - {name: g, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255], "
      "shape: cube}\n",
      "key 'palette[0].shape': expected 'disc' or 'ball', found 'cube'");
  bad("palette:\n  - {name: '', role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}\n",
      "key 'palette[0].name': expected a non-empty name, found ''");
  // In C++ too: validate() holds a palette built in code to its description.
  Palette p = defaultPalette();
  p.classes[0].role = Role::kUnknown;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'palette[0].role'"), quadtrack::ParamError);
  p = defaultPalette();
  p.classes[2].saturation = {120, 300};
  CHECK_THROWS_WITH_AS(validate(p),
                       "key 'palette[2].saturation': expected [min, max] within [0, 255], found [120, 300]",
                       quadtrack::ParamError);
}

TEST_CASE("keyword arguments read over the built-in palette") {
  const Palette p = parsePaletteOver(defaultPalette(), "{detection: {min_area_px: 90}}", "kw");
  CHECK(p.min_area_px == 90);
  CHECK(p.classes.size() == 4);
  const Palette aruco = parsePaletteOver(
      defaultPalette(), "{robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 3, side_m: 0.2}}", "kw");
  CHECK(aruco.robot_marker.kind == MarkerKind::kAruco);
  // A marker's keys without its type keep the base's type.
  const Palette offset = parsePaletteOver(defaultPalette(), "{robot_marker: {heading_offset_m: 0.4}}", "kw");
  CHECK(offset.robot_marker.heading_offset_m == 0.4);
}
