#include "quadtrack/vision/homography.hpp"
#include "quadtrack/common/random.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <random>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "support/rc_doctest.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

constexpr double kNoisePx = 0.5;
constexpr int kMonteCarloTrials = 120;
constexpr double kCovarianceAgreement = 0.25;  // predicted vs empirical standard deviation
const BoardSpec kSampleBoard{9, 6, 0.025};     // OpenCV's left*.jpg

// 9 x 6 floor points seen across the image (from 5 % to 95 % of it) and
// their pixels, with noise.
std::vector<PointCorrespondence> gridPoints(const CameraModel& camera, double noise_px,
                                            std::mt19937& rng) {
  std::normal_distribution<double> e(0.0, noise_px);
  std::vector<PointCorrespondence> points;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 9; ++j) {
      const Eigen::Vector2d pixel((0.05 + 0.9 * j / 8.0) * camera.width_px,
                                  (0.05 + 0.9 * i / 5.0) * camera.height_px);
      const Eigen::Vector2d p_W = *pixelToFloor(camera, pixel);
      points.push_back({pixel + drawVector<2>(e, rng), p_W});
    }
  }
  return points;
}

double rmsAgainst(const CameraModel& fitted, const std::vector<PointCorrespondence>& truth) {
  double sum = 0.0;
  for (double e : reprojectionErrors(fitted, truth)) sum += e * e;
  return std::sqrt(sum / truth.size());
}

CameraModel cameraOf(const HomographyFitResult& fit) {
  CameraModel c;
  c.H_image_floor = fit.H_image_floor;
  c.lens = fit.lens;
  return c;
}

std::vector<PointCorrespondence> sampleBoard(int k) {
  const cv::Mat gray = readGrayImage(test::kVisionData + "/left0" + std::to_string(k) + ".jpg");
  const auto corners = findChessboard(gray, kSampleBoard);
  REQUIRE(corners.has_value());
  return boardCorrespondences(*corners, kSampleBoard);
}

}  // namespace

TEST_CASE("the linear fit is exact on exact correspondences") {
  test::checkProperty("DLT(projected points) = H", [] {
    std::mt19937 rng(*rc::gen::inRange(0, 1 << 30));
    const CameraModel camera = test::randomCeilingCamera(rng);
    const Eigen::Matrix3d H = linearHomography(gridPoints(camera, 0.0, rng));
    RC_ASSERT((H / H(2, 2) - camera.H_image_floor / camera.H_image_floor(2, 2)).norm() <
              1e-9 * camera.H_image_floor.norm());
  });
}

TEST_CASE("board corner (i, j) lies on the floor at (j square, i square), row-major") {
  std::vector<Eigen::Vector2d> corners(54, Eigen::Vector2d::Zero());
  const std::vector<PointCorrespondence> p = boardCorrespondences(corners, kSampleBoard);
  CHECK(p[0].p_W == Eigen::Vector2d(0.0, 0.0));
  CHECK(p[1].p_W == Eigen::Vector2d(0.025, 0.0));
  CHECK(p[9].p_W == Eigen::Vector2d(0.0, 0.025));
  CHECK(p[53].p_W.isApprox(Eigen::Vector2d(8 * 0.025, 5 * 0.025)));
}

TEST_CASE("noisy correspondences: the fit recovers H to within the noise") {
  std::mt19937 rng(11);
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.35, 0.8);
  const std::vector<PointCorrespondence> exact = gridPoints(camera, 0.0, rng);
  std::vector<PointCorrespondence> noisy = exact;
  std::normal_distribution<double> e(0.0, kNoisePx);
  for (PointCorrespondence& p : noisy) p.pixel += drawVector<2>(e, rng);
  const HomographyFitResult fit = fitFloorHomography({noisy, 1280, 960, std::nullopt});
  CHECK(fit.outliers.empty());
  CHECK(fit.usable);
  // Residuals of 2-D noise: RMS sqrt(2) sigma, less the 8 parameters' share.
  const double expected = std::sqrt(2.0) * kNoisePx * std::sqrt(1.0 - 8.0 / (2.0 * 54));
  CHECK(fit.rms_px == doctest::Approx(expected).epsilon(0.2));
  CHECK(fit.sigma_px == doctest::Approx(kNoisePx).epsilon(0.2));
  // The estimate is closer to the truth than the noise.
  CHECK(rmsAgainst(cameraOf(fit), exact) < kNoisePx);
}

