#include "quadtrack/net/serve.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <functional>
#include <future>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/net/latency.hpp"
#include "quadtrack/net/transport.hpp"
#include "src/net/bounded_worker.hpp"
#include "src/net/frame_worker.hpp"
#include "src/net/realtime.hpp"
#include "src/net/socket_thread.hpp"
#include "src/net/summary_json.hpp"

namespace quadtrack::net {
namespace {

using Clock = std::chrono::steady_clock;
double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Frame {
  cv::Mat image;
  // A frame off the wire: the decoded message's bytes, which `image` wraps
  // (a frame is 3.7 MB at 1280 x 960, and most of a paced run's CPU went to
  // copying and faulting in its copies). Moved, never copied.
  std::string pixels;
  Frame() = default;
  Frame(Frame&&) = default;
  Frame& operator=(Frame&&) = default;
  Frame(const Frame&) = delete;
  std::uint64_t sequence = 0;
  double stamp_s = 0.0, period_s = 0.0;
  Clock::time_point received;
};

// The log (--log DIR): frames.mkv (HuffYUV, lossless, so that replay sees the
// same pixels), frames.csv, commands.csv, estimates.csv, events.csv; each
// written as the run goes.
// The log is a results folder (docs/commands/outputs.md): its files are
// streamed into the staging folder as the run goes and put in place whole
// when it ends (commit), so a killed serve leaves the earlier log as it was.
// HuffYUV, not FFV1: both lossless, but FFV1's coding took 60-130 ms a frame
// at 1280 x 960 on the development machine (more than a frame period at 10
// frames/s, so the log set serve's pace), HuffYUV's 8-10 ms, for about a
// quarter more bytes on a noisy camera's frames (docs/commands/serve.md, "The
// log's coding"). The frames (the video and frames.csv) are written on a
// thread of their own (a BoundedWorker) from copies, beside the next frame's
// work. At most kQueued frames wait for it (3.7 MB each) beside the one being
// written; a frame that finds them all waiting waits for the oldest to be
// written, so a coder slower than the frames would set serve's pace.
class Log {
 public:
  Log(const std::optional<std::string>& dir, const std::vector<io::PathArg>& inputs) {
    if (!dir) return;
    folder_ = std::make_unique<io::ResultFolder>(io::PathArg{"--log", *dir}, kServeCommand, inputs);
    dir_ = folder_->dir();
    frames_.open(io::joinPath(dir_, "frames.csv"));
    frames_ << "sequence,stamp_s,period_s\n";
    commands_.open(io::joinPath(dir_, "commands.csv"));
    estimates_.open(io::joinPath(dir_, "estimates.csv"));
    // seen, detected_x/y: this frame's detection; x, y, heading: the filter's estimate after it.
    estimates_ << "sequence,stamp_s,seen,detected_x_m,detected_y_m,x_m,y_m,heading_rad,distance_to_goal_m\n";
    events_.open(io::joinPath(dir_, "events.csv"));
    events_ << "stamp_s,event\n";
    writer_.emplace(kQueued + 1);
  }
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;
  bool on() const { return !dir_.empty(); }
  /// A copy of the frame for the writer (waiting while kQueued frames wait).
  /// After the writer failed, the frames are not written (error() says why).
  void frame(const Frame& f) {
    if (!on() || !error_.empty()) return;
    try {
      writer_->post([this, image = f.image.clone(), sequence = f.sequence, stamp_s = f.stamp_s, period_s = f.period_s] {
        writeFrame(image, sequence, stamp_s, period_s);
      });
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  void commands(const std::vector<JointCommandMsg>& cs) { writeCommands(commands_, cs); }
  void estimate(const Frame& f, const FrameOutcome& o, const Pilot& pilot) {
    if (!on()) return;
    const auto pose = pilot.pose();
    estimates_ << f.sequence << ',' << io::exactNumber(f.stamp_s) << ',' << (o.robot_seen ? 1 : 0);
    if (o.robot_seen)
      estimates_ << ',' << io::exactNumber(o.robot_W_m.x()) << ',' << io::exactNumber(o.robot_W_m.y());
    else
      estimates_ << ",,";
    if (pose)
      estimates_ << ',' << io::exactNumber((*pose)(0)) << ',' << io::exactNumber((*pose)(1)) << ','
                 << io::exactNumber((*pose)(2)) << ',' << io::exactNumber(pilot.summary().distance_to_goal_m) << '\n';
    else
      estimates_ << ",,,,\n";  // no estimate before the world was seen
  }
  void event(double stamp_s, const std::string& what) {
    if (on()) events_ << io::exactNumber(stamp_s) << ',' << what << '\n' << std::flush;
  }
  /// Read after commit().
  const std::string& error() const { return error_; }
  /// Writes the frames still waiting, closes the streams and puts the log in place.
  void commit() {
    if (!folder_) return;
    try {
      writer_->drain();
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    }
    writer_->stop();
    if (video_.isOpened()) video_.release();
    for (std::ofstream* f : {&frames_, &commands_, &estimates_, &events_}) {
      f->close();
      if (f->fail() && error_.empty()) error_ = "a log file could not be written in full";
    }
    folder_->commit();
  }

  static void writeCommands(std::ofstream& out, const std::vector<JointCommandMsg>& cs) {
    if (!out.is_open()) return;
    for (const JointCommandMsg& c : cs) {
      out << c.frame_sequence << ',' << io::exactNumber(c.header.stamp_s);
      for (double v : c.q_rad) out << ',' << io::exactNumber(v);
      for (double v : c.qdot_rad_s) out << ',' << io::exactNumber(v);
      for (bool b : c.stance) out << ',' << (b ? 1 : 0);
      out << '\n';
    }
  }

 private:
  static constexpr std::size_t kQueued = 4;
  // The writer's: the video and frames.csv, in the frames' order.
  void writeFrame(const cv::Mat& image, std::uint64_t sequence, double stamp_s, double period_s) {
    if (!video_.isOpened()) {
      const std::string path = io::joinPath(dir_, "frames.mkv");
      video_.open(path, cv::VideoWriter::fourcc('H', 'F', 'Y', 'U'), period_s > 0 ? 1.0 / period_s : 30.0,
                  image.size());
      if (!video_.isOpened()) throw std::runtime_error("OpenCV's VideoWriter cannot open " + path + " (HuffYUV)");
    }
    video_.write(image);
    frames_ << sequence << ',' << io::exactNumber(stamp_s) << ',' << io::exactNumber(period_s) << '\n';
  }

  std::unique_ptr<io::ResultFolder> folder_;
  std::string dir_, error_;  // error_ the owner's
  cv::VideoWriter video_;    // the writer's
  std::ofstream frames_;     // the writer's
  std::ofstream commands_, estimates_, events_;
  // The frames' writer, with the log. Last: it stops (its frames written) before the streams close.
  std::optional<BoundedWorker> writer_;
};

// Frames from a video file or a V4L2 device.
class CaptureSource {
 public:
  CaptureSource(const ServeParams& p) : fast_(p.as_fast_as_possible) {
    if (!p.video.empty()) {
      struct stat st {};
      // A regular file only: OpenCV would block on a FIFO and read a device
      // for ever (docs/commands/outputs.md, "Input files").
      if (::stat(p.video.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
        throw ParamError("--video", "a video file", "'" + p.video + "', which is not a regular file");
      if (::stat(p.video.c_str(), &st) != 0 || !capture_.open(p.video))
        throw ParamError("--video", "a video file OpenCV can read", "'" + p.video + "'");
      fps_ = capture_.get(cv::CAP_PROP_FPS);
      paced_ = !fast_;
    } else {
      struct stat st {};
      if (::stat(p.device.c_str(), &st) != 0)
        throw ParamError("--camera-device", "a V4L2 camera device", "'" + p.device + "', which does not exist");
      if (!capture_.open(p.device, cv::CAP_V4L2))
        throw ParamError("--camera-device", "a V4L2 camera device OpenCV can open", "'" + p.device + "'");
      if (p.camera_size_px) {
        capture_.set(cv::CAP_PROP_FRAME_WIDTH, (*p.camera_size_px)[0]);
        capture_.set(cv::CAP_PROP_FRAME_HEIGHT, (*p.camera_size_px)[1]);
      }
      if (p.camera_fps) capture_.set(cv::CAP_PROP_FPS, *p.camera_fps);
      fps_ = capture_.get(cv::CAP_PROP_FPS);
      live_ = true;
    }
    if (!(fps_ > 0) || !std::isfinite(fps_)) fps_ = 30.0;
    wall0_ = Clock::now();
  }
  // The next frame, or nullopt when the source has ended.
  std::optional<Frame> next() {
    Frame f;
    if (paced_) {
      const double due = static_cast<double>(index_) / fps_;
      const double wait = due - std::chrono::duration<double>(Clock::now() - wall0_).count();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    }
    if (!capture_.read(f.image) || f.image.empty()) return std::nullopt;
    f.sequence = ++index_;
    f.period_s = 1.0 / fps_;
    f.stamp_s = live_ ? std::chrono::duration<double>(Clock::now() - wall0_).count()
                      : static_cast<double>(index_ - 1) / fps_;
    f.received = Clock::now();
    return f;
  }

 private:
  cv::VideoCapture capture_;
  double fps_ = 30.0;
  bool fast_ = false, paced_ = false, live_ = false;
  std::uint64_t index_ = 0;
  Clock::time_point wall0_;
};

// The server's end of the robot link: a Link on a thread of its own
// (src/net/socket_thread.hpp), which takes what the robot sends off the socket
// as it arrives and sends the commands, at once or each at its due time. It
// waits for a due time on the clock (an absolute clock_nanosleep), not in the
// socket's poll, whose timeout is whole milliseconds; in the last 2 ms before
// one it looks at the socket every 0.25 ms, and the last 0.25 ms it spins on
// the clock (a wake-up a little late still leaves on time). So neither a
// frame's decoding on the main thread nor the frame's work on the worker
// delays a command. The robot's frames come over a connection of their own
// (docs/formats.md "Connections"), on a second thread that queues them in the
// same inbox, so that no command waits behind a frame's reading; a robot that
// sends them over the control connection (one written for the wire before
// the frame connection) is served all the same.
// Commands are numbered as they are sent: a command computed but never sent
// (replaced by a newer frame's, past its time, outside the limits) leaves no
// gap, so that the robot's commands_lost counts the ones lost on the way.
class RobotLink {
 public:
  struct Timed {
    Clock::time_point due;
    JointCommandMsg command;
  };
  /// realtime: the link's thread under SCHED_FIFO (serve --realtime).
  RobotLink(const std::string& endpoint, std::uint64_t session, bool realtime)
      : session_(session),
        thread_(realtime ? std::optional<int>(kServerLinkPriority) : std::nullopt, InboxLimits{kMaxInbox, kMaxFrames},
                [this](Link& link) { return sendDue(link); }, {}, "--connect", endpoint),
        frames_(realtime ? std::optional<int>(kFrameWorkPriority) : std::nullopt, thread_.inbox(),
                [this](Link& link) { return helloWhileSilent(link); }, {}, "--connect",
                frameEndpoint("--connect", endpoint), Link::serverFrames()) {}

  /// The next message from the robot, waiting up to timeout_ms; nullopt
  /// early after notify() (the frame's work is done).
  std::optional<Received> receive(int timeout_ms) { return thread_.receive(timeout_ms); }
  /// Frames the thread let go for a newer one before the main thread took them.
  std::uint64_t framesReplaced() { return thread_.framesReplaced(); }
  /// Why the link's thread is not under SCHED_FIFO (nullopt: it is, or was not asked to be).
  std::optional<std::string> realtimeRefused() { return thread_.realtimeRefused(); }
  void notify() { thread_.notify(); }
  /// Sends them at once, in order.
  void sendNow(std::vector<JointCommandMsg> cs) {
    thread_.post([this, cs = std::move(cs)](Link& link) {
      for (const JointCommandMsg& c : cs) sendOne(link, c);
    });
  }
  /// A paced robot's: what is scheduled from `from_stamp_s` on is replaced;
  /// of `due` (already due), those stamped after every command sent go at
  /// once (the robot has none for those ticks), the others not (it has the
  /// previous computation's: the stream stays one command a period, each at
  /// its due time); `later` each at its due time.
  void schedule(double from_stamp_s, std::vector<JointCommandMsg> due, std::vector<Timed> later) {
    thread_.post([this, from_stamp_s, due = std::move(due), later = std::move(later)](Link& link) {
      while (!schedule_.empty() && schedule_.back().command.header.stamp_s >= from_stamp_s) schedule_.pop_back();
      for (const JointCommandMsg& c : due)
        if (!last_sent_stamp_s_ || c.header.stamp_s > *last_sent_stamp_s_) sendOne(link, c);
      schedule_.insert(schedule_.end(), later.begin(), later.end());
    });
  }
  /// Forgets the schedule and what was sent (a restarted robot has another clock).
  void clearSchedule() {
    thread_.post([this](Link&) {
      schedule_.clear();
      last_sent_stamp_s_.reset();
    });
  }
  void send(MessageKind kind, std::string bytes) {
    thread_.post([kind, bytes = std::move(bytes)](Link& link) { link.send(kind, bytes); });
  }
  /// Whether ZeroMQ took it (false: no connection yet); waits for the thread.
  bool sendRaw(const std::string& kind, const std::string& bytes) {
    return thread_.call([&kind, &bytes](Link& link) { return link.sendRaw(kind, bytes); });
  }
  /// What was sent, once everything handed over has been.
  std::uint64_t sent() {
    return thread_.call([this](Link&) { return sent_; });
  }
  /// How long after their due time the scheduled commands left (stops the thread).
  const LatencyHistogram& sendAfterDue() {
    thread_.stop();
    return send_after_due_;
  }

 private:
  // Bounded as the socket's queues were: the main thread keeps only the
  // newest frame, so of the frames only the newest two wait for it (a frame
  // is 3.7 MB at 1280 x 960), and of the rest a thousand (then the oldest go).
  static constexpr std::size_t kMaxInbox = 1000, kMaxFrames = 2;
  // The frame connection's thread, before each wait: a hello every 0.25 s
  // while nothing has come over it for 0.25 s (at the start, after the robot
  // restarted, or from a robot that sends its frames over the control
  // connection), so that the robot learns where to send its frames; as the
  // main thread's hello on the control connection.
  std::optional<int> helloWhileSilent(Link& link) {
    constexpr auto kSilence = std::chrono::milliseconds(250);
    const Clock::time_point now = Clock::now();
    const std::optional<Clock::time_point> heard = link.lastReceived();
    if ((!heard || now - *heard > kSilence) && (!last_frame_hello_ || now - *last_frame_hello_ >= kSilence)) {
      link.sendRaw(kHelloKind, "");
      last_frame_hello_ = now;
    }
    return static_cast<int>(kSilence.count());
  }
  void sendOne(Link& link, JointCommandMsg c) {
    c.header.session = session_;
    c.header.sequence = sequence_ + 1;
    if (link.send(MessageKind::kJointCommand, encode(c))) {
      ++sequence_;
      ++sent_;
      last_sent_stamp_s_ = std::max(last_sent_stamp_s_.value_or(c.header.stamp_s), c.header.stamp_s);
    }  // else nothing connected: not sent, not numbered
  }
  // The thread's, before each wait on the socket: the next scheduled command
  // if it is due within 0.25 ms (nullopt: look again at once); else how long
  // the socket may be waited on.
  std::optional<int> sendDue(Link& link) {
    constexpr auto kNear = std::chrono::milliseconds(2);
    constexpr auto kLook = std::chrono::microseconds(250);
    if (schedule_.empty()) return SocketThread<Link>::kIdleWaitMs;
    const Clock::time_point due = schedule_.front().due;
    const Clock::time_point now = Clock::now();
    if (due - now <= kLook) {
      sleepThenSpinUntil(due, kLook);
      send_after_due_.add(std::max(0.0, msBetween(due, Clock::now())));
      sendOne(link, std::move(schedule_.front().command));
      schedule_.pop_front();
      return std::nullopt;
    }
    if (due - now <= kNear) {
      sleepUntil(std::min(due - kLook, now + kLook));
      return 0;
    }
    return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(due - now - kNear).count()) + 1;
  }
  const std::uint64_t session_;
  std::uint64_t sequence_ = 0, sent_ = 0;          // the thread's
  std::deque<Timed> schedule_;                    // the thread's, in stamp order
  std::optional<double> last_sent_stamp_s_;       // the thread's: the latest stamp sent (none yet)
  LatencyHistogram send_after_due_;               // the thread's
  std::optional<Clock::time_point> last_frame_hello_;  // frames_'s thread's: none sent yet
  SocketThread<Link> thread_;                     // the control connection: its thread sees the members above made
  SocketThread<Link> frames_;                     // the frame connection (its inbox thread_'s); stops first
};

// events.csv's line for a status client's redetect, at the frame it was given before.
constexpr const char* kRedetectEvent = "redetect";

// The stamps of the frames a redetect was given before (events.csv).
std::vector<double> redetectStamps(const std::string& events_csv) {
  std::istringstream in(io::readInputFile(events_csv, "a serve log's events.csv"));
  std::vector<double> stamps;
  std::string line;
  std::getline(in, line);  // header
  for (int row = 2; std::getline(in, line); ++row) {
    const std::size_t comma = line.find(',');
    if (comma == std::string::npos)
      throw io::InputError(events_csv, "line " + std::to_string(row), "stamp_s,event", "'" + line + "'");
    if (line.substr(comma + 1) != kRedetectEvent) continue;
    char* end = nullptr;
    const std::string stamp = line.substr(0, comma);
    const double t = std::strtod(stamp.c_str(), &end);
    if (stamp.empty() || *end != '\0' || !std::isfinite(t))
      throw io::InputError(events_csv, "line " + std::to_string(row), "a stamp in seconds", "'" + stamp + "'");
    stamps.push_back(t);
  }
  return stamps;
}

// The robot's clock as the server reads it off a paced robot's state messages
// (the clock when each left, and its rate): robot time = (wall - offset) x
// rate, the offset the smallest of the last few messages' (a message's delay
// on the way only ever makes the clock look behind).
class RobotClock {
 public:
  void add(Clock::time_point received, double clock_s, double rate) {
    if (rate != rate_) offsets_.clear();
    rate_ = rate;
    const double at_s = secondsOf(received);
    offsets_.emplace_back(at_s, at_s - clock_s / rate);
    while (offsets_.front().first < at_s - kWindow_s) offsets_.pop_front();
    offset_ = std::min_element(offsets_.begin(), offsets_.end(),
                               [](const auto& a, const auto& b) { return a.second < b.second; })
                  ->second;
  }
  void reset() { offsets_.clear(); }
  bool known() const { return !offsets_.empty(); }
  double now(Clock::time_point wall) const { return (secondsOf(wall) - offset_) * rate_; }
  Clock::time_point wallOf(double robot_s) const {
    return epoch_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(robot_s / rate_ + offset_));
  }

 private:
  // Seconds of messages: long enough to pass over a few late ones (a loaded
  // server reads its socket late), short enough to follow a clock that drifts.
  // A robot whose clock runs slower than it says (a sim behind real time)
  // then looks ahead, and gets its commands early: the due ones go at once.
  static constexpr double kWindow_s = 5.0;
  double secondsOf(Clock::time_point t) const { return std::chrono::duration<double>(t - epoch_).count(); }
  Clock::time_point epoch_ = Clock::now();
  std::deque<std::pair<double, double>> offsets_;  // received at [s since epoch_], offset [s]
  double offset_ = 0.0, rate_ = 1.0;
};

StatusMsg statusOf(const Pilot& pilot, std::uint64_t session, std::uint64_t sequence, double stamp_s) {
  StatusMsg s;
  s.header = Header{session, sequence, stamp_s};
  const PilotSummary& p = pilot.summary();
  s.state = pilot.ended() ? WalkState::kStopped : p.pose_known ? WalkState::kWalking : WalkState::kWaiting;
  if (const auto pose = pilot.pose()) {
    s.pose_seen = true;
    s.x_m = (*pose)(0), s.y_m = (*pose)(1), s.heading_rad = (*pose)(2);
  }
  s.distance_to_goal_m = p.distance_to_goal_m;
  s.frames = p.frames;
  s.commands = p.commands;
  s.replans = static_cast<std::uint32_t>(p.replans);
  if (pilot.ended()) s.stopped_by = stopReasonName(*pilot.ended());
  return s;
}

// The Pilot on a frame; every frame is answered (a lockstep robot waits for
// its answer): before the world is seen, with the standing command.
FrameOutcome answer(Pilot& pilot, const Frame& f) {
  FrameOutcome o = pilot.onFrame(f.image, f.sequence, f.stamp_s, f.period_s);
  if (o.commands.empty() && !pilot.ended()) {
    JointCommandMsg hold = pilot.holdCommand(f.stamp_s);
    hold.frame_sequence = f.sequence;
    o.commands.push_back(hold);
  }
  return o;
}

void finishSummary(ServeSummary& out, const Pilot& pilot, double stop_distance_m) {
  const PilotSummary& p = pilot.summary();
  out.frames = p.frames;
  out.commands = p.commands;
  out.replans = p.replans;
  out.redetections = p.redetections;
  if (p.pose_known) out.final_distance_m = p.distance_to_goal_m;
  out.stopped_by = pilot.ended() ? *pilot.ended() : StopReason::kCameraEnded;
  out.reached = out.stopped_by == StopReason::kGoal && p.pose_known && p.distance_to_goal_m <= stop_distance_m;
}

}  // namespace

void validate(const ServeParams& p) {
  const int sources = !p.video.empty() + !p.device.empty();
  if (sources > 1) throw ParamError("--video", "one of --video and --camera-device", "both");
  if (sources == 0 && p.connect.empty())
    throw ParamError("--connect", "a frame source: --connect ENDPOINT, --video FILE or --camera-device DEV", "none");
  if (p.dry_run && !p.connect.empty()) throw ParamError("--dry-run", "no robot (--connect) with --dry-run", "--connect");
  if (p.dry_run && sources == 0) throw ParamError("--dry-run", "--video or --camera-device", "neither");
  if (!p.connect.empty()) frameEndpoint("--connect", p.connect);  // the control endpoint's checks too
  if (p.status) validateEndpoint("--status", *p.status);
  if (p.camera_size_px) {
    const auto [w, h] = *p.camera_size_px;
    if (w < 1 || h < 1 || static_cast<std::int64_t>(w) * h > vision::kMaxCameraPixels)
      throw ParamError("--camera-size",
                       "a width and height of at least 1 px, " + std::to_string(vision::kMaxCameraPixels) +
                           " pixels at most",
                       std::to_string(w) + " " + std::to_string(h));
  }
  if (p.camera_fps) requirePositive("--camera-fps", *p.camera_fps);
  requirePositive("--robot-timeout", p.robot_timeout_s);
  if (p.realtime && p.connect.empty())
    throw ParamError("realtime", "a robot (--connect): real time is asked for the thread that sends its commands",
                     "no --connect");
}

SerialOpenCv::SerialOpenCv() : threads_(cv::getNumThreads()) { cv::setNumThreads(0); }
SerialOpenCv::~SerialOpenCv() { cv::setNumThreads(threads_); }

ServeSummary runServe(const RobotDescription& description, const vision::CameraModel& camera,
                      const vision::Palette& palette, const ServeParams& params, const std::atomic<bool>* interrupt) {
  validate(params);
  ServeSummary out;
  // Before the first socket (ZeroMQ's I/O thread starts with it).
  setIoThreadRealtime(params.realtime);
  const std::optional<std::string> memory_lock_refused = params.realtime ? lockMemory() : std::nullopt;
  const SerialOpenCv serial_opencv;
  Pilot pilot(description, camera, palette, params.pilot);
  std::optional<CaptureSource> capture;
  if (!params.video.empty() || !params.device.empty()) capture.emplace(params);
  const std::uint64_t session = newSession();
  std::optional<RobotLink> robot;
  // The robot's frames, their copies on the way (ZeroMQ's, the link thread's,
  // the decoded one, the one worked on), the inbox's and the log's four
  // waiting copies: their memory ready.
  constexpr int kFramesInFlight = 12;
  if (!params.connect.empty()) {
    keepFrameMemory(static_cast<std::size_t>(camera.width_px) * static_cast<std::size_t>(camera.height_px) * 3,
                    kFramesInFlight);
    robot.emplace(params.connect, session, params.realtime);
    if (params.realtime) out.realtime = RealtimeGrant::of(robot->realtimeRefused(), memory_lock_refused);
  }
  std::optional<Port> status;
  if (params.status) status.emplace("--status", *params.status);
  DecoderLimits limits;
  limits.legs = description.robot.legs.size();
  Decoder robot_decoder(limits), status_decoder;
  Log log(params.log_dir, {{"--video", params.video}});
  LatencyHistogram latency;
  std::uint64_t status_sequence = 0, stop_sequence = 0;
  // The robot's silence is counted from its last message of any kind (a
  // robot busy over a frame says hello meanwhile), or from when its endpoint
  // first took a hello (ZeroMQ's immediate mode: a robot that has not bound
  // yet takes none), so that a robot still starting is waited for.
  bool contact = false;
  Clock::time_point last_robot = Clock::now(), last_hello = Clock::now() - std::chrono::hours(1);
  Clock::time_point owed_at = Clock::now();  // the last time the server owed the robot an answer
  double last_stamp = 0.0;
  std::uint64_t restarts = 0;
  bool redetect_asked = false;  // by a status client, for the next frame
  // A frame's work (the Pilot, then the log's video) runs on the frame
  // worker's thread (one for the run, below), so that this one takes the
  // robot's messages meanwhile (the link's thread sends the commands); the
  // Pilot is touched here only once the frame's outcome is in, and a new
  // frame's work starts once the video has its frame. What asks the walk to
  // end, or the Pilot to resume, while it is waits for it.
  std::optional<Frame> frame, working;
  std::future<FrameOutcome> outcome;  // the frame's commands
  std::future<void> work;             // the whole of the frame's work
  bool outcome_taken = false;
  bool main_realtime = false;  // this thread under SCHED_FIFO (--realtime) for a paced robot
  std::optional<StopReason> end_asked;
  bool resume_asked = false;
  // A paced robot's (frames from the robot, its state with a clock): the
  // link's thread sends each command at its due time by the robot's clock.
  RobotClock robot_clock;
  const double lead_s = params.pilot.link.send_lead_s;

  auto sendCommands = [&](const std::vector<JointCommandMsg>& cs) {
    if (!robot || params.dry_run || cs.empty()) return;
    if (capture || params.send_at_once || !robot_clock.known()) {
      robot->sendNow(cs);  // lockstep (or a camera's clock): all at once
      return;
    }
    // A newer computation replaces what was scheduled from its first stamp
    // on; of its commands already due (the ticks since the frame was taken)
    // the link sends those the robot has none for (RobotLink::schedule).
    const double now_s = robot_clock.now(Clock::now()) + lead_s;
    std::vector<JointCommandMsg> now;
    std::vector<RobotLink::Timed> later;
    for (const JointCommandMsg& c : cs)
      if (c.header.stamp_s <= now_s)
        now.push_back(c);
      else
        later.push_back({robot_clock.wallOf(c.header.stamp_s - lead_s), c});
    robot->schedule(cs.front().header.stamp_s, std::move(now), std::move(later));
  };
  auto publishStatus = [&]() {
    if (status) status->sendToAll(MessageKind::kStatus, encode(statusOf(pilot, session, ++status_sequence, last_stamp)));
  };

  auto finishFrame = [&](const Frame& f, const FrameOutcome& o) {
    if (!resume_asked) sendCommands(o.commands);  // a robot restarted meanwhile has another clock
    latency.add(msBetween(f.received, Clock::now()));
    log.commands(o.commands);
    log.estimate(f, o, pilot);
    if (o.world_redetected) log.event(f.stamp_s, "world_redetected");
    if (o.replanned) log.event(f.stamp_s, "plan");
    publishStatus();
  };
  auto askEnd = [&](StopReason r) {
    if (!end_asked) end_asked = r;
  };
  // Made once, after everything its work touches (it ends first).
  std::optional<FrameWorker<FrameOutcome>> frame_worker;
  if (robot)
    frame_worker.emplace(params.realtime, [&] { return answer(pilot, *working); },
                         log.on() ? std::function<void()>([&] { log.frame(*working); }) : nullptr,
                         [&] { robot->notify(); });

  for (;;) {
    if (interrupt && interrupt->load()) askEnd(StopReason::kSignal);
    if (status)
      while (const auto r = status->receive(0)) {
        const auto m = status_decoder.decode(r->kind, r->bytes);
        if (m && std::holds_alternative<StopMsg>(*m)) askEnd(StopReason::kStop);
        if (m && std::holds_alternative<RedetectMsg>(*m)) redetect_asked = true;
      }
    if (working && !outcome_taken && outcome.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      finishFrame(*working, outcome.get());
      outcome_taken = true;
    }
    if (working && outcome_taken && work.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      work.get();
      working.reset();
    }
    if (!working) {
      if (resume_asked) {
        pilot.resume();
        resume_asked = false;
      }
      if (end_asked) pilot.end(*end_asked);
      if (pilot.ended()) break;
    }
    if (robot) {
      // Everything that has arrived; of the frames only the newest is kept.
      // The worker's outcome, and the end of its work, wake this wait (RobotLink::notify).
      int wait_ms = capture ? 0 : 20;
      while (auto r = robot->receive(wait_ms)) {
        wait_ms = 0;
        if (r->kind == kHelloKind) {  // the robot is there (busy: it has nothing else to say)
          last_robot = r->arrived;
          contact = true;
          continue;
        }
        std::optional<Message> m = robot_decoder.decode(r->kind, r->bytes);
        if (!m) continue;
        last_robot = r->arrived;
        contact = true;
        if (robot_decoder.restarts() != restarts) {
          restarts = robot_decoder.restarts();
          resume_asked = true;
          robot_clock.reset();
          robot->clearSchedule();
          log.event(last_stamp, "robot_restarted");
          if (frame) frame.reset();
        }
        if (const auto* st = std::get_if<RobotStateMsg>(&*m)) {
          if (st->clock_s)
            robot_clock.add(last_robot, *st->clock_s, st->clock_rate);
          else
            robot_clock.reset();  // a lockstep robot: its clock waits for the answers
        } else if (auto* f = std::get_if<CameraFrameMsg>(&*m); f && !capture) {
          if (frame) ++out.frames_dropped;
          if (f->width != static_cast<std::uint32_t>(camera.width_px) ||
              f->height != static_cast<std::uint32_t>(camera.height_px)) {
            ++out.frames_dropped;
            continue;
          }
          frame.emplace();
          frame->pixels = std::move(f->pixels);
          frame->image = cv::Mat(camera.height_px, camera.width_px, CV_8UC3, frame->pixels.data());
          frame->sequence = f->header.sequence;
          frame->stamp_s = f->header.stamp_s;
          frame->period_s = f->period_s;
          frame->received = r->arrived;  // by the link's thread: the decoding is part of the delay
        } else if (std::holds_alternative<StopMsg>(*m)) {
          askEnd(StopReason::kStop);
        }
      }
      // A paced robot waits for the commands: with --realtime this thread (a
      // frame's decoding, its hand-over to the worker, the commands' to the
      // link's thread) runs under SCHED_FIFO too when the process may, at the
      // frame's work's priority (src/net/realtime.hpp).
      const bool want_realtime = params.realtime && robot_clock.known() && !params.send_at_once && !capture;
      if (want_realtime != main_realtime) {
        main_realtime = want_realtime;
        if (want_realtime)
          makeThisThreadRealtime(kFrameWorkPriority);
        else
          makeThisThreadNormal();
      }
      const double silent_s = std::chrono::duration<double>(Clock::now() - last_robot).count();
      // While the server owes the robot an answer (a frame of its taken and
      // its commands not yet sent) the robot's silence is the server's doing:
      // a lockstep robot sends its next frame only after the answer. So a
      // server held up (a frame's work, the log's coder setting the pace) never
      // calls the robot lost; its silence counts from the last answer on.
      if (frame || (working && !outcome_taken)) owed_at = Clock::now();
      const double unanswered_silence_s =
          std::chrono::duration<double>(Clock::now() - std::max(last_robot, owed_at)).count();
      if (contact && unanswered_silence_s > params.robot_timeout_s) askEnd(StopReason::kRobotLost);
      // Say hello while the robot is silent: a robot that (re)started learns where to send.
      if ((!contact || silent_s > 0.25) && std::chrono::duration<double>(Clock::now() - last_hello).count() > 0.25) {
        if (robot->sendRaw(kHelloKind, "") && !contact) {
          contact = true;
          last_robot = Clock::now();
        }
        last_hello = Clock::now();
      }
    }
    if (working || end_asked || resume_asked) continue;
    if (capture) {
      frame = capture->next();
      if (!frame) {
        askEnd(StopReason::kCameraEnded);
        continue;
      }
      if (frame->image.cols != camera.width_px || frame->image.rows != camera.height_px)
        throw ParamError(params.video.empty() ? "--camera-device" : "--video",
                         "frames of the camera file's size " + std::to_string(camera.width_px) + "x" +
                             std::to_string(camera.height_px),
                         std::to_string(frame->image.cols) + "x" + std::to_string(frame->image.rows));
    }
    if (!frame) continue;
    last_stamp = frame->stamp_s;
    if (redetect_asked) {
      // Logged at the frame it is given before, so that replay asks at the same one.
      pilot.redetect();
      log.event(frame->stamp_s, kRedetectEvent);
      redetect_asked = false;
    }
    working = std::move(frame);
    frame.reset();
    if (capture) {
      const FrameOutcome o = answer(pilot, *working);
      log.frame(*working);
      finishFrame(*working, o);
      working.reset();
    } else {
      const std::shared_ptr<FrameWorker<FrameOutcome>::Job> job =
          frame_worker->start(robot_clock.known() && !params.send_at_once);
      outcome = job->outcome.get_future();
      work = job->done.get_future();
      outcome_taken = false;
    }
  }
  if (main_realtime) makeThisThreadNormal();  // the log's closing is no part of the link
  // The end: the robot told to stand and to stop.
  if (robot && !params.dry_run) {
    robot->clearSchedule();
    robot->sendNow({pilot.holdCommand(last_stamp)});
    StopMsg stop{Header{session, ++stop_sequence, last_stamp}, stopReasonName(*pilot.ended())};
    robot->send(MessageKind::kStop, encode(stop));
    out.commands_sent = robot->sent();
    // ZeroMQ sends in the background: give the messages their way out.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  log.event(last_stamp, std::string("stopped_by ") + stopReasonName(*pilot.ended()));
  publishStatus();
  finishSummary(out, pilot, params.pilot.stop_distance_m);
  out.latency = latency.stats();
  if (robot) {
    out.frames_dropped += robot->framesReplaced();
    if (robot->sendAfterDue().count() > 0) out.send_after_due = robot->sendAfterDue().stats();
  }
  out.bad_messages = robot_decoder.drops();
  const DropCounts& sd = status_decoder.drops();
  out.bad_messages.malformed += sd.malformed;
  out.bad_messages.oversized += sd.oversized;
  out.bad_messages.wrong_version += sd.wrong_version;
  out.bad_messages.duplicated += sd.duplicated;
  out.bad_messages.out_of_order += sd.out_of_order;
  out.robot_restarts = restarts;
  log.commit();
  out.log_error = log.error();
  return out;
}

ServeSummary runReplay(const RobotDescription& description, const vision::CameraModel& camera,
                       const vision::Palette& palette, const PilotParams& params, const std::string& log_dir,
                       const std::string& commands_out, const std::vector<io::PathArg>& inputs) {
  const std::string frames_csv = io::joinPath(log_dir, "frames.csv");
  const std::string video_path = io::joinPath(log_dir, "frames.mkv");
  std::vector<io::PathArg> read = inputs;
  read.push_back({"dir", log_dir});
  io::OutputFile commands_file({"--commands", commands_out}, kReplayCommand, read);
  std::istringstream csv(io::readInputFile(frames_csv, "a serve log's frames.csv"));
  cv::VideoCapture video;
  struct stat st {};
  if (::stat(video_path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))  // a FIFO would block OpenCV
    throw io::InputError(video_path, "", "a serve log's frames.mkv", "not a regular file");
  // events.csv after the FIFO check: a FIFO frames.mkv is refused whatever else the log lacks.
  const std::vector<double> redetects = redetectStamps(io::joinPath(log_dir, "events.csv"));
  std::size_t next_redetect = 0;  // in the log's order: a restarted robot's clock repeats stamps
  if (::stat(video_path.c_str(), &st) != 0 || !video.open(video_path))
    throw io::InputError(video_path, "", "a serve log's frames.mkv", "no readable video");
  const SerialOpenCv serial_opencv;  // as serve runs the pipeline (its answer times the same)
  Pilot pilot(description, camera, palette, params);
  std::ofstream commands(commands_file.stagingPath());
  if (!commands) throw io::InputError(commands_out, "", "a file that can be written", "cannot open it");
  std::string line;
  std::getline(csv, line);  // header
  ServeSummary out;
  LatencyHistogram latency;
  int row = 1;
  while (std::getline(csv, line) && !pilot.ended()) {
    ++row;
    Frame f;
    std::istringstream cells(line);
    char c1 = 0, c2 = 0;
    if (!(cells >> f.sequence >> c1 >> f.stamp_s >> c2 >> f.period_s) || c1 != ',' || c2 != ',')
      throw io::InputError(frames_csv, "line " + std::to_string(row), "sequence,stamp_s,period_s", "'" + line + "'");
    if (!video.read(f.image))
      throw io::InputError(video_path, "", "a frame for every row of frames.csv", "the video ends at row " + std::to_string(row));
    const Clock::time_point t0 = Clock::now();
    if (next_redetect < redetects.size() && redetects[next_redetect] == f.stamp_s) {
      pilot.redetect();
      ++next_redetect;
    }
    const FrameOutcome o = answer(pilot, f);
    Log::writeCommands(commands, o.commands);
    latency.add(msBetween(t0, Clock::now()));
  }
  commands.close();
  if (commands.fail()) throw io::InputError(commands_out, "cannot write file: a write failed");
  commands_file.commit();
  finishSummary(out, pilot, params.stop_distance_m);
  out.latency = latency.stats();
  return out;
}

namespace {

template <typename Archive>
void describeServe(Archive& a, const ServeSummary& s) {
  using outputs::field;
  using outputs::object;
  a(field("frames", s.frames));
  a(field("frames_dropped", s.frames_dropped).doc("frames received but not processed (a newer one was waiting)"));
  a(field("commands", s.commands).doc("commands computed, as commands.csv logs them"));
  a(field("replans", s.replans).nonNegative());
  a(field("redetections", s.redetections)
        .nonNegative()
        .doc("times the goal and obstacles were found again on a status client's redetect request"));
  a(field("reached", s.reached));
  a(field("final_distance", s.final_distance_m)
        .nonNegative()
        .unit("m")
        .doc("the estimated CoM's distance to the detected goal, as the camera saw it; null when the camera never "
             "showed the world"));
  a(field("stopped_by", s.stopped_by));
  a(object("latency_ms", [&](auto& l) { describeLatency(l, s.latency); })
        .unit("ms")
        .doc("frame received -> its commands sent"));
  a(object("bad_messages", [&](auto& b) { describeDrops(b, s.bad_messages); })
        .doc("messages counted and dropped (docs/formats.md#wire-format)"));
  a(field("robot_restarts", s.robot_restarts).doc("new robot sessions seen after the first"));
  a(field("commands_sent", s.commands_sent)
        .doc("commands handed to the link (a paced robot's are sent each at its due time, fewer than computed: a "
             "newer frame's replace the rest)"));
  describeRealtime(a, s.realtime, "the thread that sends the commands runs under SCHED_FIFO");
  describeLatencyOrNull(a, "send_after_due_ms", s.send_after_due,
                        "a paced robot's commands: wall time from a command's due time (its stamp on the robot's "
                        "clock less link.send_lead) to its sending; null when none was sent at its due time (a "
                        "lockstep robot, --dry-run, frames from a video or device)");
}

}  // namespace

nlohmann::json toJson(const ServeSummary& s) {
  return io::outputJson([&](auto& a) { describeServe(a, s); });
}

io::OutputFormat serveOutputFormat() {
  return {"serve", "quadtrack serve --json, quadtrack replay --json",
          "The server's summary at the end of a walk (docs/commands/serve.md#json).",
          [] { return io::OutputSchema::described([](io::OutputSchema& a) { describeServe(a, ServeSummary{}); }); }};
}

std::string serveReport(const ServeSummary& s) {
  std::ostringstream o;
  o << "serve: " << s.frames << " frames (" << s.frames_dropped << " dropped), " << s.commands << " commands, "
    << s.replans << " replans, "
    << (s.redetections > 0 ? std::to_string(s.redetections) + " redetections, " : "") << s.bad_messages.total()
    << " bad messages\n"
    << "walk: stopped by " << stopReasonName(s.stopped_by) << ", "
    << (s.final_distance_m ? formatNumber(*s.final_distance_m) + " m from the goal (camera)" : "world never seen")
    << (s.reached ? ", reached" : "") << "\n"
    << "latency: p50 " << formatNumber(s.latency.p50_ms) << " ms, p99 " << formatNumber(s.latency.p99_ms)
    << " ms, max " << formatNumber(s.latency.max_ms) << " ms (frame received -> commands sent)\n";
  if (s.realtime)
    o << "real time: " << s.realtime->text() << "\n";
  if (s.send_after_due)
    o << "commands at their due time: " << s.commands_sent << " sent, p50 " << formatNumber(s.send_after_due->p50_ms)
      << " ms, p99 " << formatNumber(s.send_after_due->p99_ms) << " ms, max " << formatNumber(s.send_after_due->max_ms)
      << " ms after it\n";
  return o.str();
}

}  // namespace quadtrack::net
