#pragma once
// What `quadtrack walk --camera C.yaml [--closed-loop]` prints and writes,
// built by the library (in the manner of Ceres' Solver::Summary): the walk
// watched by the ceiling camera, open loop and (closed) closed through it, in
// words (reportLines), as summary.json's "closed_loop" (toJson) and as the
// files of the results folder (walkFiles).

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/app/result_files.hpp"
#include "quadtrack/loop/closed_loop.hpp"
#include "quadtrack/physics/summary.hpp"

namespace quadtrack::vision {
class Mp4Writer;
}

namespace quadtrack::loop {

/// Frames per second of the camera animation (closed_loop.mp4).
constexpr double kAnimationFps = 15.0;

/// The camera animation written to a scratch MP4 as the loop draws it (a long
/// walk's frames are not held in memory): in `dir`, the results' staging
/// folder (docs/commands/outputs.md), or the temporary folder when `dir` is
/// empty; moved to its name there when the walk writes its files.
class StreamedAnimation {
 public:
  explicit StreamedAnimation(double fps, const std::string& dir = "");
  ~StreamedAnimation();  // removes the scratch file if it was not moved
  StreamedAnimation(const StreamedAnimation&) = delete;
  StreamedAnimation& operator=(const StreamedAnimation&) = delete;
  void add(const cv::Mat& bgr);
  /// "" when the video is at `path`, else why not.
  std::string moveTo(const std::string& path);

 private:
  double fps_;
  std::string scratch_;
  std::unique_ptr<vision::Mp4Writer> writer_;
  int frames_ = 0;
};

struct CameraWalkSummary {
  ClosedLoopResult open;                   // the camera watching, never used
  std::optional<ClosedLoopResult> closed;  // with --closed-loop
  double wall_time_s = 0.0;                // of main()
  physics::PhysicsRobot robot;
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  double cycle_time_s = 0.0;
  std::string camera;  // the camera file
  ClosedLoopParams params;
  /// The camera animation of main() (null without figures).
  std::shared_ptr<StreamedAnimation> animation;

  /// The closed loop when run, else the open one.
  const ClosedLoopResult& main() const { return closed ? *closed : open; }
  /// main()'s walk under MuJoCo.
  physics::PhysicsWalkSummary physics() const;
  /// "camera: ...", "goal: ...", one line per obstacle, "per frame: ..." (no '\n').
  std::vector<std::string> reportLines() const;
  /// summary.json's walk.closed_loop (docs/formats.md).
  nlohmann::json toJson() const;
  /// Its description (walk's `closed_loop` section: its schema and keys).
  static io::OutputSection outputSection();
};

/// runScenarioLoop open loop, and with params.closed closed too, the camera
/// and palette read from their files (an empty palette: the built-in one).
/// `animate`: stream the closed loop's (or else the open loop's) camera frames
/// (StreamedAnimation in `stream_dir`).
CameraWalkSummary walkWithCamera(const RobotDescription& robot, const physics::PhysicsParams& physics,
                                 const Scenario& scenario, const std::string& camera,
                                 const std::string& palette, const ClosedLoopParams& params,
                                 bool animate, const std::string& stream_dir = "");

/// closed_loop.csv / open_loop.csv: t, true and estimated position and heading, seen.
std::string estimatesCsv(const ClosedLoopResult& result);

/// Encodes RGB frames (MuJoCo's renderer) with vision's MP4 writer.
physics::FrameEncoder mp4Encoder();

/// The folder's files: closed_loop.csv, open_loop.csv, the physics files and
/// figures (with the estimate's), physics.mp4 and closed_loop.mp4.
app::ResultFiles walkFiles(const CameraWalkSummary& summary);

}  // namespace quadtrack::loop