TEST_CASE("with 10 % gross outliers the fit stays within twice the clean RMS") {
  std::mt19937 rng(12);
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.3, -0.5);
  const std::vector<PointCorrespondence> clean = gridPoints(camera, kNoisePx, rng);
  const HomographyFitResult clean_fit = fitFloorHomography({clean, 1280, 960, std::nullopt});
  std::vector<PointCorrespondence> dirty = clean;
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), size(20.0, 150.0);
  std::vector<int> corrupted;
  for (std::size_t i = 3; i < dirty.size(); i += 10) {  // 6 of 54 (11 %)
    const double a = angle(rng);
    dirty[i].pixel += size(rng) * Eigen::Vector2d(std::cos(a), std::sin(a));
    corrupted.push_back(static_cast<int>(i));
  }
  const HomographyFitResult fit = fitFloorHomography({dirty, 1280, 960, std::nullopt});
  CHECK(fit.outliers == corrupted);
  // Scored on the uncorrupted points, as the clean fit is.
  CHECK(rmsAgainst(cameraOf(fit), clean) <= 2.0 * clean_fit.rms_px);
  CHECK(fit.rms_px <= 2.0 * clean_fit.rms_px);
  // Plain least squares (cv::findHomography, method 0) is spoiled by them.
  std::vector<cv::Point2d> floor, pixel;
  for (const PointCorrespondence& p : dirty) {
    floor.emplace_back(p.p_W.x(), p.p_W.y());
    pixel.emplace_back(p.pixel.x(), p.pixel.y());
  }
  const cv::Mat H = cv::findHomography(floor, pixel, 0);
  CameraModel plain;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) plain.H_image_floor(r, c) = H.at<double>(r, c) / H.at<double>(2, 2);
  }
  CHECK(rmsAgainst(plain, clean) > 4.0 * clean_fit.rms_px);
}

TEST_CASE("the covariance predicts the spread of H over repeated noisy fits") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.35, 0.8);
  std::mt19937 rng(13);
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero(), sum2 = Eigen::Matrix3d::Zero(),
                  predicted = Eigen::Matrix3d::Zero();
  for (int t = 0; t < kMonteCarloTrials; ++t) {
    const HomographyFitResult fit =
        fitFloorHomography({gridPoints(camera, kNoisePx, rng), 1280, 960, std::nullopt});
    REQUIRE(fit.covariance_ok);
    sum += fit.H_image_floor;
    sum2 += fit.H_image_floor.cwiseProduct(fit.H_image_floor);
    predicted += fit.H_stddev / kMonteCarloTrials;
  }
  const Eigen::Matrix3d mean = sum / kMonteCarloTrials;
  const Eigen::Matrix3d empirical = ((sum2 / kMonteCarloTrials - mean.cwiseProduct(mean)) *
                                     kMonteCarloTrials / (kMonteCarloTrials - 1))
                                        .cwiseMax(0.0)
                                        .cwiseSqrt();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (r == 2 && c == 2) continue;  // fixed by the scale
      CAPTURE(r);
      CAPTURE(c);
      CHECK(predicted(r, c) == doctest::Approx(empirical(r, c)).epsilon(kCovarianceAgreement));
    }
  }
}

