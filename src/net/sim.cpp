#include "quadtrack/net/sim.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <functional>
#include <fstream>
#include <memory>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <thread>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/net/latency.hpp"
#include "quadtrack/net/transport.hpp"
#include "quadtrack/physics/walk_replay.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/walking_robot.hpp"
#include "src/net/bounded_worker.hpp"
#include "src/net/realtime.hpp"
#include "src/net/socket_thread.hpp"
#include "src/net/summary_json.hpp"

namespace quadtrack::net {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Commands waiting for their stamp: bounded (a server far ahead is cut off).
constexpr std::size_t kMaxPending = 1000;

// --out: the camera as a video and the true poses, one row per frame, written
// as the run goes (nothing held in memory) into a results folder's staging
// folder, put in place whole when the run ends (docs/commands/outputs.md).
class Recorder {
 public:
  Recorder(const std::optional<std::string>& dir, const std::vector<io::PathArg>& inputs, double fps,
           const cv::Size& size, std::size_t legs, VideoCoding coding) {
    if (!dir) return;
    folder_ = std::make_unique<io::ResultFolder>(io::PathArg{"--out", *dir}, kSimCommand, inputs);
    video_path_ = folder_->file("camera.mp4");
    // PNG frames are an MP4 object type of their own (0x6D), which FFmpeg
    // writes under the 'mp4v' sample entry and reads back losslessly.
    const bool png = coding == VideoCoding::kPng;
    video_.open(video_path_, png ? cv::VideoWriter::fourcc('p', 'n', 'g', ' ') : cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                fps, size);
    if (!video_.isOpened())
      error_ = "OpenCV's VideoWriter cannot open " + folder_->finalFile("camera.mp4") + (png ? " (png)" : " (mp4v)");
    poses_.open(folder_->file("poses.csv"));
    // last_command_s: when the last command arrived (sim time), empty before the first.
    poses_ << "t_s,x_m,y_m,yaw_rad,com_x_m,com_y_m,com_z_m,holding,last_command_s";
    for (std::size_t i = 0; i < legs; ++i)
      for (int j = 1; j <= 3; ++j) poses_ << ",q" << i << '_' << j << "_rad";
    poses_ << '\n';
    poses_.precision(17);
  }
  void frame(double t_s, const cv::Mat& image, const physics::SimState& s, bool holding,
             std::optional<double> last_command_s) {
    if (!poses_.is_open()) return;
    if (video_.isOpened()) video_.write(image);
    poses_ << t_s << ',' << s.p_WB_m.x() << ',' << s.p_WB_m.y() << ',' << s.yaw_rad() << ',' << s.com_body_W_m.x()
           << ',' << s.com_body_W_m.y() << ',' << s.com_body_W_m.z() << ',' << (holding ? 1 : 0) << ',';
    if (last_command_s) poses_ << *last_command_s;
    for (const Eigen::Vector3d& q : s.q_rad) poses_ << ',' << q(0) << ',' << q(1) << ',' << q(2);
    poses_ << '\n' << std::flush;
  }
  const std::string& error() const { return error_; }
  /// Closes the streams and puts the folder in place.
  void commit() {
    if (!folder_) return;
    if (video_.isOpened()) video_.release();
    poses_.close();
    if (poses_.fail() && error_.empty()) error_ = "poses.csv could not be written in full";
    folder_->commit();
  }

 private:
  std::unique_ptr<io::ResultFolder> folder_;
  std::string video_path_, error_;
  cv::VideoWriter video_;
  std::ofstream poses_;
};

// The robot's end of the link: the bound Ports on threads of their own
// (src/net/socket_thread.hpp), which take what the server sends off the
// sockets as it arrives, whatever the simulation is doing (a step, the pacing
// sleep, a frame being drawn), for the simulation to take between two steps;
// the state leaves from the control connection's thread, the frames from the
// frame connection's (docs/formats.md "Connections"), or from the control
// one while no server has said hello on the frame connection (a server
// written for the wire before it). A robot's link is this: commands come at
// their own times, not at the control loop's. And it says that the robot is
// there while the robot is busy (helloWhileQuiet).
class RobotEnd {
 public:
  /// realtime: the control connection's thread under SCHED_FIFO (sim --realtime).
  RobotEnd(const std::string& endpoint, bool realtime)
      : control_(realtime ? std::optional<int>(kRobotLinkPriority) : std::nullopt, InboxLimits{kMaxInbox, 0},
                 helloWhileQuiet, [this](Port& port) { has_peer_ = port.hasPeer(); }, "--bind", endpoint),
        frames_(std::nullopt, control_.inbox(), {}, [this](Port& port) { has_frame_peer_ = port.hasPeer(); },
                "--bind", frameEndpoint("--bind", endpoint), Port::robotFrames()) {}

