#pragma once
// Colour recognition of the ceiling-camera image (paper II.A): coloured blobs,
// cut into objects along sharp colour edges (not where shading shifts the hue
// gradually), each classified by the dominant colour of its pixels (or
// "unknown"), split where a narrow neck shows touching objects of one colour,
// and fitted with a circle in pixels and, with a camera, on the floor.
//
// How (docs/commands/vision.md "quadtrack detect"): the coloured foreground
// from chroma and value (one SIMD pass) as runs, joined into filled blobs
// (blobs.hpp), then per blob only: HSV of its coloured pixels, per-pixel classes, regions of one class (or of no class) merged
// across gradual boundaries, holes filled (highlights), sub-pixel edges at
// half the local chroma contrast, and a robust circle through the edges that
// face the floor (edges against the image border or a split line are left out,
// so a partial or split blob still gets its true circle). Floor circles are fitted
// to the edges mapped to the floor, which is exact under perspective.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/vision/blobs.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/vision/robot_pose.hpp"

namespace quadtrack::vision {

struct DetectedObject {
  std::string name;  // the palette class, or "unknown" (Role::kUnknown)
  Role role = Role::kObstacle;
  // The class vote over the object's pixels: each class's share, and
  // "unknown" for pixels no class claims (highlights, shading beyond the
  // ranges, another colour); the object's class is the largest share, which
  // is its confidence.
  double confidence = 1.0;
  std::vector<std::pair<std::string, double>> votes;  // palette order, then "unknown"
  bool partial = false;  // cut by the image border, or lying partly under another object
  bool split = false;    // separated from a touching object of the same colour
  // Its floor-facing edges fit one circle (and, when whole, its area is the
  // circle's). When not, centre and radius are the blob's centroid and the
  // circle about it that holds the whole blob.
  bool circular = true;

  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  double radius_px = 0.0;
  int area_px = 0;          // pixels, holes filled
  double fit_rms_px = 0.0;  // of the edge points about their best circle
  int edge_points = 0;      // edges facing the floor that the circle went through

  // Median colour of the blob's classified pixels.
  double hue_deg = 0.0, saturation = 0.0, value = 0.0;

  struct World {
    Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // [m]
    double radius_m = 0.0;
    double fit_rms_m = 0.0;
  };
  std::optional<World> world;  // with a camera (empty where the blob does not see the floor)
};

struct DetectionResult {
  int width_px = 0, height_px = 0;
  std::vector<DetectedObject> objects;  // palette order, then largest first
  RobotPose robot;                      // from the palette's robot marker (estimateRobotPose)
};

/// Scratch reused between calls (one per thread), so that detecting in a video
/// stream does not allocate a full-size image each frame.
struct SegmentScratch {
  cv::Mat kept, region;  // a blob's labels without thin rims, its regions
};

struct DetectionWorkspace {
  cv::Mat foreground;            // one row of the foreground mask
  std::vector<MaskRun> runs;     // of the foreground, row by row
  std::vector<int> row_start;    // runs of row y: [row_start[y], row_start[y + 1])
  SegmentScratch segments;
};

/// Detects the palette's objects in an 8-bit BGR image. With a camera, the image
/// must have the camera's size (ParamError "camera.image_size" otherwise) and
/// each object gets its floor circle. Throws ParamError for an invalid palette
/// or camera and std::invalid_argument for an image that is not 8-bit BGR.
DetectionResult detectObjects(const cv::Mat& bgr, const Palette& palette,
                              const CameraModel* camera = nullptr,
                              DetectionWorkspace* workspace = nullptr);

}  // namespace quadtrack::vision
