#include "quadtrack/vision/vision_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/vision/image_io.hpp"

namespace quadtrack::vision {

namespace {

Eigen::Matrix3d readMatrix3(const io::YamlNode& node) {
  node.requireSequence(3);
  Eigen::Matrix3d M;
  for (std::size_t r = 0; r < 3; ++r) {
    M.row(static_cast<Eigen::Index>(r)) = node.at(r).asVector<3>().transpose();
  }
  return M;
}

CameraModel readCamera(const io::YamlNode& root) {
  root.requireMap({"camera"});
  const io::YamlNode cam = root.child("camera");
  cam.requireMap({"image_size", "H_image_floor", "K", "distortion"});
  CameraModel c;
  const io::YamlNode size = cam.child("image_size");
  size.requireSequence(2);
  const long w = size.at(0).asInteger(), h = size.at(1).asInteger();
  if (w < 1 || h < 1 || w > kMaxImagePixels || h > kMaxImagePixels ||
      w * h > kMaxImagePixels)
    size.fail("[width, height] in pixels, each >= 1, at most 25 megapixels in all");
  c.width_px = static_cast<int>(w);
  c.height_px = static_cast<int>(h);
  c.H_image_floor = readMatrix3(cam.child("H_image_floor"));
  const auto K = cam.optionalChild("K");
  const auto distortion = cam.optionalChild("distortion");
  if (K.has_value() != distortion.has_value()) {
    if (K) cam.child("distortion");  // reports the missing key
    cam.child("K");
  }
  if (K) {
    LensDistortion lens;
    lens.K = readMatrix3(*K);
    distortion->requireSequence();
    const std::size_t n = distortion->size();
    if (n != 2 && n != 4 && n != 5)
      distortion->fail("[k1, k2], [k1, k2, p1, p2] or [k1, k2, p1, p2, k3]");
    for (std::size_t i = 0; i < n; ++i) lens.coeffs[i] = distortion->at(i).asDouble();
    c.lens = lens;
  }
  try {
    validate(c);
    c.H_image_floor = normalizedHomography(c.H_image_floor, c.width_px, c.height_px);
  } catch (const ParamError& e) {
    io::rethrowWithLine(root, e);
  }
  return c;
}

YAML::Emitter& emitRow(YAML::Emitter& out, const Eigen::Matrix3d& M, int r) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int c = 0; c < 3; ++c) out << M(r, c);
  return out << YAML::EndSeq;
}

YAML::Emitter& emitMatrix(YAML::Emitter& out, const Eigen::Matrix3d& M) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) emitRow(out, M, r);
  return out << YAML::EndSeq;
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
  out << YAML::BeginMap << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "image_size" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.width_px
      << c.height_px << YAML::EndSeq;
  out << YAML::Key << "H_image_floor" << YAML::Value;
  emitMatrix(out, c.H_image_floor);
  if (c.lens) {
    out << YAML::Key << "K" << YAML::Value;
    emitMatrix(out, c.lens->K);
    out << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double k : c.lens->coeffs) out << k;
    out << YAML::EndSeq;
  }
  out << YAML::EndMap << YAML::EndMap;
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
