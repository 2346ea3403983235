// The robot link (docs/commands/serve.md) at 1280 x 960 over ZeroMQ loopback
// TCP, each figure beside its peer in the same run:
//   Net_frame_to_commands  a camera frame sent by the robot's Port, received,
//                          decoded, through the Pilot (detect, EKF, walker) and
//                          its commands encoded and sent back; counters p50_ms
//                          and p99_ms of "frame received -> commands sent", and
//                          the p99 of each stage: decode, Pilot, encode + send;
//                          /1: the server's side under SCHED_FIFO (serve's, for
//                          a paced robot), /0 at normal priority
//   Net_command_beside_frames  a command's way from serve's link thread to
//                          sim's (src/net/socket_thread.hpp) every 5 ms while
//                          the robot sends a frame every 50 ms: counters p50_ms,
//                          p99_ms, max_ms of "posted -> taken off the robot's
//                          socket"; /0 the frames over the control connection
//                          (the one connection before), /1 over the frame
//                          connection (docs/formats.md "Connections"); over
//                          ipc:// as the paced walks; the link's threads under
//                          SCHED_FIFO when the process may, as with --realtime
//   Net_bare_round_trip    the peer: ZeroMQ alone, the same bytes out and the
//                          same command bytes back, no encoding, no Pilot
//   Net_wire_frame         the wire format's share: encode + decode of the frame
//   Net_inprocess_frame    the in-process closed loop's per-frame cost
//                          (CeilingCamera::capture: render + detect) for scale
//   Net_pacing_jitter      the robot side's 100 Hz pacing (sleep to each
//                          period's end): p99 of |period - 10 ms| in ms
//   Net_pacing_jitter_realtime  its peer: the same loop as the link's threads
//                          wait (src/net/realtime.hpp: SCHED_FIFO when the
//                          process may, an absolute clock_nanosleep); skipped
//                          without the privilege; /1: the last 0.25 ms spun
//                          on the clock (serve's sender), /0 slept
//   Net_frame_handover     handing a frame's work to another thread and its
//                          result back (the work itself nothing): /0 a thread
//                          started per frame (std::async, serve's before), /1
//                          a persistent BoundedWorker (serve's frame worker);
//                          counters p50_us, p99_us of hand-over + result back
//   Net_first_look         a fresh Pilot's first look at the arena's frame
//                          (cold, after a blank-frame warm-up, again) and its
//                          parts: detection, crab steps, gait
//   Net_log_frame          serve --log's lossless coding of one frame (the
//                          arena's, 2 grey levels of noise), the candidates
//                          side by side, CPU of all the process's threads:
//                          /0 FFV1 (the log's coding before), /1 HuffYUV
//                          (serve's), /2 PNG at zlib level 1 (OpenCV's
//                          imencode), /3 the raw pixels to a file; counter
//                          MB_per_frame
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <memory>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>
#include <vector>

#include "quadtrack/io/config.hpp"
#include "quadtrack/loop/ceiling_camera.hpp"
#include "quadtrack/loop/segment.hpp"
#include "quadtrack/walk/walk.hpp"
#include "quadtrack/net/pilot.hpp"
#include "quadtrack/net/serve.hpp"
#include "quadtrack/net/transport.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "src/net/bounded_worker.hpp"
#include "src/net/realtime.hpp"
#include "src/net/socket_thread.hpp"

namespace {

using namespace quadtrack;
using Clock = std::chrono::steady_clock;

const std::string kCameraFile = QUADTRACK_SOURCE_DIR "/examples/config/ceiling_camera.yaml";
const std::string kRobotFile = QUADTRACK_SOURCE_DIR "/examples/config/robot_physics.yaml";
const std::string kScenarioFile = QUADTRACK_SOURCE_DIR "/examples/config/short_walk.yaml";

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())) - 1))];
}

