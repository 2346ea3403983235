#pragma once
// `quadtrack serve` and `quadtrack replay` (docs/commands/serve.md): the
// server computer of the paper's Fig. 1. Frames come from the robot's stream
// (--connect), a video file or a V4L2 camera; each goes through the Pilot
// (pilot.hpp); its commands go to the robot, stamped with the robot time they
// hold from. Only the newest frame is processed (older ones waiting are
// dropped and counted). --log writes every frame (lossless video), estimate,
// command and event as it goes; replay runs the Pilot on a log offline and
// writes the same command file byte for byte.

#include <array>
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/net/latency.hpp"
#include "quadtrack/net/pilot.hpp"
#include "quadtrack/net/realtime_grant.hpp"
#include "quadtrack/net/wire.hpp"

namespace quadtrack::io {
struct OutputFormat;  // output_json.hpp
}  // namespace quadtrack::io

namespace quadtrack::net {

struct ServeParams {
  std::string connect;  // --connect ENDPOINT: the robot (and its camera unless video/device)
  std::string video;    // --video FILE
  std::string device;   // --camera-device /dev/videoN
  /// --camera-size W H: the image size asked of the device [px]; none: the device's own.
  std::optional<std::array<int, 2>> camera_size_px;
  /// --camera-fps: the frame rate asked of the device [Hz]; none: the device's own.
  std::optional<double> camera_fps;
  bool as_fast_as_possible = false;               // --video without pacing
  std::optional<std::string> status;   // --status ENDPOINT; none: no status publisher
  std::optional<std::string> log_dir;  // --log DIR; none: no log
  bool dry_run = false; // no robot: commands only logged
  /// --robot-timeout: a robot that sends nothing, not even a hello (which a
  /// robot busy over a frame says meanwhile), this long is lost (counted once it has
  /// answered, or its endpoint has taken a hello: a robot still starting up
  /// is waited for; and not while the server owes it the answer to a frame:
  /// a lockstep robot waits for it) [s].
  double robot_timeout_s = 5.0;
  /// --send-at-once: a paced robot too gets each frame's commands at once (it
  /// buffers them) instead of each at its due time.
  bool send_at_once = false;
  /// --realtime: ask for real time (docs/commands/serve.md "Real time"): the
  /// thread that sends the commands, ZeroMQ's I/O thread and, for a paced
  /// robot, a frame's work up to its commands under SCHED_FIFO, and the
  /// process's memory locked (mlockall). Without it they run as the process
  /// does. What was granted is ServeSummary::realtime.
  bool realtime = false;
  PilotParams pilot;

  /// The settings serve's flags give that have a description (the rest are
  /// the endpoints, the sources and the files).
  template <typename Archive>
  static void Describe(Archive& a) {
    a(fields::field("realtime", &ServeParams::realtime).optional().flag("--realtime")
          .doc("ask for real time: the command sender, ZeroMQ's I/O thread and a paced robot's frame work under "
               "SCHED_FIFO, the process's memory locked (mlockall); needs --connect, and root, CAP_SYS_NICE + "
               "CAP_IPC_LOCK or the rlimits (RLIMIT_RTPRIO, RLIMIT_MEMLOCK); serve --json's realtime says what was "
               "granted"));
  }
};

/// While one lives, OpenCV runs without its parallel framework: its calls run
/// on the threads that make them. runServe and runReplay hold one around the
/// pipeline: the detector's few parallel calls (the distance transform and the
/// 3 x 3 maximum of a blob split at a neck) would otherwise start TBB at their
/// first use in the process (4-7 ms on the development machine, once a walk:
/// the tail of latency_ms) and wake its workers, at normal priority while the
/// frame's work waits under SCHED_FIFO, at every later one
/// (docs/commands/serve.md "Timing"). The same functions give the same values
/// either way. OpenCV's setting is process-wide: the one before is back at
/// the end.
class SerialOpenCv {
 public:
  SerialOpenCv();
  ~SerialOpenCv();
  SerialOpenCv(const SerialOpenCv&) = delete;
  SerialOpenCv& operator=(const SerialOpenCv&) = delete;

 private:
  int threads_;
};

/// Throws ParamError naming the flag for a missing or contradictory source.
void validate(const ServeParams& params);

/// `serve --json` (docs/schemas/serve.schema.json).
struct ServeSummary {
  std::uint64_t frames = 0, frames_dropped = 0, commands = 0;
  int replans = 0;
  int redetections = 0;  // the world found again on a status client's request
  bool reached = false;
  std::optional<double> final_distance_m;  // as the camera saw it; null before the world was seen
  StopReason stopped_by = StopReason::kCameraEnded;
  LatencyStats latency;  // frame received -> its commands sent
  /// Commands handed to the link (a paced robot's: each at its due time,
  /// fewer than computed: a newer frame's replace the rest).
  std::uint64_t commands_sent = 0;
  /// A paced robot's: wall time from a command's due time (its stamp on the
  /// robot's clock less link.send_lead) to its sending; empty when no command
  /// was sent at its due time (a lockstep robot, --dry-run, a camera's clock).
  std::optional<LatencyStats> send_after_due;
  DropCounts bad_messages;
  std::uint64_t robot_restarts = 0;
  /// What --realtime got; nullopt without --realtime.
  std::optional<RealtimeGrant> realtime;
  std::string log_error;  // why --log was not complete ("" when it was)
};
/// `serve --json`, `replay --json` (docs/commands/serve.md#json).
nlohmann::json toJson(const ServeSummary& summary);
/// Their schema: docs/schemas/serve.schema.json is its `quadtrack schema serve`.
io::OutputFormat serveOutputFormat();
std::string serveReport(const ServeSummary& summary);

/// The commands whose outputs serve --log (a results folder) and replay
/// --commands (a file) write (docs/commands/outputs.md).
constexpr const char* kServeCommand = "quadtrack serve";
constexpr const char* kReplayCommand = "quadtrack replay";

/// Throws ParamError ("--connect", "--status", "--video", "--camera-device")
/// for an endpoint, file or device that cannot be used, io::InputError for a
/// --log folder that cannot be a results folder (written whole at the end).
ServeSummary runServe(const RobotDescription& description, const vision::CameraModel& camera,
                      const vision::Palette& palette, const ServeParams& params,
                      const std::atomic<bool>* interrupt = nullptr);

/// `replay DIR`: the Pilot on the log's frames; writes the commands as
/// commands_out (the log's commands.csv format), written whole at the end.
/// Throws io::InputError for a log that cannot be read or a commands_out that
/// cannot be written, is inside the log or is one of `inputs` (the files the
/// caller read: camera, robot, palette, planner).
ServeSummary runReplay(const RobotDescription& description, const vision::CameraModel& camera,
                       const vision::Palette& palette, const PilotParams& params, const std::string& log_dir,
                       const std::string& commands_out, const std::vector<io::PathArg>& inputs = {});

}  // namespace quadtrack::net
