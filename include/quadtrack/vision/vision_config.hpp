#pragma once
// Camera and palette YAML files (README "quadtrack detect", "Camera YAML"):
// strict like every quadtrack file: unknown or missing keys, wrong counts,
// NaN/inf and out-of-domain values are io::InputErrors naming file, line and key.

#include <string>

#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/homography.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::vision {

/// camera: {image_size: [w, h], H_image_floor: 3x3, K: 3x3, distortion: [k1, k2(, p1, p2(, k3))]}
/// with K and distortion optional but only together. H is normalised
/// (normalizedHomography) on reading.
CameraModel loadCamera(const std::string& path);
CameraModel parseCamera(const std::string& yaml_text, const std::string& source);
/// A file that loadCamera reads back to the same values (17 significant digits).
std::string cameraYaml(const CameraModel& camera);

/// palette: [{name, role, hue, saturation, value, shape}, ...], detection: {min_area_px}
/// and robot_marker (both optional): read by Palette's description, then validate().
Palette loadPalette(const std::string& path);
Palette parsePalette(const std::string& yaml_text, const std::string& source);
/// Keyword arguments (docs/python.md): the text's keys over `base` (the
/// built-in palette), a key it leaves out keeping base's value.
Palette parsePaletteOver(const Palette& base, const std::string& yaml_text, const std::string& source);
/// A file that loadPalette reads back to the same values (17 significant digits).
std::string paletteYaml(const Palette& palette);

/// Correspondences (`calibrate camera --points`): a CSV with header u,v,x,y,
/// pixels within +-kMaxPixelCoordinate_px and floor metres within
/// +-kMaxCoordinate_m. Throws io::InputError naming file, line and column.
std::vector<PointCorrespondence> loadPointsCsv(const std::string& path);

}  // namespace quadtrack::vision