struct LinkArena {
  vision::CameraModel camera = vision::loadCamera(kCameraFile);
  Scenario scenario = io::loadScenario(kScenarioFile);
  loop::CeilingCamera ceiling{camera, vision::defaultPalette(), scenario.obstacles, scenario.goal_W, {}, [] {
                                loop::CeilingCameraParams p;
                                p.noise_sigma = 2.0;
                                p.seed = 1;
                                return p;
                              }()};
  cv::Mat image = ceiling.render(0.0, scenario.start_W, 0.0);
  net::CameraFrameMsg frame(std::uint64_t sequence, double stamp_s) const {
    net::CameraFrameMsg f;
    f.header = net::Header{1, sequence, stamp_s};
    f.period_s = 1.0 / 30;
    f.width = static_cast<std::uint32_t>(image.cols);
    f.height = static_cast<std::uint32_t>(image.rows);
    f.pixels.assign(reinterpret_cast<const char*>(image.data), image.total() * image.elemSize());
    return f;
  }
};

std::string endpoint(int offset) { return "tcp://127.0.0.1:" + std::to_string(39000 + offset); }

void BM_Net_frame_to_commands(benchmark::State& state) {
  LinkArena arena;
  const RobotDescription d = io::loadWalkingRobot(kRobotFile);
  const net::SerialOpenCv serial_opencv;  // as serve runs the Pilot
  net::Pilot pilot(d, arena.camera, vision::defaultPalette(), net::PilotParams{});
  net::Port robot("--bind", endpoint(1));
  net::Link server("--connect", endpoint(1));
  while (!server.sendRaw(net::kHelloKind, "")) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  while (!robot.hasPeer()) robot.receive(10);
  net::Decoder decoder;
  // Arg 1: the server's side under SCHED_FIFO at the frame work's priority, as serve runs it for a paced robot.
  const bool realtime = state.range(0) == 1;
  if (realtime && !net::makeThisThreadRealtime(net::kFrameWorkPriority)) {
    state.SkipWithError("SCHED_FIFO is not allowed to this process");
    return;
  }
  std::vector<double> latency_ms, decode_ms, pilot_ms, send_ms;
  std::uint64_t sequence = 0;
  std::size_t commands = 0;
  for (auto _ : state) {
    ++sequence;
    robot.sendToLast(net::MessageKind::kCameraFrame, encode(arena.frame(sequence, (sequence - 1) / 30.0)));
    const auto r = server.receive(5000);
    const Clock::time_point received = r->arrived;
    const auto m = decoder.decode(r->kind, r->bytes);
    const auto& f = std::get<net::CameraFrameMsg>(*m);
    cv::Mat image(static_cast<int>(f.height), static_cast<int>(f.width), CV_8UC3,
                  const_cast<char*>(f.pixels.data()));
    const Clock::time_point decoded = Clock::now();
    const net::FrameOutcome o = pilot.onFrame(image, f.header.sequence, f.header.stamp_s, f.period_s);
    const Clock::time_point computed = Clock::now();
    for (const net::JointCommandMsg& c : o.commands) server.send(net::MessageKind::kJointCommand, encode(c));
    const Clock::time_point sent = Clock::now();
    latency_ms.push_back(ms(sent - received));
    decode_ms.push_back(ms(decoded - received));
    pilot_ms.push_back(ms(computed - decoded));
    send_ms.push_back(ms(sent - computed));
    for (std::size_t k = 0; k < o.commands.size(); ++k) robot.receive(5000);
    commands += o.commands.size();
  }
  state.counters["p50_ms"] = quantile(latency_ms, 0.5);
  state.counters["p99_ms"] = quantile(latency_ms, 0.99);
  state.counters["decode_p99_ms"] = quantile(decode_ms, 0.99);
  state.counters["pilot_p99_ms"] = quantile(pilot_ms, 0.99);
  state.counters["send_p99_ms"] = quantile(send_ms, 0.99);
  if (realtime) net::makeThisThreadNormal();
  state.counters["commands_per_frame"] = static_cast<double>(commands) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Net_frame_to_commands)->Unit(benchmark::kMillisecond)->Iterations(200)->Arg(0)->Arg(1);