TEST_CASE("a lens held fixed: the fit goes through it and recovers H") {
  test::PinholeSetup setup;
  CameraModel camera = test::ceilingCamera(1280, 960, 900.0, 7.5, 0.3, 0.2, &setup);
  LensDistortion lens;
  lens.K = setup.K;
  lens.coeffs = {-0.25, 0.06, 0.0005, -0.0005, 0.01};
  camera.lens = lens;
  std::mt19937 rng(14);
  const std::vector<PointCorrespondence> exact = gridPoints(camera, 0.0, rng);
  const HomographyFitResult fit =
      fitFloorHomography({gridPoints(camera, 0.2, rng), 1280, 960, lens});
  CHECK(rmsAgainst(cameraOf(fit), exact) < 0.2);
  // Ignoring the lens costs pixels.
  const HomographyFitResult plain =
      fitFloorHomography({gridPoints(camera, 0.2, rng), 1280, 960, std::nullopt});
  CHECK(plain.rms_px > 5.0 * fit.rms_px);
}

TEST_CASE("the single-view radial fit recovers k1 and k2 within their uncertainty") {
  // The fit's own model: K with f = half the diagonal, centred on the image.
  test::PinholeSetup setup;
  CameraModel camera = test::ceilingCamera(1280, 960, 900.0, 7.5, 0.35, 0.6, &setup);
  LensDistortion lens;
  lens.K << 800.0, 0.0, 639.5, 0.0, 800.0, 479.5, 0.0, 0.0, 1.0;
  lens.coeffs = {-0.12, 0.03, 0.0, 0.0, 0.0};
  camera.lens = lens;
  std::mt19937 rng(15);
  HomographyFitParams params;
  params.fit_radial_distortion = true;
  const HomographyFitResult fit =
      fitFloorHomography({gridPoints(camera, 0.3, rng), 1280, 960, std::nullopt}, params);
  REQUIRE(fit.lens.has_value());
  REQUIRE(fit.covariance_ok);
  CHECK(fit.lens->K.isApprox(lens.K));
  CHECK(std::abs(fit.lens->coeffs[0] - lens.coeffs[0]) < 4.0 * fit.radial_stddev.x());
  CHECK(std::abs(fit.lens->coeffs[1] - lens.coeffs[1]) < 4.0 * fit.radial_stddev.y());
  CHECK(fit.rms_px < 0.5);
}

TEST_CASE("degenerate correspondences are bad input") {
  std::mt19937 rng(16);
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.3, 0.0);
  const auto at = [&](double x, double y) {
    return PointCorrespondence{*floorToPixel(camera, {x, y}), {x, y}};
  };
  const auto message = [](const std::vector<PointCorrespondence>& p) {
    try {
      checkCorrespondences(p);
    } catch (const ParamError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message({at(0, 0), at(1, 0), at(0, 1)}).find("at least 4 correspondences, found 3") !=
        std::string::npos);
  CHECK(message({at(0, 0), at(1, 1), at(2, 2), at(3, 3), at(4, 4)}).find("not all on one line") !=
        std::string::npos);
  CHECK(message({at(0, 0), at(1, 0), at(2, 0), at(1, 3)}).find("fix a single homography") !=
        std::string::npos);
  CHECK(message({at(0, 0), at(1, 0), at(1, 1), at(0, 1)}).empty());
  std::vector<PointCorrespondence> nan = {at(0, 0), at(1, 0), at(1, 1), at(0, 1)};
  nan[2].pixel.x() = NAN;
  CHECK(message(nan).find("points[2]") != std::string::npos);
  CHECK_THROWS_AS(
      fitFloorHomography({{at(0, 0), at(1, 0), at(2, 0), at(3, 0)}, 0, 0, std::nullopt}),
      ParamError);
}

TEST_CASE("the real chessboards: the Ceres fit is never worse than cv::findHomography") {
  for (int k = 1; k <= 6; ++k) {
    CAPTURE(k);
    const CameraCalibration c = calibrateFromPoints(sampleBoard(k), 640, 480, {});
    CHECK(c.fit.outliers.empty());
    CHECK(c.fit.rms_px <= c.opencv_rms_px * (1.0 + 1e-9));
  }
}

