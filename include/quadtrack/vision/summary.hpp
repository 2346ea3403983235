#pragma once
// What the vision commands print in words, built by the library beside their
// JSON (vision_json.hpp), so that a C++ caller gets the CLI's words.

#include <string>

#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/render.hpp"

namespace quadtrack::vision {

/// `detect`: "detect: N objects in IMAGE (WxH)", a line per object, the robot's pose.
std::string detectionReport(const std::string& image, const DetectionResult& result);

/// `calibrate camera`: the fit, OpenCV's on the same points, H and the lens.
std::string calibrationReport(const CameraCalibration& calibration);

/// The chessboard view of an image file; io::InputError naming the file when
/// no chessboard of `board` is found in it.
BoardView readBoardView(const std::string& path, const BoardSpec& board);

/// `render`: a rendered scene written to a file.
struct RenderSummary {
  std::string file;
  int width_px = 0, height_px = 0;
  std::size_t discs = 0, arucos = 0;
  int outside = 0;  // markers centred outside the image

  std::string fullReport() const;  ///< "render: wrote FILE (WxH), N discs ..."
};

/// Renders the scene through the camera and writes the image to `file`.
RenderSummary renderToFile(const std::string& file, const CameraModel& camera, const Scene& scene,
                           const RenderParams& params);

}  // namespace quadtrack::vision
