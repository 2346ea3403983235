// Vision benchmarks, each beside an OpenCV peer doing the same job in the same
// run, one thread each:
//  - detection of the arena (10 obstacles, goal, robot with its two-disc pose
//    marker; checked against the scene before timing) against the same job by
//    the plain OpenCV chain run per class:
//    cvtColor to HSV, inRange per class, findContours, and a circle per blob
//    (minEnclosingCircle, fitEllipse), every class and blob, floor centres
//    through H for every blob;
//  - the ArUco pose path against cv::aruco::detectMarkers alone;
//  - the Ceres floor homography against cv::findHomography (method 0) on the
//    same 54 synthetic board corners.

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/common/random.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/homography.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/vision_config.hpp"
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

// The arena with the robot's marker of `palette` at (0.8, 0.6), heading 0.5 rad.
struct Arena {
  CameraModel camera = arenaCamera();
  Palette palette;
  Scene scene;
  cv::Mat image;
  explicit Arena(const Palette& p) : palette(p) {
    scene = robotMarkerScene({0.8, 0.6}, 0.5, palette, 0.15);
    const Bgr red = classColor(palette.classes[0]);
    const double xs[] = {1.5, 3.0, 4.5, 6.0, 7.5, 2.2, 3.8, 5.4, 7.0, 8.6};
    for (int i = 0; i < 10; ++i) scene.discs.push_back({{xs[i], i < 5 ? 1.4 : 3.8}, 0.25, red});
    scene.discs.push_back({{9.0, 4.2}, 0.15, classColor(palette.classes[1])});
    RenderParams params;
    params.noise_sigma = 2.0;
    params.seed = 7;
    image = renderScene(camera, scene, params);
  }
};

Palette arucoPalette() {
  Palette p = defaultPalette();
  p.robot_marker.kind = MarkerKind::kAruco;
  p.robot_marker.aruco_side_m = 0.3;
  return p;
}

const Arena& discArena() {
  static const Arena a(defaultPalette());
  return a;
}

const Arena& arucoArena() {
  static const Arena a(arucoPalette());
  return a;
}

// Why a detection of the arena is not the scene (empty when it is): every
// disc found once within 1 cm of where it was drawn, nothing else, the pose
// within 3 mm. A benchmark whose output is wrong times nothing.
constexpr double kArenaTol_m = 0.01;
constexpr double kArenaPoseTol_m = 0.003;

std::string arenaMismatch(const Arena& a, const DetectionResult& r) {
  const std::size_t discs = a.scene.discs.size();
  if (r.objects.size() != discs) {
    return std::to_string(r.objects.size()) + " objects found, " + std::to_string(discs) + " drawn";
  }
  for (const SceneDisc& d : a.scene.discs) {
    const auto near = std::count_if(r.objects.begin(), r.objects.end(), [&](const DetectedObject& o) {
      return o.world && (o.world->center_W - d.center_W).norm() < kArenaTol_m;
    });
    if (near != 1) return "a disc drawn at (" + std::to_string(d.center_W.x()) + ", " +
                          std::to_string(d.center_W.y()) + ") m found " + std::to_string(near) + " times";
  }
  if (!r.robot.found() || (r.robot.position - Eigen::Vector2d(0.8, 0.6)).norm() > kArenaPoseTol_m)
    return "the robot's pose is not within 3 mm of (0.8, 0.6) m";
  return {};
}

void detectBench(benchmark::State& state, const Arena& a) {
  cv::setNumThreads(1);
  DetectionWorkspace workspace;
  const std::string wrong = arenaMismatch(a, detectObjects(a.image, a.palette, &a.camera, &workspace));
  if (!wrong.empty()) {
    state.SkipWithError(("detectObjects does not see the arena as drawn: " + wrong).c_str());
    return;
  }
  std::size_t found = 0;
  bool pose = false;
  for (auto _ : state) {
    const DetectionResult r = detectObjects(a.image, a.palette, &a.camera, &workspace);
    found = r.objects.size();
    pose = r.robot.found();
    benchmark::DoNotOptimize(found);
  }
  state.counters["objects"] = static_cast<double>(found);
  state.counters["pose"] = pose;
}

