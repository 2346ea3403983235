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

const char* kIssuePalette = R"(palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
  - {name: blue, role: robot, hue: [190, 250], saturation: [120, 255], value: [80, 255]}
  - {name: yellow, role: heading, hue: [45, 68], saturation: [120, 255], value: [120, 255]}
detection: {min_area_px: 150}
robot_marker: {type: discs, heading_offset_m: 0.3}
)";

}  // namespace

TEST_CASE("the issue's palette file, and examples/config/palette.yaml, are the built-in default") {
  const Palette example =
      loadPalette(std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/palette.yaml");
  CHECK(example.classes.size() == 4);
  CHECK(example.robot_marker.kind == MarkerKind::kDiscs);
  CHECK(example.robot_marker.heading_offset_m == 0.3);
  CHECK(example.classes[0].hue_deg[0] == 344.0);
  const Palette file = parsePalette(kIssuePalette, "P.yaml");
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
  CHECK(aruco.robot_marker.aruco_dictionary == "DICT_5X5_100");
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

TEST_CASE("the detection section is optional; its minimum area defaults to 150 px") {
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
