#include "quadtrack/vision/calibration.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::vision {

namespace {

// cornerSubPix's half window: OpenCV's usual 11 px, but well inside a square.
constexpr int kMaxSubPixHalfWindow = 11;
constexpr double kSubPixWindowPerSquare = 0.4;

void compareWithOpenCv(CameraCalibration* c) {
  std::vector<cv::Point2d> floor, pixel;
  for (const PointCorrespondence& p : c->points) {
    floor.emplace_back(p.p_W.x(), p.p_W.y());
    pixel.emplace_back(p.pixel.x(), p.pixel.y());
  }
  const cv::Mat H = cv::findHomography(floor, pixel, 0);
  if (H.empty()) {
    c->opencv_rms_px = c->opencv_max_px = NAN;
    return;
  }
  CameraModel plain;
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) plain.H_image_floor(r, col) = H.at<double>(r, col);
  }
  // findHomography's sign is arbitrary: put the points in front (w > 0).
  const Eigen::Vector3d w = plain.H_image_floor * c->points.front().p_W.homogeneous();
  if (w.z() < 0.0) plain.H_image_floor = -plain.H_image_floor;
  const std::vector<double> e = reprojectionErrors(plain, c->points);
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (std::find(c->fit.outliers.begin(), c->fit.outliers.end(), static_cast<int>(i)) !=
        c->fit.outliers.end())
      continue;
    sum += e[i] * e[i];
    worst = std::max(worst, e[i]);
    ++n;
  }
  c->opencv_rms_px = std::sqrt(sum / n);
  c->opencv_max_px = worst;
}

CameraCalibration fromFit(const std::vector<PointCorrespondence>& points, int width_px,
                          int height_px, const HomographyFitResult& fit) {
  CameraCalibration c;
  c.points = points;
  c.fit = fit;
  c.camera.width_px = width_px;
  c.camera.height_px = height_px;
  c.camera.H_image_floor = width_px > 0 && height_px > 0
                               ? normalizedHomography(fit.H_image_floor, width_px, height_px)
                               : fit.H_image_floor;
  c.camera.lens = fit.lens;
  // The camera file fixes H's sign by the floor at the image centre; a view
  // whose centre looks above the horizon would put the board itself behind
  // the camera under that rule, and the file would see no floor at all.
  int behind = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const bool outlier = std::find(fit.outliers.begin(), fit.outliers.end(),
                                   static_cast<int>(i)) != fit.outliers.end();
    if (!outlier && !((c.camera.H_image_floor * points[i].p_W.homogeneous()).z() > 0.0)) ++behind;
  }
  if (behind > 0) {
    throw ParamError(fields::pathOf(&CameraModel::H_image_floor),
                     "a view whose image centre sees the floor (the camera file's convention)",
                     std::to_string(behind) + " of " + std::to_string(points.size()) +
                         " calibration points on the far side of the horizon from the image "
                         "centre");
  }
  compareWithOpenCv(&c);
  return c;
}

}  // namespace

void validate(const BoardSpec& board) {
  // One message for both counts, as the CLI's one flag gives them.
  const auto in = [](int n) { return n >= kMinBoardCorners && n <= kMaxBoardCorners; };
  if (!in(board.cols) || !in(board.rows)) {
    throw ParamError(fields::keyOf(&BoardSpec::cols),
                     "COLSxROWS inner corners, each in [" + std::to_string(kMinBoardCorners) + ", " +
                         std::to_string(kMaxBoardCorners) + "]",
                     std::to_string(board.cols) + "x" + std::to_string(board.rows));
  }
  fields::validate(board, "");
}