  /// The next message that has arrived, waiting up to timeout_ms for one.
  std::optional<Received> receive(int timeout_ms) { return control_.receive(timeout_ms); }
  /// Why the control connection's thread is not under SCHED_FIFO (nullopt: it is, or was not asked to be).
  std::optional<std::string> realtimeRefused() { return control_.realtimeRefused(); }
  void sendToLast(MessageKind kind, std::string bytes) {
    // Handed to ZeroMQ without a copy (a camera frame is 3.7 MB).
    SocketThread<Port>& thread = kind == MessageKind::kCameraFrame && has_frame_peer_ ? frames_ : control_;
    thread.post([kind, bytes = std::move(bytes)](Port& port) mutable { port.sendToLast(kind, std::move(bytes)); });
  }
  bool hasPeer() const { return has_peer_; }

 private:
  // The control connection's thread, before each wait: a hello to the server
  // once nothing has gone to it for 0.25 s (a frame drawn or recorded for
  // longer, a lockstep robot waiting for its answer), so that a robot busy is
  // not taken for one lost: the server's --robot-timeout counts from the
  // robot's last message of any kind (docs/commands/serve.md "Faults").
  static std::optional<int> helloWhileQuiet(Port& port) {
    constexpr auto kQuiet = std::chrono::milliseconds(250);
    const std::optional<Clock::time_point> sent = port.lastSent();
    if (port.hasPeer() && (!sent || Clock::now() - *sent >= kQuiet)) port.helloToLast();
    return SocketThread<Port>::kIdleWaitMs;
  }
  // More than the socket's own queue (Port::robotSide): the simulation takes
  // them every step, so this fills only if it stalls; then the oldest go
  // (the server's numbering shows them as commands_lost).
  static constexpr std::size_t kMaxInbox = 2000;
  std::atomic<bool> has_peer_{false};        // control_'s Port's, after each wait
  std::atomic<bool> has_frame_peer_{false};  // frames_'s Port's, after each wait
  SocketThread<Port> control_;               // its thread sees the members above made
  SocketThread<Port> frames_;                // its inbox control_'s; stops first
};

// The sim's camera on a thread of its own (a BoundedWorker of one task): each
// frame is drawn, recorded and sent there, from the state taken at its
// instant, while the simulation steps on. Drawn in the loop (a few
// milliseconds a frame with the synthetic camera, 0.2-0.8 s of CPU with the
// lit arena) it stalled the steps, and the commands taken up at them
// (command_jitter_ms p99 7-10 ms). One frame at a time: the loop waits for the
// frame before (wait()) at the next frame's instant, so a camera slower than
// its frame rate holds the simulation back as it did. The renderer is made,
// used and destroyed on the thread (the lit arena's EGL context is current on
// the thread that made it); ParamError from making it is the constructor's.
class CameraThread {
 public:
  using Make = std::function<std::unique_ptr<FrameRenderer>()>;
  /// `given` (not owned) or, when null, what `make` makes.
  CameraThread(FrameRenderer* given, const Make& make) : renderer_(given) {
    if (renderer_) return;
    worker_.post([this, &make] { renderer_ = (own_ = make()).get(); });
    try {
      worker_.drain();
    } catch (...) {
      worker_.stop();
      throw;
    }
  }
  ~CameraThread() { stop(); }
  CameraThread(const CameraThread&) = delete;
  CameraThread& operator=(const CameraThread&) = delete;
  /// Ends the thread once the frame in hand is done (what it threw is dropped).
  void stop() {
    if (stopped_) return;
    stopped_ = true;
    try {
      worker_.drain();
    } catch (...) {
    }
    worker_.post([this] { own_.reset(); });  // on the thread, as it was made
    worker_.stop();
  }

