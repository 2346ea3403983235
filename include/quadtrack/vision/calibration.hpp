#pragma once
// Camera calibration for the floor (docs/commands/vision.md): chessboard corners from OpenCV,
// the floor homography from the Ceres fit (homography.hpp), intrinsics and
// lens distortion across several views from cv::calibrateCamera, and, for
// comparison, cv::findHomography on the same points.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/homography.hpp"

namespace quadtrack::vision {

/// A chessboard by its inner corners (OpenCV's pattern size) and square size.
/// OpenCV's detector needs 3 corners a side; 100 is beyond any printed board.
constexpr int kMinBoardCorners = 3;
constexpr int kMaxBoardCorners = 100;

struct BoardSpec {
  int cols = 9;           // inner corners along a row
  int rows = 6;           // inner corners along a column
  double square_m = 0.0;  // side of a square [m]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using B = BoardSpec;
    // The CLI sets both counts with one flag, COLSxROWS.
    a(field("cols", &B::cols).in(kMinBoardCorners, kMaxBoardCorners).flag("--board")
          .doc("inner corners along a row"));
    a(field("rows", &B::rows).in(kMinBoardCorners, kMaxBoardCorners).flag("--board")
          .doc("inner corners along a column"));
    a(field("square", &B::square_m).unit("m").positive().flag("--square")
          .doc("side of a square of the chessboard"));
  }
};

/// Throws ParamError ("cols", "square") unless cols, rows are in [3, 100] and square > 0.
void validate(const BoardSpec& board);

/// The inner corners in OpenCV's row-major order (cv::findChessboardCorners,
/// refined by cv::cornerSubPix with a window scaled to the squares); empty
/// when the board is not found.
std::optional<std::vector<Eigen::Vector2d>> findChessboard(const cv::Mat& gray,
                                                           const BoardSpec& board);

/// Corner k = i * cols + j lies on the floor at (j * square, i * square).
std::vector<PointCorrespondence> boardCorrespondences(const std::vector<Eigen::Vector2d>& corners,
                                                      const BoardSpec& board);

/// One image of the board on the floor (or, for the extra views of
/// calibrateFromViews, anywhere).
struct BoardView {
  int width_px = 0, height_px = 0;
  std::vector<Eigen::Vector2d> corners;
};

struct CameraCalibration {
  CameraModel camera;  // image size 0 x 0 when it is not known (points without a size)
  std::vector<PointCorrespondence> points;  // of the floor view
  HomographyFitResult fit;
  // cv::findHomography (method 0: DLT + Levenberg-Marquardt on all points)
  // scored on the same points as the fit's RMS (the inliers); NaN if it failed.
  double opencv_rms_px = 0.0, opencv_max_px = 0.0;
  // With several views: cv::calibrateCamera's RMS reprojection error over all.
  std::optional<double> intrinsics_rms_px;
  int views = 1;
};

/// The floor homography from correspondences; `width_px`, `height_px` may be 0
/// (unknown) unless the radial lens fit is asked for.
CameraCalibration calibrateFromPoints(const std::vector<PointCorrespondence>& points, int width_px,
                                      int height_px, const HomographyFitParams& params);

/// One view: the floor homography (with params.fit_radial_distortion, and k1, k2).
/// Several views: K and (k1, k2, p1, p2, k3) by cv::calibrateCamera over all of
/// them, then the floor homography of the first view with that lens held
/// fixed. Throws ParamError (kViewsKey, the argument's name) for no views or
/// views that differ in size.
inline constexpr const char kViewsKey[] = "views";
CameraCalibration calibrateFromViews(const std::vector<BoardView>& views, const BoardSpec& board,
                                     HomographyFitParams params);

}  // namespace quadtrack::vision
