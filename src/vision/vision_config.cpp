#include "quadtrack/vision/vision_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/vision/image_io.hpp"

namespace quadtrack::vision {

namespace {

CameraModel readCamera(const io::YamlNode& root) {
  CameraModel c;
  io::readFields(root, &c);
  try {
    validate(c);
    c.H_image_floor = normalizedHomography(c.H_image_floor, c.width_px, c.height_px);
  } catch (const ParamError& e) {
    io::rethrowWithLine(root, e);
  }
  return c;
}

Role readRole(const io::YamlNode& node) {
  const std::string name = node.asString();
  for (Role r : {Role::kObstacle, Role::kGoal, Role::kRobot, Role::kHeading}) {
    if (name == roleName(r)) return r;
  }
  node.fail("one of 'obstacle', 'goal', 'robot', 'heading'");
}

void readRange(const io::YamlNode& node, double (&range)[2]) {
  const Eigen::Vector2d v = node.asVector<2>();
  range[0] = v(0);
  range[1] = v(1);
}

RobotMarker readRobotMarker(const io::YamlNode& node) {
  RobotMarker m;
  const std::string kind = node.child("type").asString();
  if (kind == markerKindName(MarkerKind::kDiscs)) {
    node.requireMap({"type", "heading_offset_m"});
    if (const auto offset = node.optionalChild("heading_offset_m")) {
      m.heading_offset_m = offset->asDouble();
    }
  } else if (kind == markerKindName(MarkerKind::kAruco)) {
    m.kind = MarkerKind::kAruco;
    node.requireMap({"type", "dictionary", "id", "side_m"});
    m.aruco_dictionary = node.child("dictionary").asString();
    const long id = node.child("id").asInteger();
    if (id < 0 || id > 100000) node.child("id").fail("a marker id >= 0");
    m.aruco_id = static_cast<int>(id);
    m.aruco_side_m = node.child("side_m").asDouble();
  } else {
    node.child("type").fail("'discs' or 'aruco'");
  }
  return m;
}

Palette readPalette(const io::YamlNode& root) {
  root.requireMap({"palette", "detection", "robot_marker"});
  Palette p;
  const io::YamlNode list = root.child("palette");
  list.requireSequence();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const io::YamlNode item = list.at(i);
    item.requireMap({"name", "role", "hue", "saturation", "value", "shape"});
    ColorClass c;
    c.name = item.child("name").asString();
    c.role = readRole(item.child("role"));
    readRange(item.child("hue"), c.hue_deg);
    readRange(item.child("saturation"), c.saturation);
    readRange(item.child("value"), c.value);
    if (const auto shape = item.optionalChild("shape")) {
      const std::string text = shape->asString();
      if (text == objectShapeName(ObjectShape::kBall)) c.shape = ObjectShape::kBall;
      else if (text != objectShapeName(ObjectShape::kDisc)) shape->fail("'disc' or 'ball'");
    }
    p.classes.push_back(c);
  }
  if (const auto detection = root.optionalChild("detection")) {
    detection->requireMap({"min_area_px"});
    const io::YamlNode area = detection->child("min_area_px");
    const long a = area.asInteger();
    if (a < 1 || a > 100000000) area.fail("an integer in [1, 1e8]");
    p.min_area_px = static_cast<int>(a);
  }
  if (const auto marker = root.optionalChild("robot_marker")) {
    p.robot_marker = readRobotMarker(*marker);
  }
  try {
    validate(p);
  } catch (const ParamError& e) {
    io::rethrowWithLine(root, e);
  }
  return p;
}

}  // namespace

CameraModel parseCamera(const std::string& yaml_text, const std::string& source) {
  return readCamera(io::YamlNode::parse(yaml_text, source));
}

CameraModel loadCamera(const std::string& path) { return readCamera(io::YamlNode::loadFile(path)); }

std::string cameraYaml(const CameraModel& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  io::writeFields(out, c);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Palette parsePalette(const std::string& yaml_text, const std::string& source) {
  return readPalette(io::YamlNode::parse(yaml_text, source));
}

Palette loadPalette(const std::string& path) { return readPalette(io::YamlNode::loadFile(path)); }

std::vector<PointCorrespondence> loadPointsCsv(const std::string& path) {
  const io::NumericCsv csv = io::readNumericCsv(path, {"u", "v", "x", "y"});
  std::vector<PointCorrespondence> points;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const std::vector<double>& row = csv.rows[i];
    for (int c = 0; c < 2; ++c) {
      if (std::abs(row[static_cast<std::size_t>(c)]) > kMaxPixelCoordinate_px)
        throw io::InputError(path, csv.columns[static_cast<std::size_t>(c)],
                             "a pixel coordinate within +-1000000 px",
                             formatNumber(row[static_cast<std::size_t>(c)]), csv.lines[i]);
      if (std::abs(row[static_cast<std::size_t>(c + 2)]) > kMaxCoordinate_m)
        throw io::InputError(path, csv.columns[static_cast<std::size_t>(c + 2)],
                             "a floor coordinate within +-10000 m",
                             formatNumber(row[static_cast<std::size_t>(c + 2)]), csv.lines[i]);
    }
    points.push_back({Eigen::Vector2d(row[0], row[1]), Eigen::Vector2d(row[2], row[3])});
  }
  return points;
}

}  // namespace quadtrack::vision