  /// Hands `draw` over once the frame before is done; rethrows what that one threw.
  void draw(std::function<void(FrameRenderer&)> task) {
    worker_.post([this, task = std::move(task)] { task(*renderer_); });
  }
  /// Waits for the frame in hand; rethrows what it threw.
  void wait() { worker_.drain(); }

 private:
  FrameRenderer* renderer_;               // the thread's once made
  std::unique_ptr<FrameRenderer> own_;    // the thread's
  bool stopped_ = false;
  BoundedWorker worker_{1};  // last: its thread sees the members above made
};

}  // namespace

void validate(const SimParams& p) {
  fields::validate(p, "");
  validate(p.link);
  frameEndpoint("--bind", p.bind);  // the control endpoint's checks too
  if (p.realtime && p.lockstep)
    throw ParamError(fields::keyOf(&SimParams::realtime),
                     "a paced run: real time is asked for a robot whose clock is the wall clock's", "--lockstep");
  // The range is the lit arena's own declaration (loop::LitArenaParams).
  loop::LitArenaParams lit;
  lit.supersample = p.lit_supersample;
  try {
    loop::validate(lit);
  } catch (const ParamError& e) {
    throw ParamError(fields::keyOf(&SimParams::lit_supersample), e.expected(), e.found());
  }
}

namespace {
// The server answers each frame with one batch of commands: paced, a batch
// comes a frame period after the last one plus however much later its frame
// was answered, so a frame period of a watchdog or more holds the robot at
// almost every frame (lockstep waits for each batch at the frame's instant).
std::vector<std::string> pacingWarnings(const SimParams& params) {
  const double period_s = 1.0 / params.frame_rate_hz;
  if (params.lockstep || period_s < params.link.watchdog_s) return {};
  return {"a frame every " + formatNumber(period_s) + " s is no sooner than the robot file's link.watchdog (" +
          formatNumber(params.link.watchdog_s) +
          " s): a server that sends a frame's commands at once (serve --send-at-once) leaves the robot holding "
          "whenever a batch comes later than the last one did (give --frame-rate above " + formatNumber(1.0 / params.link.watchdog_s) + " Hz)"};
}
}  // namespace

std::vector<std::string> simWarnings(const Scenario& scenario, const vision::Palette& palette,
                                     const SimParams& params) {
  std::vector<std::string> lines = pacingWarnings(params);
  if (params.renderer != SimRenderer::kMujoco) {
    for (std::string& l : loop::obstaclesDrawnLarger(scenario.obstacles, params.camera)) lines.push_back(std::move(l));
    return lines;
  }
  for (const vision::ColorClass& c : palette.classes)
    if (c.role == vision::Role::kObstacle && c.shape != vision::ObjectShape::kBall && !scenario.obstacles.empty())
      lines.push_back("the lit arena draws obstacles as balls, and the palette's obstacle class '" + c.name +
                      "' is a disc: a detector places each a radius or more beyond where it lies (give sim and "
                      "serve a palette with 'shape: ball' for it)");
  for (std::size_t i = 0; i < scenario.obstacles.size(); ++i)
    if (!(scenario.obstacles[i].radius_m > 0.0))
      lines.push_back("obstacles[" + std::to_string(i) + "] has radius 0 m; the lit arena draws it with radius " +
                      formatNumber(params.camera.robot_marker_radius_m) +
                      " m (the marker's), so a detector sees (and serve plans around) that disc");
  return lines;
}