// Classes, blobs, sub-pixel circle fits on the floor, and the pose from the two discs.
void BM_Detect_720p(benchmark::State& state) { detectBench(state, discArena()); }
BENCHMARK(BM_Detect_720p)->Unit(benchmark::kMillisecond);

// The same job by the plain OpenCV chain: per class, cvtColor + inRange (red
// wraps through hue 0: two ranges; OpenCV's 8-bit hue is degrees / 2),
// findContours, and per blob of the minimum area minEnclosingCircle and
// fitEllipse, its centre mapped to the floor through H. No sub-pixel edges,
// no split of touching blobs, no robust fit: a lower bound for the same work.
std::size_t openCvPerClass(const cv::Mat& image, const Palette& palette, const CameraModel& camera,
                           cv::Mat& hsv, cv::Mat& mask, cv::Mat& part,
                           std::vector<std::vector<cv::Point>>& contours) {
  cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);
  std::size_t found = 0;
  for (const ColorClass& c : palette.classes) {
    const cv::Scalar lo_sv(c.saturation[0], c.value[0]), hi_sv(c.saturation[1], c.value[1]);
    if (c.hue_deg[0] <= c.hue_deg[1]) {
      cv::inRange(hsv, cv::Scalar(c.hue_deg[0] / 2, lo_sv[0], lo_sv[1]),
                  cv::Scalar(c.hue_deg[1] / 2, hi_sv[0], hi_sv[1]), mask);
    } else {
      cv::inRange(hsv, cv::Scalar(c.hue_deg[0] / 2, lo_sv[0], lo_sv[1]),
                  cv::Scalar(180, hi_sv[0], hi_sv[1]), mask);
      cv::inRange(hsv, cv::Scalar(0, lo_sv[0], lo_sv[1]),
                  cv::Scalar(c.hue_deg[1] / 2, hi_sv[0], hi_sv[1]), part);
      mask |= part;
    }
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    for (const std::vector<cv::Point>& contour : contours) {
      if (cv::contourArea(contour) < palette.min_area_px || contour.size() < 5) continue;
      cv::Point2f centre;
      float radius = 0.0f;
      cv::minEnclosingCircle(contour, centre, radius);
      const cv::RotatedRect ellipse = cv::fitEllipse(contour);
      const auto floor = pixelToFloor(camera, Eigen::Vector2d(ellipse.center.x, ellipse.center.y));
      benchmark::DoNotOptimize(floor);
      benchmark::DoNotOptimize(radius);
      ++found;
    }
  }
  return found;
}

void BM_Detect_720p_opencv_per_class(benchmark::State& state) {
  cv::setNumThreads(1);
  const Arena& a = discArena();
  cv::Mat hsv, mask, part;
  std::vector<std::vector<cv::Point>> contours;
  std::size_t found = 0;
  for (auto _ : state) found = openCvPerClass(a.image, a.palette, a.camera, hsv, mask, part, contours);
  state.counters["objects"] = static_cast<double>(found);
}
BENCHMARK(BM_Detect_720p_opencv_per_class)->Unit(benchmark::kMillisecond);

// The lit corpus (tests/data/vision/lit/, 960x720 MuJoCo frames under lamps
// high and low): each iteration detects in the next of its 12 frames.
struct LitCorpus {
  CameraModel camera = loadCamera(QUADTRACK_LIT_CORPUS_DIR "/camera.yaml");
  Palette palette = loadPalette(QUADTRACK_LIT_CORPUS_DIR "/palette.yaml");
  std::vector<std::string> names;
  std::vector<cv::Mat> frames;
  std::vector<std::size_t> seen;  // objects of each frame's truth seen by min_area_px pixels or more
  LitCorpus() {
    for (const char* f : {"high_neutral", "low_warm", "low_cool", "touching_warm", "touching_cool_low",
                          "marker_in_shadow", "off_palette", "covered_goal", "random_a", "random_b",
                          "random_c", "random_d"}) {
      const std::string path = std::string(QUADTRACK_LIT_CORPUS_DIR "/") + f;
      names.push_back(f);
      frames.push_back(readColorImage(path + ".jpg"));
      std::ifstream in(path + ".json");
      const nlohmann::json truth = nlohmann::json::parse(in);
      seen.push_back(static_cast<std::size_t>(
          std::count_if(truth["objects"].begin(), truth["objects"].end(), [&](const nlohmann::json& o) {
            return o["visible_px"].get<int>() >= palette.min_area_px;
          })));
    }
  }
};