void BM_Net_command_beside_frames(benchmark::State& state) {
  using RobotSide = net::SocketThread<net::Port>;
  using ServerSide = net::SocketThread<net::Link>;
  const bool two_connections = state.range(0) == 1;
  LinkArena arena;
  const std::string frame = encode(arena.frame(1, 0.0));
  const std::string ep = "ipc://" + (std::filesystem::temp_directory_path() /
                                     ("quadtrack-bench-" + std::to_string(::getpid()) + "-" +
                                      std::to_string(state.range(0))))
                                        .string();
  const auto fifo = [](int priority) { return net::realtimeAllowed() ? std::optional<int>(priority) : std::nullopt; };
  RobotSide robot(fifo(net::kRobotLinkPriority), net::InboxLimits{}, {}, {}, "--bind", ep);
  ServerSide server(fifo(net::kServerLinkPriority), net::InboxLimits{1000, 2}, {}, {}, "--connect", ep);
  std::optional<RobotSide> robot_frames;
  std::optional<ServerSide> server_frames;
  if (two_connections) {
    robot_frames.emplace(std::nullopt, robot.inbox(), RobotSide::BeforeWait{}, RobotSide::AfterWait{}, "--bind",
                         net::frameEndpoint("--bind", ep), net::Port::robotFrames());
    server_frames.emplace(fifo(net::kFrameWorkPriority), server.inbox(), ServerSide::BeforeWait{},
                          ServerSide::AfterWait{}, "--connect", net::frameEndpoint("--connect", ep),
                          net::Link::serverFrames());
  }
  auto hello = [](ServerSide& s, RobotSide& r) {
    while (!s.call([](net::Link& l) { return l.sendRaw(net::kHelloKind, ""); }))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    while (!r.call([](net::Port& p) { return p.hasPeer(); })) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  };
  hello(server, robot);
  if (two_connections) hello(*server_frames, *robot_frames);
  RobotSide& frames_out = two_connections ? *robot_frames : robot;
  constexpr auto kPeriod = std::chrono::milliseconds(5);
  constexpr int kCommandsPerFrame = 10;
  std::vector<double> way_ms;
  int tick = 0;
  Clock::time_point next = Clock::now();
  for (auto _ : state) {
    next += kPeriod;
    net::sleepUntil(next);
    if (tick++ % kCommandsPerFrame == 0)
      frames_out.post([&frame](net::Port& p) { p.sendToLast(net::MessageKind::kCameraFrame, std::string(frame)); });
    const Clock::time_point posted = Clock::now();
    server.post([](net::Link& l) { l.sendRaw("command", std::string(250, 'c')); });
    if (const std::optional<net::Received> r = robot.receive(1000)) way_ms.push_back(ms(r->arrived - posted));
    while (server.receive(0)) {
    }  // the frames that came: the server's main thread would take them
  }
  state.counters["p50_ms"] = quantile(way_ms, 0.5);
  state.counters["p99_ms"] = quantile(way_ms, 0.99);
  state.counters["max_ms"] = way_ms.empty() ? 0.0 : *std::max_element(way_ms.begin(), way_ms.end());
}
BENCHMARK(BM_Net_command_beside_frames)->Unit(benchmark::kMillisecond)->Iterations(200)->Arg(0)->Arg(1);

void BM_Net_bare_round_trip(benchmark::State& state) {
  LinkArena arena;
  const std::string out = encode(arena.frame(1, 0.0));
  const std::string back(4 * 250, 'c');  // about four commands' bytes
  net::Port robot("--bind", endpoint(2));
  net::Link server("--connect", endpoint(2));
  while (!server.sendRaw(net::kHelloKind, "")) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  while (!robot.hasPeer()) robot.receive(10);
  std::vector<double> trip_ms;
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    robot.sendToLast(net::MessageKind::kCameraFrame, out);
    server.receive(5000);
    server.sendRaw("command", back);
    robot.receive(5000);
    trip_ms.push_back(ms(Clock::now() - t0));
  }
  state.counters["p50_ms"] = quantile(trip_ms, 0.5);
  state.counters["p99_ms"] = quantile(trip_ms, 0.99);
  state.counters["bytes"] = static_cast<double>(out.size());
}
BENCHMARK(BM_Net_bare_round_trip)->Unit(benchmark::kMillisecond)->Iterations(200);