SimSummary runSim(const RobotDescription& description, const physics::PhysicsParams& physics_params,
                  const Scenario& scenario, const vision::CameraModel& camera, const vision::Palette& palette,
                  const SimParams& params, FrameRenderer* renderer, const std::atomic<bool>* interrupt) {
  validate(params);
  CameraThread camera_thread(renderer, [&] {
    return params.renderer == SimRenderer::kMujoco
               ? mujocoRenderer(camera, palette, scenario, params.camera, params.lit_supersample)
               : syntheticRenderer(camera, palette, scenario, params.camera);
  });
  const physics::PhysicsRobot robot = physics::physicsRobot(description, physics_params);
  physics::Simulation sim(robot);
  std::vector<Eigen::Vector3d> home;
  for (const physics::PhysicsLeg& leg : robot.legs) home.push_back(leg.leg.home_rad);
  sim.reset(scenario.start_W, 0.0, home);
  sim.advanceTo(params.settle_s);
  const double t0 = sim.time();
  const std::size_t legs = robot.legs.size();

  // A frame drawn, its message, its encoding and ZeroMQ's copy: their memory ready.
  constexpr int kFramesInFlight = 8;
  keepFrameMemory(static_cast<std::size_t>(camera.width_px) * static_cast<std::size_t>(camera.height_px) * 3,
                  kFramesInFlight);
  // Before the first socket (ZeroMQ's I/O threads start with it).
  setIoThreadRealtime(params.realtime);
  const std::optional<std::string> memory_lock_refused = params.realtime ? lockMemory() : std::nullopt;
  RobotEnd port(params.bind, params.realtime);
  DecoderLimits limits;
  limits.legs = legs;
  Decoder decoder(limits);
  Recorder recorder(params.out_dir, params.inputs, params.frame_rate_hz,
                    cv::Size(camera.width_px, camera.height_px), legs, params.out_video);
  // A frame in hand sends through the port and writes to the recorder: on
  // every way out of here it is done before they go.
  struct CameraStopsFirst {
    CameraThread& camera;
    ~CameraStopsFirst() { camera.stop(); }
  } camera_stops_first{camera_thread};

  SimSummary out;
  if (params.realtime) out.realtime = RealtimeGrant::of(port.realtimeRefused(), memory_lock_refused);
  std::optional<SimEnd> ended;  // none while the run goes on
  const std::uint64_t session = newSession();
  std::uint64_t frame_sequence = 0;  // the frame and state streams' sequence
  const double dt = description.controller.dt_s;
  const double frame_dt = 1.0 / params.frame_rate_hz;
  const double control_dt = 1.0 / params.link.control_rate_hz;
  std::deque<JointCommandMsg> pending;
  std::optional<JointCommandMsg> current;
  // The link as the robot sees it: when each of the last frames was taken
  // (a ring: the server answers frames a few late at most, or skips them),
  // the command stream's numbering (a gap is commands lost on the way), the
  // wall time of the last command taken up (its period's jitter).
  constexpr std::size_t kSentRing = 16;
  std::vector<std::pair<std::uint64_t, Clock::time_point>> sent(kSentRing, {0, Clock::time_point()});
  std::uint64_t frames_answered = 0, command_session = 0, command_sequence = 0;
  bool any_command = false;
  LatencyHistogram answer_ms, jitter_ms, arrival_jitter_ms;
  std::optional<std::pair<double, Clock::time_point>> last_taken;  // stamp, wall
  std::optional<std::pair<double, Clock::time_point>> last_arrival;  // stamp, wall
  double last_command_t = -1e300;  // sim time of the last command received
  bool holding = true, answered = false;
  std::vector<Eigen::Vector3d> hold_q = home, q(legs), qdot(legs, Eigen::Vector3d::Zero());
  const Clock::time_point wall0 = Clock::now();
  double t = 0.0, next_frame = 0.0;

  auto handle = [&](const Received& r) {
    const std::optional<Message> m = decoder.decode(r.kind, r.bytes);
    if (!m) return;
    if (const auto* c = std::get_if<JointCommandMsg>(&*m)) {
      ++out.commands_received;
      last_command_t = t;
      const Clock::time_point now = r.arrived;  // taken off the socket by the link's thread
      const bool next_in_stream =
          any_command && c->header.session == command_session && c->header.sequence == command_sequence + 1;
      if (any_command && c->header.session == command_session && c->header.sequence > command_sequence + 1)
        out.commands_lost += c->header.sequence - command_sequence - 1;
      if (!params.lockstep && next_in_stream && last_arrival &&
          std::abs(c->header.stamp_s - last_arrival->first - control_dt) < 1e-6 * control_dt)
        arrival_jitter_ms.add(std::abs(std::chrono::duration<double, std::milli>(now - last_arrival->second).count() -
                                       1e3 * control_dt / params.speed));
      last_arrival = std::make_pair(c->header.stamp_s, now);
      any_command = true;
      command_session = c->header.session;
      command_sequence = c->header.sequence;
      // The first command computed from a frame answers it (a server that
      // sends at due times sends the rest later, or replaces them).
      auto& slot = sent[c->frame_sequence % kSentRing];
      if (slot.first == c->frame_sequence && c->frame_sequence != 0) {
        answer_ms.add(std::chrono::duration<double, std::milli>(now - slot.second).count());
        ++frames_answered;
        slot.first = 0;  // answered once
      }
      if (c->header.stamp_s < t - control_dt) ++out.commands_late;
      if (c->frame_sequence == frame_sequence && c->last_for_frame) answered = true;
      // A newer computation replaces what was pending from the stamp on.
      while (!pending.empty() && pending.back().header.stamp_s >= c->header.stamp_s) pending.pop_back();
      if (pending.size() < kMaxPending) pending.push_back(*c);
    } else if (const auto* s = std::get_if<StopMsg>(&*m)) {
      ended = SimEnd::kStop;
      out.stop_reason = s->reason;
    }
  };
  auto drain = [&](int timeout_ms) {
    while (const std::optional<Received> r = port.receive(timeout_ms)) {
      handle(*r);
      timeout_ms = 0;
    }
  };

  // With --realtime a paced robot's steps (its physics, the commands taken up
  // at each) run under SCHED_FIFO when the process may (src/net/realtime.hpp),
  // so that the machine's other work does not delay them; only at real time
  // or slower: faster than real time is a test's or a soak's, whose steps
  // never wait and would hold a core.
  const bool step_realtime = params.realtime && params.speed <= 1.0 && makeThisThreadRealtime(kSimStepPriority);
  // Lockstep: nothing happens before the server is there (its hello).
  while (params.lockstep && !port.hasPeer() && !(interrupt && interrupt->load())) drain(50);
  while (!ended) {
    if (interrupt && interrupt->load()) {
      ended = SimEnd::kSignal;
      break;
    }
    if (t >= params.duration_s - 1e-12) {
      ended = SimEnd::kDuration;
      break;
    }
    if (t >= next_frame - 1e-9) {
      camera_thread.wait();  // the frame before drawn and sent (a camera slower than its rate holds the sim)
      const Clock::time_point captured = Clock::now();  // the frame's instant: drawing it is part of its delay
      const physics::SimState s = sim.state();
      ++frame_sequence;
      ++out.frames;
      RobotStateMsg state;
      state.header = Header{session, frame_sequence, t};
      for (std::size_t i = 0; i < legs; ++i) {
        for (int j = 0; j < 3; ++j) {
          state.q_rad.push_back(s.q_rad[i](j));
          state.qdot_rad_s.push_back(s.qdot_rad_s[i](j));
        }
        state.contact.push_back(s.in_contact[i]);
      }
      state.holding = holding;
      if (!params.lockstep) {
        // The robot's clock as it leaves, before the frame is drawn (a camera
        // slower than its frame rate stalls the simulated clock, which then
        // catches up): the server sends
        // each command at its due time by it. It is the simulated time, not
        // the wall clock's schedule, so that a sim that falls behind real
        // time (a frame that takes longer to draw than its period) says so.
        state.clock_s = t;
        state.clock_rate = params.speed;
      }
      port.sendToLast(MessageKind::kRobotState, encode(state));
      answered = false;
      sent[frame_sequence % kSentRing] = {frame_sequence, captured};
      const std::optional<double> last_command_s = current ? std::optional<double>(last_command_t) : std::nullopt;
      camera_thread.draw([&recorder, &port, s, t, holding, last_command_s, header = Header{session, frame_sequence, t},
                          frame_dt](FrameRenderer& r) {
        const cv::Mat image = r.render(t, s);
        recorder.frame(t, image, s, holding, last_command_s);
        CameraFrameMsg frame;
        frame.header = header;
        frame.period_s = frame_dt;
        frame.width = static_cast<std::uint32_t>(image.cols);
        frame.height = static_cast<std::uint32_t>(image.rows);
        frame.pixels.assign(reinterpret_cast<const char*>(image.data), image.total() * image.elemSize());
        port.sendToLast(MessageKind::kCameraFrame, encode(frame));
      });
      next_frame = frame_sequence * frame_dt;
      if (params.lockstep) {
        // The answer is waited for from when the frame has left (drawn,
        // recorded, sent): a frame drawn or recorded slowly (the lit arena, a
        // PNG recording, on a loaded machine) does not use up the wait. The
        // link says hello meanwhile (RobotEnd).
        camera_thread.wait();
        const Clock::time_point w0 = Clock::now();
        while (!answered && !ended && secondsSince(w0) < params.lockstep_wait_s &&
               !(interrupt && interrupt->load()))
          drain(10);
      }
    }
    drain(0);
    while (!pending.empty() && pending.front().header.stamp_s <= t + 1e-9) {
      current = pending.front();
      pending.pop_front();
      // Paced, a command taken up at the step it came due, one control period
      // after the last one so taken up, comes a period / speed of wall time
      // after it. (One that came late is taken up at once: commands_late's.)
      if (current->header.stamp_s > t - dt - 1e-9) {
        const Clock::time_point now = Clock::now();
        if (!params.lockstep && last_taken &&
            std::abs(current->header.stamp_s - last_taken->first - control_dt) < 1e-6 * control_dt)
          jitter_ms.add(std::abs(std::chrono::duration<double, std::milli>(now - last_taken->second).count() -
                                 1e3 * control_dt / params.speed));
        last_taken = std::make_pair(current->header.stamp_s, now);
      }
    }
    const bool fresh = current && t - last_command_t <= params.link.watchdog_s;
    if (!fresh && !holding) {
      ++out.watchdog_stops;
      holding = true;
      for (std::size_t i = 0; i < legs; ++i) hold_q[i] = q[i];
    }
    if (fresh) holding = false;
    for (std::size_t i = 0; i < legs; ++i) {
      if (holding) {
        q[i] = hold_q[i];
        qdot[i].setZero();
      } else {
        // The command's joints extrapolated by its rates from its stamp.
        const Eigen::Vector3d cq(current->q_rad[3 * i], current->q_rad[3 * i + 1], current->q_rad[3 * i + 2]);
        const Eigen::Vector3d cqd(current->qdot_rad_s[3 * i], current->qdot_rad_s[3 * i + 1],
                                  current->qdot_rad_s[3 * i + 2]);
        const double ahead = std::min(std::max(t - current->header.stamp_s, 0.0), control_dt);
        q[i] = cq + cqd * ahead;
        qdot[i] = cqd;
      }
    }
    sim.command(q, qdot);
    t += dt;
    sim.advanceTo(t0 + t);
    const physics::SimState s = sim.state();
    if (physics::hasFallen(robot, s.p_WB_m.z(), s.roll_rad(), s.pitch_rad())) out.fell = true;
    if (!params.lockstep)
      sleepUntil(wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t / params.speed)));
  }
  if (step_realtime) makeThisThreadNormal();
  out.ended_by = *ended;  // the loop ends only once it is set
  camera_thread.wait();  // the last frame drawn, recorded and sent
  const physics::SimState s = sim.state();
  out.final_com_W_m = s.com_body_W_m;
  out.final_distance_m = (s.com_body_W_m.head<2>() - scenario.goal_W).norm();
  out.bad_messages = decoder.drops();
  out.frames_unanswered = out.frames - frames_answered;
  if (answer_ms.count() > 0) out.frame_to_command = answer_ms.stats();
  if (jitter_ms.count() > 0) out.command_jitter = jitter_ms.stats();
  if (arrival_jitter_ms.count() > 0) out.command_arrival_jitter = arrival_jitter_ms.stats();
  out.simulated_time_s = t;
  const double wall = secondsSince(wall0);
  out.real_time_factor = wall > 0 ? t / wall : 0.0;
  recorder.commit();
  out.out_error = recorder.error();
  return out;
}