// The frame whose detection does not have its truth's number of objects, or empty.
std::string litMismatch(const LitCorpus& c, DetectionWorkspace* workspace) {
  for (std::size_t k = 0; k < c.frames.size(); ++k) {
    const std::size_t found = detectObjects(c.frames[k], c.palette, &c.camera, workspace).objects.size();
    if (found != c.seen[k])
      return c.names[k] + ": " + std::to_string(found) + " objects, the truth has " + std::to_string(c.seen[k]);
  }
  return {};
}

const LitCorpus& litCorpus() {
  static const LitCorpus c;
  return c;
}

void BM_Detect_lit_corpus(benchmark::State& state) {
  cv::setNumThreads(1);
  const LitCorpus& c = litCorpus();
  DetectionWorkspace workspace;
  const std::string wrong = litMismatch(c, &workspace);
  if (!wrong.empty()) {
    state.SkipWithError(("detectObjects does not see the lit corpus as its truth: " + wrong).c_str());
    return;
  }
  std::size_t k = 0, found = 0;
  for (auto _ : state) {
    const DetectionResult r = detectObjects(c.frames[k++ % c.frames.size()], c.palette, &c.camera, &workspace);
    found += r.objects.size();
    benchmark::DoNotOptimize(found);
  }
  state.counters["objects_per_frame"] = static_cast<double>(found) / std::max<std::size_t>(k, 1);
}
BENCHMARK(BM_Detect_lit_corpus)->Unit(benchmark::kMillisecond);

void BM_Detect_lit_corpus_opencv_per_class(benchmark::State& state) {
  cv::setNumThreads(1);
  const LitCorpus& c = litCorpus();
  cv::Mat hsv, mask, part;
  std::vector<std::vector<cv::Point>> contours;
  std::size_t k = 0, found = 0;
  for (auto _ : state)
    found += openCvPerClass(c.frames[k++ % c.frames.size()], c.palette, c.camera, hsv, mask, part, contours);
  state.counters["objects_per_frame"] = static_cast<double>(found) / std::max<std::size_t>(k, 1);
}
BENCHMARK(BM_Detect_lit_corpus_opencv_per_class)->Unit(benchmark::kMillisecond);

// With an ArUco marker (DICT_4X4_50, 0.3 m) instead of the two discs.
void BM_Detect_720p_aruco(benchmark::State& state) { detectBench(state, arucoArena()); }
BENCHMARK(BM_Detect_720p_aruco)->Unit(benchmark::kMillisecond);

// The ArUco path's peer: cv::aruco::detectMarkers alone on the same image
// (grey conversion included, corners sub-pixel refined as ours are).
void BM_Aruco_detectMarkers(benchmark::State& state) {
  cv::setNumThreads(1);
  const Arena& a = arucoArena();
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  cv::Mat grey;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  for (auto _ : state) {
    cv::cvtColor(a.image, grey, cv::COLOR_BGR2GRAY);
    cv::aruco::detectMarkers(grey, dictionary, corners, ids, params);
    benchmark::DoNotOptimize(ids.data());
  }
  state.counters["markers"] = static_cast<double>(ids.size());
}
BENCHMARK(BM_Aruco_detectMarkers)->Unit(benchmark::kMillisecond);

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
  for (PointCorrespondence& p : points) p.pixel += drawVector<2>(noise, rng);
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
  state.SetLabel(params.compute_covariance ? "54 synthetic board corners, with covariance"
                                           : "54 synthetic board corners, fit only");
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
  state.SetLabel("54 synthetic board corners");
}
BENCHMARK(BM_Homography_opencv)->Unit(benchmark::kMicrosecond);

}  // namespace
