#pragma once
// `quadtrack sim`: the robot on the other end of the wire (docs/commands/serve.md).
// The MuJoCo robot of `walk --physics` (the same MJCF) stands at the
// scenario's start and takes joint commands from whoever connects to its
// endpoint; it publishes its state and its ceiling camera's frames (a
// FrameRenderer) at the camera rate, paced at `speed` times real time, or in
// lockstep (each frame waits for the server's answer, so that a run does not
// depend on the machine's load). A command holds from its stamp, its joints
// extrapolated by its rates; with no command for `watchdog` seconds the robot
// holds its posture (the last commanded joints, rates zero) until commands
// return.

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/fields.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/loop/lit_arena.hpp"
#include "quadtrack/net/frame_renderer.hpp"
#include "quadtrack/net/latency.hpp"
#include "quadtrack/net/link_config.hpp"
#include "quadtrack/net/realtime_grant.hpp"
#include "quadtrack/net/wire.hpp"
#include "quadtrack/physics/model.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/camera.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::io {
struct OutputFormat;  // output_json.hpp
}  // namespace quadtrack::io

namespace quadtrack::net {

/// sim's camera (--renderer): MuJoCo's lit arena, the ceiling camera the robot
/// side has, or the vision renderer (a fraction of the cost, for tests and for
/// pacing at real time without a GPU; docs/commands/serve.md).
enum class SimRenderer { kMujoco, kSynthetic };
inline constexpr std::array<fields::EnumName<SimRenderer>, 2> kSimRendererNames{{
    {SimRenderer::kMujoco, "mujoco"}, {SimRenderer::kSynthetic, "synthetic"}}};
constexpr const auto& enumNames(SimRenderer) { return kSimRendererNames; }

/// How sim --out's camera.mp4 is coded (--out-video): MPEG-4 part 2, 4:2:0
/// (small, but its halved colour resolution moves the marker's colour edges by
/// about half a pixel, docs/commands/serve.md "Offline"), or each frame a PNG
/// in the MP4 (lossless, about 1.8 MB a frame with noise).
enum class VideoCoding { kMpeg4, kPng };
inline constexpr std::array<fields::EnumName<VideoCoding>, 2> kVideoCodingNames{{
    {VideoCoding::kMpeg4, "mpeg4"}, {VideoCoding::kPng, "png"}}};
constexpr const auto& enumNames(VideoCoding) { return kVideoCodingNames; }

struct SimParams {
  std::string bind;            // --bind ENDPOINT
  bool lockstep = false;
  double frame_rate_hz = 30.0;
  double speed = 1.0;          // times real time (paced runs)
  double duration_s = 120.0;   // simulated walk time at most [s]
  /// Lockstep: how long a frame, once sent, waits for its answer before the robot goes
  /// on holding (the server has gone) [s, wall]; long, because a loaded
  /// machine's server can take seconds, and a frame given up on is one the
  /// run then does differently.
  double lockstep_wait_s = 30.0;
  double settle_s = 0.5;       // standing before the walk's t = 0 [s]
  std::optional<std::string> out_dir;  // --out: camera.mp4 and poses.csv; none: no recording
  /// The run's input files, kept apart from out_dir (docs/commands/outputs.md).
  std::vector<io::PathArg> inputs;
  SimRenderer renderer = SimRenderer::kMujoco;  // --renderer
  /// --supersample: the lit arena's MuJoCo pixels per camera pixel (per side);
  /// its cost per frame goes with their number (docs/commands/serve.md).
  double lit_supersample = loop::LitArenaParams{}.supersample;
  VideoCoding out_video = VideoCoding::kMpeg4;  // --out-video
  /// --realtime: ask for real time (docs/commands/serve.md "Real time"): the
  /// thread that takes the commands in, ZeroMQ's I/O threads and, at --speed
  /// 1 or slower, the simulation's steps under SCHED_FIFO, and the process's
  /// memory locked (mlockall). Without it they run as the process does. What
  /// was granted is SimSummary::realtime.
  bool realtime = false;
  loop::CeilingCameraParams camera;
  LinkParams link;

  /// The settings sim's flags give; the endpoint, the folders and the link (the
  /// robot file's) are not fields.
  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = SimParams;
    a(field("frame_rate", &P::frame_rate_hz).unit("Hz").in(kMinFrameRate_Hz, kMaxFrameRate_Hz)
          .expect(kFrameRateText).optional().flag("--frame-rate")
          .doc("camera frames per simulated second"));
    a(field("speed", &P::speed).positive().optional().flag("--speed")
          .doc("simulated seconds per real second (paced runs)"));
    a(field("duration", &P::duration_s).unit("s").positive().optional().flag("--duration")
          .doc("simulated walk time at most"));
    a(field("renderer", &P::renderer).optional().flag("--renderer")
          .doc("the camera: mujoco (MuJoCo's lit arena) or synthetic (the vision renderer, far cheaper)"));
    a(field("supersample", &P::lit_supersample).optional().flag("--supersample")
          .doc("mujoco renderer: MuJoCo pixels per camera pixel (per side); range as the lit arena's"));
    a(field("out_video", &P::out_video).optional().flag("--out-video")
          .doc("--out's camera.mp4: mpeg4 (4:2:0, small) or png (lossless PNG frames)"));
    a(field("realtime", &P::realtime).optional().flag("--realtime")
          .doc("ask for real time: the link's thread, ZeroMQ's I/O threads and (at --speed 1 or slower) the steps "
               "under SCHED_FIFO, the process's memory locked (mlockall); a paced run only (not --lockstep), and "
               "root, CAP_SYS_NICE + CAP_IPC_LOCK or the rlimits (RLIMIT_RTPRIO, RLIMIT_MEMLOCK); sim --json's "
               "realtime says what was granted"));
    a(field("camera", &P::camera).optional().doc("the ceiling camera's noise and markers"));
  }
};

