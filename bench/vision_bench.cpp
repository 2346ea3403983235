// Vision benchmarks (issue 3), each beside its OpenCV peer in the same run:
// full detection against the bare cvtColor + inRange + connectedComponents
// chain on the same 1280x720 image, and the Ceres floor homography against
// cv::findHomography (method 0) on the same 54 points. One thread each.

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/homography.hpp"
#include "quadtrack/vision/render.hpp"

namespace {

using namespace quadtrack;
using namespace quadtrack::vision;

// A 1280x720 camera 6 m above a 10 m x 5 m arena, tilted by 10 degrees.
CameraModel arenaCamera() {
  CameraModel c;
  c.width_px = 1280;
  c.height_px = 720;
  Eigen::Matrix3d K;
  K << 700.0, 0.0, 639.5, 0.0, 700.0, 359.5, 0.0, 0.0, 1.0;
  // Camera looking down (z_C = -z_W), then tilted about its x axis.
  const Eigen::Matrix3d down = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d R_CW =
      Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitX()).toRotationMatrix() * down;
  c.H_image_floor = floorHomography(K, R_CW, Eigen::Vector3d(5.0, 3.55, 6.0));
  return c;
}

struct Arena {
  CameraModel camera = arenaCamera();
  Palette palette = defaultPalette();
  cv::Mat image;
  Arena() {
    std::vector<SceneDisc> discs;
    const Bgr red = classColor(palette.classes[0]);
    const double xs[] = {1.5, 3.0, 4.5, 6.0, 7.5, 2.2, 3.8, 5.4, 7.0, 8.6};
    for (int i = 0; i < 10; ++i) discs.push_back({{xs[i], i < 5 ? 1.4 : 3.8}, 0.25, red});
    discs.push_back({{9.0, 4.2}, 0.15, classColor(palette.classes[1])});
    discs.push_back({{0.8, 0.6}, 0.15, classColor(palette.classes[2])});
    RenderParams params;
    params.noise_sigma = 2.0;
    params.seed = 7;
    image = renderScene(camera, discs, params);
  }
};

const Arena& arena() {
  static const Arena a;
  return a;
}

void BM_Detect_720p(benchmark::State& state) {
  cv::setNumThreads(1);
  const Arena& a = arena();
  DetectionWorkspace workspace;
  std::size_t found = 0;
  for (auto _ : state) {
    const DetectionResult r = detectObjects(a.image, a.palette, &a.camera, &workspace);
    found = r.objects.size();
    benchmark::DoNotOptimize(found);
  }
  state.counters["objects"] = static_cast<double>(found);
}
BENCHMARK(BM_Detect_720p)->Unit(benchmark::kMillisecond);

// The bare chain for one colour class (the obstacles'): what a minimal
// detector does, without classification, fits or floor coordinates.
void BM_Detect_opencv_chain(benchmark::State& state) {
  cv::setNumThreads(1);
  const Arena& a = arena();
  const ColorClass& red = a.palette.classes[0];
  cv::Mat hsv, mask, low, high, labels, stats, centroids;
  int found = 0;
  for (auto _ : state) {
    cv::cvtColor(a.image, hsv, cv::COLOR_BGR2HSV);
    // Red wraps through hue 0: two ranges (OpenCV's 8-bit hue is degrees / 2).
    cv::inRange(hsv, cv::Scalar(red.hue_deg[0] / 2, red.saturation[0], red.value[0]),
                cv::Scalar(180, red.saturation[1], red.value[1]), low);
    cv::inRange(hsv, cv::Scalar(0, red.saturation[0], red.value[0]),
                cv::Scalar(red.hue_deg[1] / 2, red.saturation[1], red.value[1]), high);
    cv::bitwise_or(low, high, mask);
    found = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S) - 1;
    benchmark::DoNotOptimize(found);
  }
  state.counters["objects"] = found;
}
BENCHMARK(BM_Detect_opencv_chain)->Unit(benchmark::kMillisecond);

// A 9x6 board (25 mm) seen by the arena camera with 0.3 px corner noise.
std::vector<PointCorrespondence> boardPoints() {
  const CameraModel camera = arenaCamera();
  BoardSpec board;
  board.square_m = 0.025;
  std::vector<Eigen::Vector2d> ideal;
  for (int i = 0; i < board.rows; ++i) {
    for (int j = 0; j < board.cols; ++j) {
      ideal.push_back(*floorToPixel(camera, Eigen::Vector2d(4.0 + j * 0.1, 2.2 + i * 0.1)));
    }
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<PointCorrespondence> points = boardCorrespondences(ideal, board);
  for (PointCorrespondence& p : points) p.pixel += Eigen::Vector2d(noise(rng), noise(rng));
  return points;
}

void BM_Homography_ceres(benchmark::State& state) {
  FloorCalibrationData data;
  data.points = boardPoints();
  HomographyFitParams params;
  params.compute_covariance = state.range(0) != 0;
  for (auto _ : state) {
    const HomographyFitResult fit = fitFloorHomography(data, params);
    benchmark::DoNotOptimize(fit.rms_px);
  }
  state.SetLabel(params.compute_covariance ? "with covariance" : "fit only");
}
BENCHMARK(BM_Homography_ceres)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_Homography_opencv(benchmark::State& state) {
  cv::setNumThreads(1);
  std::vector<cv::Point2d> floor, pixel;
  for (const PointCorrespondence& p : boardPoints()) {
    floor.emplace_back(p.p_W.x(), p.p_W.y());
    pixel.emplace_back(p.pixel.x(), p.pixel.y());
  }
  for (auto _ : state) {
    cv::Mat H = cv::findHomography(floor, pixel, 0);
    benchmark::DoNotOptimize(H.data);
  }
}
BENCHMARK(BM_Homography_opencv)->Unit(benchmark::kMicrosecond);

}  // namespace