namespace {
std::string statsText(const std::optional<LatencyStats>& s) {
  if (!s) return "none";
  return "p50 " + formatNumber(s->p50_ms) + " ms, p99 " + formatNumber(s->p99_ms) + " ms, max " +
         formatNumber(s->max_ms) + " ms";
}

template <typename Archive>
void describeSim(Archive& a, const SimSummary& s) {
  using outputs::field;
  a(field("fell", s.fell));
  a(field("final_com", s.final_com_W_m).unit("m").doc("the body's centre of mass at the end, W"));
  a(field("final_distance", s.final_distance_m)
        .nonNegative()
        .unit("m")
        .doc("the CoM's floor distance to the scenario's goal (true)"));
  a(field("frames", s.frames));
  a(field("commands_received", s.commands_received));
  a(field("commands_late", s.commands_late)
        .doc("commands that arrived more than one control period after their stamp"));
  a(field("watchdog_stops", s.watchdog_stops).doc("times the robot went to holding for lack of commands"));
  a(outputs::object("bad_messages", [&](auto& b) { describeDrops(b, s.bad_messages); })
        .doc("messages counted and dropped (docs/formats.md#wire-format)"));
  a(field("simulated_time", s.simulated_time_s).nonNegative().unit("s").doc("walk time simulated"));
  a(field("real_time_factor", s.real_time_factor).nonNegative().doc("simulated time / wall time"));
  a(field("ended_by", s.ended_by)
        .doc("the server's stop, --duration or a signal"));
  a(field("stop_reason", s.stop_reason)
        .nullUnless(!s.stop_reason.empty())
        .doc("the server's stop reason; null when the run did not end by a stop"));
  a(field("frames_unanswered", s.frames_unanswered)
        .doc("frames from which no command came (the server skipped them for a newer frame, or the run ended "
             "first)"));
  a(field("commands_lost", s.commands_lost)
        .doc("gaps in the server's command numbering within its session: commands lost on the way"));
  describeLatencyOrNull(a, "frame_to_command_ms", s.frame_to_command,
                        "wall time from a frame taken (before it is drawn) to the first command computed from it "
                        "received; null when no frame was answered");
  describeLatencyOrNull(a, "command_jitter_ms", s.command_jitter,
                        "paced runs: |wall time between taking up two consecutive commands one control period "
                        "apart, each at the step it came due, - the period / --speed|; null in lockstep (robot "
                        "time is not paced to the wall clock) or without two such commands");
  describeLatencyOrNull(a, "command_arrival_jitter_ms", s.command_arrival_jitter,
                        "paced runs: |wall time between the arrivals of two consecutive commands (numbered one "
                        "after the other, stamped one control period apart) - the period / --speed|: small when "
                        "the server sends each at its due time, about a period when it sends a frame's commands "
                        "at once; null in lockstep or without two such commands");
  describeRealtime(a, s.realtime, "the thread that takes the commands in runs under SCHED_FIFO");
}

}  // namespace