TEST_CASE("the real chessboards: fitting radial distortion lowers the RMS clearly") {
  HomographyFitParams radial;
  radial.fit_radial_distortion = true;
  for (int k = 1; k <= 6; ++k) {
    CAPTURE(k);
    const std::vector<PointCorrespondence> points = sampleBoard(k);
    const CameraCalibration plain = calibrateFromPoints(points, 640, 480, {});
    const CameraCalibration lens = calibrateFromPoints(points, 640, 480, radial);
    CHECK(lens.fit.rms_px < 0.4 * plain.fit.rms_px);
    CHECK(lens.fit.rms_px < 0.35);
    // A barrel lens; the same k1 from every view.
    CHECK(lens.camera.lens->coeffs[0] == doctest::Approx(-0.15).epsilon(0.1));
  }
}

TEST_CASE("several views: OpenCV's intrinsics, then the floor homography of the first") {
  std::vector<BoardView> views;
  for (int k = 1; k <= 6; ++k) {
    const cv::Mat gray = readGrayImage(test::kVisionData + "/left0" + std::to_string(k) + ".jpg");
    views.push_back({gray.cols, gray.rows, *findChessboard(gray, kSampleBoard)});
  }
  const CameraCalibration c = calibrateFromViews(views, kSampleBoard, {});
  REQUIRE(c.intrinsics_rms_px.has_value());
  CHECK(*c.intrinsics_rms_px < 0.3);
  CHECK(c.views == 6);
  REQUIRE(c.camera.lens.has_value());
  CHECK(c.camera.lens->K(0, 0) == doctest::Approx(535.0).epsilon(0.02));
  CHECK(c.fit.rms_px < 0.3);
  CHECK(c.fit.rms_px < 0.3 * c.opencv_rms_px);
  // The floor of the first view: corner 10 (i = 1, j = 1) maps to (25, 25) mm.
  const auto floor = pixelToFloor(c.camera, c.points[10].pixel);
  REQUIRE(floor.has_value());
  CHECK((*floor - Eigen::Vector2d(0.025, 0.025)).norm() < 0.0005);
  // Views of different sizes are refused.
  views[2].width_px = 320;
  CHECK_THROWS_AS(calibrateFromViews(views, kSampleBoard, {}), ParamError);
}

TEST_CASE("a blank image has no chessboard") {
  CHECK_FALSE(
      findChessboard(cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)), kSampleBoard).has_value());
  const cv::Mat blob = readGrayImage(test::kVisionData + "/detect_blob.png");
  CHECK_FALSE(findChessboard(blob, kSampleBoard).has_value());
}

TEST_CASE("a view whose image centre looks above the horizon is refused, not saved as a camera that sees no floor") {
  // H maps floor (x, y) to (x, y) / (1 + 0.004 y): the horizon is the image
  // row v = 250, and the board (v < 200) lies on the other side of it from
  // the centre of the 1000 x 1000 image (v = 500).
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(2, 1) = 0.004;
  std::vector<PointCorrespondence> points;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 9; ++j) {
      const Eigen::Vector2d floor(100.0 + 40.0 * j, 20.0 * i);
      points.push_back({(H * floor.homogeneous()).hnormalized(), floor});
    }
  }
  CHECK_THROWS_WITH_AS(calibrateFromPoints(points, 1000, 1000, {}),
                       doctest::Contains("a view whose image centre sees the floor"), ParamError);
  // The same board seen with the horizon above the image is a camera.
  H(2, 1) = -0.0005;
  for (PointCorrespondence& p : points) p.pixel = (H * p.p_W.homogeneous()).hnormalized();
  const CameraCalibration c = calibrateFromPoints(points, 1000, 1000, {});
  const auto pixel = floorToPixel(c.camera, points[7].p_W);
  REQUIRE(pixel.has_value());
  CHECK((*pixel - points[7].pixel).norm() < 1e-6);
}