/// The command whose results folder sim --out writes.
constexpr const char* kSimCommand = "quadtrack sim";

/// Throws ParamError keyed by the field ("frame_rate", "speed", "duration",
/// "camera.noise", "supersample", "realtime"; the CLI names their flags) for
/// values out of their domains, and "--bind" for an endpoint that is none.
void validate(const SimParams& params);

/// What will not go as asked, one line each (empty when nothing): paced, a
/// frame period no shorter than link.watchdog (the robot would hold between
/// the server's batches); what the sim's camera will show otherwise than the
/// scenario has it: an obstacle smaller than the synthetic camera
/// draws it (loop::obstaclesDrawnLarger); in the lit arena, an obstacle of
/// radius 0 (drawn at the marker's radius) or obstacles (balls) with a palette
/// whose obstacle class is a disc. The server then plans another world than an
/// in-process walk of the same scenario (docs/commands/serve.md).
std::vector<std::string> simWarnings(const Scenario& scenario, const vision::Palette& palette,
                                     const SimParams& params);

/// Why a sim run ended (the summary's `ended_by`): the server's stop,
/// --duration of simulated time, or SIGINT/SIGTERM.
enum class SimEnd { kStop, kDuration, kSignal };
inline constexpr std::array<fields::EnumName<SimEnd>, 3> kSimEndNames{{
    {SimEnd::kStop, "stop"}, {SimEnd::kDuration, "duration"}, {SimEnd::kSignal, "signal"}}};
constexpr const auto& enumNames(SimEnd) { return kSimEndNames; }

/// `sim --json` (docs/schemas/sim.schema.json).
struct SimSummary {
  bool fell = false;
  Eigen::Vector3d final_com_W_m = Eigen::Vector3d::Zero();  // the body's CoM at the end
  double final_distance_m = 0.0;  // its floor distance to the goal (true)
  std::uint64_t frames = 0, commands_received = 0, commands_late = 0, watchdog_stops = 0;
  DropCounts bad_messages;
  double simulated_time_s = 0.0, real_time_factor = 0.0;
  SimEnd ended_by = SimEnd::kDuration;
  std::string stop_reason;  // the server's stop reason when ended_by is kStop
  std::string out_error;    // why --out's files were not written ("" when they were)
  /// Frames from which no command came (the server skipped them for a
  /// newer one, or the run ended first).
  std::uint64_t frames_unanswered = 0;
  /// Gaps in the server's command numbering: commands lost on the way.
  std::uint64_t commands_lost = 0;
  /// Wall time from a frame taken (before it is drawn: drawing, sending, the
  /// server's work and the way back) to the first command computed from it
  /// received; empty when no frame was answered.
  std::optional<LatencyStats> frame_to_command;
  /// Paced runs: |wall time between taking up two consecutive commands (one
  /// control period apart, each at the step it came due) - the period /
  /// speed|; empty in lockstep (robot time is not paced to the wall clock)
  /// or without two such commands.
  std::optional<LatencyStats> command_jitter;
  /// Paced runs: |wall time between the arrivals of two consecutive commands
  /// (numbered one after the other, stamped one control period apart) - the
  /// period / speed|: a server that sends each at its due time keeps this
  /// small; one that sends a frame's commands at once puts them microseconds
  /// apart (about a period off). Empty in lockstep or without two such commands.
  std::optional<LatencyStats> command_arrival_jitter;
  /// What --realtime got; nullopt without --realtime.
  std::optional<RealtimeGrant> realtime;
};
/// `sim --json` (docs/commands/serve.md#quadtrack-sim).
nlohmann::json toJson(const SimSummary& summary);
/// Its schema: docs/schemas/sim.schema.json is its `quadtrack schema sim`.
io::OutputFormat simOutputFormat();
std::string simReport(const SimSummary& summary);

/// Runs until the server's stop, duration_s of walk time, or `*interrupt`.
/// Throws ParamError ("--bind") when the endpoint cannot be bound.
SimSummary runSim(const RobotDescription& description, const physics::PhysicsParams& physics,
                  const Scenario& scenario, const vision::CameraModel& camera, const vision::Palette& palette,
                  const SimParams& params, FrameRenderer* renderer = nullptr,
                  const std::atomic<bool>* interrupt = nullptr);

}  // namespace quadtrack::net
