#include "quadtrack/loop/summary.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cmath>
#include <iomanip>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/csv_writer.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/vision/video.hpp"
#include "quadtrack/vision/vision_config.hpp"

namespace quadtrack::loop {

namespace {

using nlohmann::json;

std::string fixed(double v, int digits = 4) { return formatFixed(v, digits); }

double realTimeFactor(const ClosedLoopResult& r) {
  return r.cpu_time_s > 0 ? r.walk_time_s / r.cpu_time_s : 0.0;
}

}  // namespace

StreamedAnimation::StreamedAnimation(double fps, const std::string& dir)
    : fps_(fps),
      scratch_(dir.empty() ? (std::filesystem::temp_directory_path() /
                              ("quadtrack_" + std::to_string(::getpid()) + "_closed_loop.mp4"))
                                 .string()
                           : (std::filesystem::path(dir) / ".closed_loop.stream.mp4").string()) {}

StreamedAnimation::~StreamedAnimation() { std::remove(scratch_.c_str()); }

void StreamedAnimation::add(const cv::Mat& bgr) {
  if (!writer_) writer_ = std::make_unique<vision::Mp4Writer>(scratch_, fps_, bgr.size());
  if (writer_->error().empty()) {
    writer_->write(bgr);
    ++frames_;
  }
}

std::string StreamedAnimation::moveTo(const std::string& path) {
  if (!writer_ || frames_ == 0) return "no frames";
  if (!writer_->error().empty()) return writer_->error();
  const std::string why = writer_->finish();
  if (!why.empty()) return why;
  std::error_code ec;
  std::filesystem::rename(scratch_, path, ec);
  if (ec) {  // another file system: copy, then remove
    ec.clear();
    std::filesystem::copy_file(scratch_, path, std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) return "cannot copy " + scratch_ + " to " + path + ": " + ec.message();
    std::remove(scratch_.c_str());
  }
  return "";
}

physics::PhysicsWalkSummary CameraWalkSummary::physics() const {
  physics::PhysicsWalkSummary s;
  s.robot = robot;
  s.walk = main().physics;
  s.goal_W = goal_W;
  s.wall_time_s = wall_time_s;
  s.cpu_time_s = main().cpu_time_s;
  s.cycle_time_s = cycle_time_s;
  return s;
}

std::vector<std::string> CameraWalkSummary::reportLines() const {
  const ClosedLoopResult& m = main();
  std::vector<std::string> lines;
  std::ostringstream line;
  line << "camera: " << m.frames << " frames at " << formatNumber(params.frame_rate_hz)
       << " Hz, noise " << formatNumber(params.camera.noise_sigma) << " grey levels; estimate error max "
       << fixed(m.max_estimation_error_m) << " m, mean " << fixed(m.mean_estimation_error_m)
       << " m; heading error max " << fixed(m.max_heading_error_rad) << " rad, final "
       << fixed(m.final_heading_error_rad) << " rad (from the "
       << (m.heading_from_marker ? "marker" : "motion") << "); body yaw max "
       << fixed(m.max_yaw_rad) << " rad; " << m.replans << " replans";
  lines.push_back(line.str());
  std::ostringstream goal;
  goal << "goal:  closed loop CoM " << (closed ? fixed(closed->final_distance_m) : std::string("-"))
       << " m from it, open loop " << fixed(open.final_distance_m) << " m (same physics, seed "
       << params.camera.seed << ")";
  lines.push_back(goal.str());
  for (const ObstacleClearance& c : m.clearances)
    lines.push_back("       obstacle " + std::to_string(c.obstacle) + (c.moving ? " (moving)" : "") +
                    ": min clearance " + fixed(c.min_clearance_m) + " m at t = " + fixed(c.t_s, 2) +
                    " s");
  std::ostringstream perf;
  perf << "       per frame: render " << fixed(m.mean_render_ms, 3) << " ms, detect "
       << fixed(m.mean_detect_ms, 3) << " ms, estimate " << fixed(m.mean_estimate_ms, 3) << " ms; "
       << fixed(realTimeFactor(m), 1) << "x real time (CPU)";
  lines.push_back(perf.str());
  return lines;
}

namespace {

template <typename Archive>
void describeCameraWalk(Archive& a, const CameraWalkSummary& summary) {
  using outputs::field;
  const ClosedLoopResult& m = summary.main();
  const ClosedLoopParams& params = summary.params;
  a(field("closed", summary.closed.has_value()).doc("the loop was closed (--closed-loop)"));
  a(field("frames", m.frames).nonNegative());
  a(field("replans", m.replans).nonNegative());
  a(field("max_estimation_error", m.max_estimation_error_m).nonNegative().unit("m")
        .doc("position estimate against the simulated body, over the frames"));
  a(field("mean_estimation_error", m.mean_estimation_error_m).nonNegative().unit("m"));
  a(field("max_heading_error", m.max_heading_error_rad)
        .nonNegative()
        .unit("rad")
        .doc("heading estimate against the body's yaw"));
  a(field("mean_heading_error", m.mean_heading_error_rad).nonNegative().unit("rad"));
  a(field("final_heading_error", m.final_heading_error_rad).nonNegative().unit("rad").doc("at the last frame"));
  a(field("heading_source", std::string(m.heading_from_marker ? "marker" : "motion")).choices({"marker", "motion"}));
  a(field("heading_measurements", m.heading_measurements).nonNegative().doc("frames whose heading the filter took"));
  a(field("max_yaw", m.max_yaw_rad).nonNegative().unit("rad").doc("the body's largest |yaw| from its start heading"));
  a(field("final_yaw", m.final_yaw_rad).unit("rad").doc("the body's yaw from its start heading, at the end"));
  a(field("open_loop_final_heading_error", summary.open.final_heading_error_rad).nonNegative().unit("rad"));
  a(field("final_distance", m.final_distance_m).nonNegative().unit("m"));
  a(field("reached", m.reached));
  a(field("open_loop_final_distance", summary.open.final_distance_m).nonNegative().unit("m"));
  a(field("missed_frames", m.missed).nonNegative());
  a(field("rejected_measurements", m.rejected).nonNegative());
  a(outputs::list("clearances", m.clearances, [](auto& c, const ObstacleClearance& o) {
    c(field("obstacle", o.obstacle).nonNegative().doc("index in the scenario"));
    c(field("moving", o.moving));
    c(field("min_clearance", o.min_clearance_m).unit("m").doc("smallest |CoM - centre(t)| - radius over the walk"));
    c(field("t", o.t_s).nonNegative().unit("s").doc("when"));
  }));
  a(field("walk_time", m.walk_time_s).nonNegative().unit("s"));
  a(field("real_time_factor", realTimeFactor(m))
        .nullUnless(m.cpu_time_s > 0)
        .nonNegative()
        .doc("walk time / CPU time; null when no CPU time was measured"));
  a(outputs::object("frame_ms", [&](auto& f) {
    f(field("render", m.mean_render_ms).nonNegative().unit("ms"));
    f(field("detect", m.mean_detect_ms).nonNegative().unit("ms"));
    f(field("estimate", m.mean_estimate_ms).nonNegative().unit("ms"));
  }).doc("mean time per camera frame"));
  a(field("camera", summary.camera).doc("the camera file"));
  a(field("noise", params.camera.noise_sigma).nonNegative().unit("grey levels"));
  a(field("seed", params.camera.seed));
  a(field("frame_rate", params.frame_rate_hz).positive().unit("Hz"));
  a(field("replan_every", params.replan_every).in(1, 1e9).doc("crab steps per segment"));
}

}  // namespace

json CameraWalkSummary::toJson() const {
  return io::outputJson([&](auto& a) { describeCameraWalk(a, *this); });
}

io::OutputSection CameraWalkSummary::outputSection() {
  const CameraWalkSummary summary;
  return io::outputSection("walk --camera C.yaml [--closed-loop] (docs/commands/physics.md)",
                           [&](io::OutputSchema& a) { describeCameraWalk(a, summary); });
}

CameraWalkSummary walkWithCamera(const RobotDescription& robot, const physics::PhysicsParams& physics,
                                 const Scenario& scenario, const std::string& camera,
                                 const std::string& palette, const ClosedLoopParams& params,
                                 bool animate, const std::string& stream_dir) {
  const vision::CameraModel model = vision::loadCamera(camera);
  const vision::Palette colours = palette.empty() ? vision::defaultPalette() : vision::loadPalette(palette);
  CameraWalkSummary s;
  s.robot = physics::physicsRobot(robot, physics);
  s.goal_W = scenario.goal_W;
  s.cycle_time_s = robot.gait.cycle_time_s;
  s.camera = camera;
  s.params = params;
  // An animation frame every fifth of a second of camera frames.
  const int every = animate ? std::max(1, static_cast<int>(std::lround(params.frame_rate_hz / 5.0))) : 0;
  const bool closed = params.closed;
  const auto run = [&](bool close) {
    ClosedLoopParams p = params;
    p.closed = close;
    p.animation_every = close || !closed ? every : 0;
    if (p.animation_every > 0) {
      s.animation = std::make_shared<StreamedAnimation>(kAnimationFps, stream_dir);
      p.animation_sink = [video = s.animation](const cv::Mat& frame) { video->add(frame); };
    }
    const auto t0 = std::chrono::steady_clock::now();
    ClosedLoopResult r = runScenarioLoop(robot, physics, scenario, model, colours, p);
    s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  s.open = run(false);
  if (closed) s.closed = run(true);
  return s;
}

std::string estimatesCsv(const ClosedLoopResult& r) {
  constexpr int kDigits = 9;
  io::CsvWriter csv({"t", "true_x", "true_y", "estimate_x", "estimate_y", "true_heading",
                     "estimate_heading", "seen"});
  for (const EstimateSample& e : r.estimates) {
    csv.number(e.t_s, kDigits).number(e.true_W_m.x(), kDigits).number(e.true_W_m.y(), kDigits);
    csv.number(e.estimate_W_m.x(), kDigits).number(e.estimate_W_m.y(), kDigits);
    csv.number(e.true_heading_rad, kDigits).number(e.estimate_heading_rad, kDigits);
    csv.integer(e.seen ? 1 : 0).endRow();
  }
  return csv.take();
}

namespace {

// MuJoCo's RGB frames into vision's MP4 writer, one at a time (opened at the
// first frame, whose size it takes).
class Mp4Stream final : public physics::FrameStream {
 public:
  Mp4Stream(std::string path, double fps) : path_(std::move(path)), fps_(fps) {}
  void add(const physics::RgbImage& img) override {
    const cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
    cv::cvtColor(rgb, bgr_, cv::COLOR_RGB2BGR);
    if (!writer_) writer_ = std::make_unique<vision::Mp4Writer>(path_, fps_, bgr_.size());
    writer_->write(bgr_);
  }
  std::string finish() override { return writer_ ? writer_->finish() : "no frames"; }

 private:
  std::string path_;
  double fps_;
  cv::Mat bgr_;  // the frame being converted, reused
  std::unique_ptr<vision::Mp4Writer> writer_;
};

}  // namespace

physics::FrameEncoder mp4Encoder() {
  return [](const std::string& path, double fps) -> std::unique_ptr<physics::FrameStream> {
    return std::make_unique<Mp4Stream>(path, fps);
  };
}

app::ResultFiles walkFiles(const CameraWalkSummary& summary) {
  app::ResultFiles files = physics::walkFiles(summary.physics(), mp4Encoder());
  files.texts.insert(files.texts.begin(), {{"closed_loop.csv", estimatesCsv(summary.main())},
                                           {"open_loop.csv", estimatesCsv(summary.open)}});
  files.script = physics::figuresScript(true);
  files.figures = physics::figureNames(true);
  if (summary.animation)
    files.videos.push_back({"closed_loop.mp4", "camera animation",
                            [video = summary.animation](const std::string& path) {
                              return video->moveTo(path);
                            }});
  return files;
}

}  // namespace quadtrack::loop
