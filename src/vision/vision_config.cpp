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
  io::withLines(root, [&] {
    validate(c);
    c.H_image_floor = normalizedHomography(c.H_image_floor, c.width_px, c.height_px);
  });
  return c;
}

Palette readPalette(const io::YamlNode& root, Palette p = {}, io::Missing missing = io::Missing::kError) {
  io::readFields(root, &p, nullptr, missing);
  io::withLines(root, [&] { validate(p); });
  return p;
}

}  // namespace

CameraModel parseCamera(const std::string& yaml_text, const std::string& source) {
  return readCamera(io::YamlNode::parse(yaml_text, source));
}

CameraModel loadCamera(const std::string& path) { return readCamera(io::YamlNode::loadFile(path)); }

std::string cameraYaml(const CameraModel& c) { return io::fieldsYaml(c); }

std::string paletteYaml(const Palette& palette) { return io::fieldsYaml(palette); }

Palette parsePalette(const std::string& yaml_text, const std::string& source) {
  return readPalette(io::YamlNode::parse(yaml_text, source));
}

Palette parsePaletteOver(const Palette& base, const std::string& yaml_text, const std::string& source) {
  return readPalette(io::YamlNode::parse(yaml_text, source), base, io::Missing::kKeep);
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