std::optional<std::vector<Eigen::Vector2d>> findChessboard(const cv::Mat& gray,
                                                           const BoardSpec& board) {
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.cols, board.rows);
  bool found = false;
  try {
    found = cv::findChessboardCorners(
        gray, pattern, corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  } catch (const cv::Exception&) {
    return std::nullopt;  // an image the detector cannot take has no board it finds
  }
  if (!found || corners.size() != static_cast<std::size_t>(board.cols * board.rows)) {
    return std::nullopt;
  }
  double spacing = INFINITY;  // the smallest distance between neighbours along a row
  for (int i = 0; i < board.rows; ++i) {
    for (int j = 0; j + 1 < board.cols; ++j) {
      const std::size_t k = static_cast<std::size_t>(i * board.cols + j);
      spacing = std::min(spacing, static_cast<double>(cv::norm(corners[k + 1] - corners[k])));
    }
  }
  const int half =
      std::clamp(static_cast<int>(kSubPixWindowPerSquare * spacing), 2, kMaxSubPixHalfWindow);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  std::vector<Eigen::Vector2d> out;
  out.reserve(corners.size());
  for (const cv::Point2f& p : corners) out.emplace_back(p.x, p.y);
  return out;
}

std::vector<PointCorrespondence> boardCorrespondences(const std::vector<Eigen::Vector2d>& corners,
                                                      const BoardSpec& board) {
  std::vector<PointCorrespondence> points;
  points.reserve(corners.size());
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const int i = static_cast<int>(k) / board.cols, j = static_cast<int>(k) % board.cols;
    points.push_back({corners[k], Eigen::Vector2d(j * board.square_m, i * board.square_m)});
  }
  return points;
}

CameraCalibration calibrateFromPoints(const std::vector<PointCorrespondence>& points, int width_px,
                                      int height_px, const HomographyFitParams& params) {
  FloorCalibrationData data;
  data.points = points;
  data.width_px = width_px;
  data.height_px = height_px;
  return fromFit(points, width_px, height_px, fitFloorHomography(data, params));
}

CameraCalibration calibrateFromViews(const std::vector<BoardView>& views, const BoardSpec& board,
                                     HomographyFitParams params) {
  validate(board);
  if (views.empty()) throw ParamError(kViewsKey, "at least one view", "none");
  const BoardView& floor_view = views.front();
  const std::vector<PointCorrespondence> points = boardCorrespondences(floor_view.corners, board);
  if (views.size() == 1) {
    return calibrateFromPoints(points, floor_view.width_px, floor_view.height_px, params);
  }
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (views[v].width_px != floor_view.width_px || views[v].height_px != floor_view.height_px) {
      throw ParamError(kViewsKey,
                       "views of one size, " + std::to_string(floor_view.width_px) + "x" +
                           std::to_string(floor_view.height_px),
                       "view " + std::to_string(v + 1) + " of " +
                           std::to_string(views[v].width_px) + "x" +
                           std::to_string(views[v].height_px));
    }
    std::vector<cv::Point3f> object;
    std::vector<cv::Point2f> image;
    for (const PointCorrespondence& p : boardCorrespondences(views[v].corners, board)) {
      object.emplace_back(static_cast<float>(p.p_W.x()), static_cast<float>(p.p_W.y()), 0.0f);
      image.emplace_back(static_cast<float>(p.pixel.x()), static_cast<float>(p.pixel.y()));
    }
    object_points.push_back(std::move(object));
    image_points.push_back(std::move(image));
  }
  cv::Mat K, distortion;
  std::vector<cv::Mat> rotations, translations;
  const double rms = cv::calibrateCamera(object_points, image_points,
                                         cv::Size(floor_view.width_px, floor_view.height_px), K,
                                         distortion, rotations, translations);
  LensDistortion lens;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) lens.K(r, c) = K.at<double>(r, c);
  }
  for (int i = 0; i < 5; ++i) lens.coeffs[static_cast<std::size_t>(i)] = distortion.at<double>(i);

  FloorCalibrationData data;
  data.points = points;
  data.width_px = floor_view.width_px;
  data.height_px = floor_view.height_px;
  data.fixed_lens = lens;
  params.fit_radial_distortion = false;  // the lens comes from all views
  CameraCalibration c =
      fromFit(points, floor_view.width_px, floor_view.height_px, fitFloorHomography(data, params));
  c.intrinsics_rms_px = rms;
  c.views = static_cast<int>(views.size());
  return c;
}

}  // namespace quadtrack::vision