nlohmann::json toJson(const SimSummary& s) {
  return io::outputJson([&](auto& a) { describeSim(a, s); });
}

io::OutputFormat simOutputFormat() {
  return {"sim", "quadtrack sim --json",
          "The robot side's summary at the end of a run (docs/commands/serve.md#quadtrack-sim).",
          [] { return io::OutputSchema::described([](io::OutputSchema& a) { describeSim(a, SimSummary{}); }); }};
}

std::string simReport(const SimSummary& s) {
  std::ostringstream o;
  o << "sim: " << s.frames << " frames, " << s.commands_received << " commands (" << s.commands_late << " late), "
    << s.watchdog_stops << " watchdog stops, " << s.bad_messages.total() << " bad messages\n"
    << "robot: " << (s.fell ? "fell" : "standing") << ", CoM " << formatNumber(s.final_distance_m)
    << " m from the goal after " << formatNumber(s.simulated_time_s) << " s (" << formatNumber(s.real_time_factor)
    << "x real time), ended by " << fields::nameOf(s.ended_by) << (s.stop_reason.empty() ? "" : " (" + s.stop_reason + ")") << "\n"
    << "link: " << s.frames_unanswered << " frames unanswered, " << s.commands_lost
    << " commands lost; frame taken -> its commands in: " << statsText(s.frame_to_command)
    << "; command period jitter: " << statsText(s.command_jitter)
    << "; arrival jitter: " << statsText(s.command_arrival_jitter) << "\n";
  if (s.realtime) o << "real time: " << s.realtime->text() << "\n";
  return o.str();
}

}  // namespace quadtrack::net