void BM_Net_wire_frame(benchmark::State& state) {
  LinkArena arena;
  const net::CameraFrameMsg f = arena.frame(1, 0.0);
  std::uint64_t sequence = 0;
  for (auto _ : state) {
    net::CameraFrameMsg g = f;
    g.header.sequence = ++sequence;
    net::Decoder decoder;
    const auto m = decoder.decode("frame", encode(g));
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_Net_wire_frame)->Unit(benchmark::kMillisecond);

void BM_Net_inprocess_frame(benchmark::State& state) {
  LinkArena arena;
  double t = 0.0;
  for (auto _ : state) {
    t += 1.0 / 30;
    const auto m = arena.ceiling.capture(t, arena.scenario.start_W, 0.0, arena.scenario.start_W, 0.0, {});
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_Net_inprocess_frame)->Unit(benchmark::kMillisecond);

void BM_Net_pacing_jitter(benchmark::State& state) {
  constexpr auto kPeriod = std::chrono::milliseconds(10);
  std::vector<double> jitter_ms;
  for (auto _ : state) {
    Clock::time_point next = Clock::now() + kPeriod, last = Clock::now();
    for (int k = 0; k < 100; ++k) {
      std::this_thread::sleep_until(next);
      const Clock::time_point now = Clock::now();
      jitter_ms.push_back(std::abs(ms(now - last) - 10.0));
      last = now;
      next += kPeriod;
    }
  }
  state.counters["p99_jitter_ms"] = quantile(jitter_ms, 0.99);
  state.counters["p50_jitter_ms"] = quantile(jitter_ms, 0.5);
}
BENCHMARK(BM_Net_pacing_jitter)->Unit(benchmark::kMillisecond)->Iterations(3);

// The peer of BM_Net_pacing_jitter in the same run: the loop on a thread
// under SCHED_FIFO at the server's link priority, waiting with the link's
// absolute sleep.
void BM_Net_pacing_jitter_realtime(benchmark::State& state) {
  if (!net::realtimeAllowed()) {
    state.SkipWithError("SCHED_FIFO is not allowed to this process");
    return;
  }
  const bool spin = state.range(0) == 1;
  std::vector<double> jitter_ms;
  for (auto _ : state) {
    std::thread loop([&jitter_ms, spin] {
      const auto kPeriod = std::chrono::milliseconds(10);
      net::makeThisThreadRealtime(net::kServerLinkPriority);
      Clock::time_point next = Clock::now() + kPeriod, last = Clock::now();
      for (int k = 0; k < 100; ++k) {
        if (spin)
          net::sleepThenSpinUntil(next, std::chrono::microseconds(250));
        else
          net::sleepUntil(next);
        const Clock::time_point now = Clock::now();
        jitter_ms.push_back(std::abs(ms(now - last) - 10.0));
        last = now;
        next += kPeriod;
      }
    });
    loop.join();
  }
  state.counters["p99_jitter_ms"] = quantile(jitter_ms, 0.99);
  state.counters["p50_jitter_ms"] = quantile(jitter_ms, 0.5);
}
BENCHMARK(BM_Net_pacing_jitter_realtime)->Unit(benchmark::kMillisecond)->Iterations(3)->Arg(0)->Arg(1);

void BM_Net_frame_handover(benchmark::State& state) {
  const bool persistent = state.range(0) == 1;
  net::BoundedWorker worker(1);
  std::vector<double> trip_us;
  int frame = 0;
  for (auto _ : state) {
    ++frame;
    const Clock::time_point t0 = Clock::now();
    int answer = 0;
    if (persistent) {
      auto result = std::make_shared<std::promise<int>>();
      std::future<int> f = result->get_future();
      worker.post([result, frame] { result->set_value(frame); });
      answer = f.get();
    } else {
      answer = std::async(std::launch::async, [frame] { return frame; }).get();
    }
    trip_us.push_back(1e3 * ms(Clock::now() - t0));
    benchmark::DoNotOptimize(answer);
  }
  state.counters["p50_us"] = quantile(trip_us, 0.5);
  state.counters["p99_us"] = quantile(trip_us, 0.99);
}
BENCHMARK(BM_Net_frame_handover)->Unit(benchmark::kMicrosecond)->Iterations(2000)->Arg(0)->Arg(1);

// The first look (the world's detection on the whole frame, the filter's
// start, the first plan and its commands) of a fresh Pilot on the arena's
// frame: first_ms the process's first (run it alone: --benchmark_filter=
// 'Net_first_look/0' and '/1' in processes of their own), again_ms the same
// look by a second fresh Pilot right after, and its parts timed apart:
// detect_ms the whole frame's detection, steps_ms the first segment's crab
// steps, gait_ms their gait (planGait: the leg order chosen by its planned
// stability margins, most of the look). /1: a throwaway Pilot first looks
// at a blank frame of the camera's size (nothing to find), as a warm-up.
void BM_Net_first_look(benchmark::State& state) {
  LinkArena arena;
  const RobotDescription d = io::loadWalkingRobot(kRobotFile);
  const net::SerialOpenCv serial_opencv;
  double first_ms = 0.0, again_ms = 0.0;
  for (auto _ : state) {
    if (state.range(0) == 1) {
      net::Pilot warm(d, arena.camera, vision::defaultPalette(), net::PilotParams{});
      const cv::Mat blank = cv::Mat::zeros(arena.image.size(), arena.image.type());
      benchmark::DoNotOptimize(warm.onFrame(blank, 1, 0.0, 0.1));
    }
    for (double* out : {&first_ms, &again_ms}) {
      net::Pilot pilot(d, arena.camera, vision::defaultPalette(), net::PilotParams{});
      const Clock::time_point t0 = Clock::now();
      const net::FrameOutcome o = pilot.onFrame(arena.image, 1, 0.0, 0.1);
      *out = ms(Clock::now() - t0);
      if (o.commands.empty()) state.SkipWithError("the first look gave no commands");
    }
  }
  state.counters["first_ms"] = first_ms;
  state.counters["again_ms"] = again_ms;
  // Its parts, each once more on its own: the detection on the whole frame,
  // the first segment's crab steps in the world and their gait.
  Clock::time_point t0 = Clock::now();
  const vision::DetectionResult found = vision::detectObjects(arena.image, vision::defaultPalette(), &arena.camera);
  state.counters["detect_ms"] = ms(Clock::now() - t0);
  benchmark::DoNotOptimize(found);
  Scenario w = arena.scenario;
  w.step_r_m = walkStepLength(d, w.step_r_m);
  t0 = Clock::now();
  const net::PilotParams pilot_params;
  const auto steps = loop::segmentSteps(w, pilot_params.stop_distance_m,
                                        static_cast<std::size_t>(pilot_params.replan_every));
  state.counters["steps_ms"] = ms(Clock::now() - t0);
  const WalkPlan plan =
      loop::segmentWalkPlan(steps, loop::SegmentFrame{w.start_W, 0.0}, d.robot.body.com_B_m.head<2>());
  t0 = Clock::now();
  const GaitSchedule gait = planGait(d, plan);
  state.counters["gait_ms"] = ms(Clock::now() - t0);
  benchmark::DoNotOptimize(gait);
}
BENCHMARK(BM_Net_first_look)->Unit(benchmark::kMillisecond)->Iterations(1)->Arg(0)->Arg(1);

void BM_Net_log_frame(benchmark::State& state) {
  LinkArena arena;
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("quadtrack-bench-log-" + std::to_string(::getpid()) + ".mkv");
  const int coding = static_cast<int>(state.range(0));
  cv::VideoWriter video;
  std::ofstream raw;
  if (coding <= 1) {
    const int fourcc = coding == 0 ? cv::VideoWriter::fourcc('F', 'F', 'V', '1') : cv::VideoWriter::fourcc('H', 'F', 'Y', 'U');
    if (!video.open(path.string(), fourcc, 10.0, arena.image.size())) {
      state.SkipWithError("OpenCV's VideoWriter cannot open the codec");
      return;
    }
  } else if (coding == 3) {
    raw.open(path, std::ios::binary);
  }
  const std::vector<int> png_level_1{cv::IMWRITE_PNG_COMPRESSION, 1};
  std::vector<std::uint8_t> png;
  double bytes = 0.0;
  for (auto _ : state) {
    if (coding <= 1) {
      video.write(arena.image);
    } else if (coding == 2) {
      cv::imencode(".png", arena.image, png, png_level_1);
      bytes += static_cast<double>(png.size());
    } else {
      raw.write(reinterpret_cast<const char*>(arena.image.data),
                static_cast<std::streamsize>(arena.image.total() * arena.image.elemSize()));
    }
  }
  video.release();
  raw.close();
  if (coding != 2) bytes = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
  state.counters["MB_per_frame"] = bytes / 1e6 / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Net_log_frame)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3);

}  // namespace
