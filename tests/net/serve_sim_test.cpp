// `quadtrack sim` and `quadtrack serve` as two processes over ipc:// and
// loopback TCP (docs/commands/serve.md): walks to the goal, lockstep runs that
// give identical command logs, the faults (either side SIGKILLed, garbage on
// the wire, a video that ends, a missing camera device) and the offline
// video check. Every process is bounded: a test kills what outlives its limit.
#include <doctest/doctest.h>
#include <net_wire/wire.pb.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "quadtrack/io/config.hpp"
#include "quadtrack/net/frame_renderer.hpp"
#include "quadtrack/net/link_config.hpp"
#include "quadtrack/net/sim.hpp"
#include "quadtrack/net/transport.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "support/cli_runner.hpp"
#include "support/process.hpp"

using namespace quadtrack;

namespace {

const std::string kData = QUADTRACK_TEST_DATA_DIR;
const std::string kConfig = kData + "/../../examples/config/";
const std::string kCamera = kConfig + "ceiling_camera.yaml";
const std::string kRobot = kConfig + "robot_physics.yaml";
constexpr double kGoalTol_m = 0.02;
constexpr double kProcessLimit_s = 300;  // any one process of these tests
// 10 camera frames per second (the closed loop's default is 30): a third of
// the frames to draw, send and detect; the filter still sees the robot every
// millimetre of a walk of 1 cm/s.
const std::string kFrameRate = "10";

struct Proc {
  pid_t pid = -1;
  std::string out, err;
};

Proc start(const std::vector<std::string>& args, const std::string& name) {
  Proc p;
  p.out = test::scratchPath(name + ".out").string();
  p.err = test::scratchPath(name + ".err").string();
  p.pid = test::spawnQuadtrack(args, p.out, p.err);
  REQUIRE(p.pid > 0);
  return p;
}

// Waits for the process (killing it past the limit); its exit code, -1 when killed.
int finish(const Proc& p, double limit_s = kProcessLimit_s) {
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  while (waitpid(p.pid, &status, WNOHANG) == 0) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > limit_s) {
      kill(p.pid, SIGKILL);
      waitpid(p.pid, &status, 0);
      FAIL("process outlived its limit: " << test::slurpFile(p.err));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string ipc(const std::string& name) { return "ipc://" + test::scratchPath(name).string(); }

nlohmann::json jsonOf(const Proc& p) {
  const std::string text = test::slurpFile(p.out);
  INFO(text << test::slurpFile(p.err));
  return nlohmann::json::parse(text);
}

std::vector<std::string> simArgs(const std::string& scenario, const std::string& endpoint,
                                 const std::string& noise = "2") {
  return {"sim", "--scenario", scenario, "--camera", kCamera, "--robot", kRobot, "--bind", endpoint,
          "--noise", noise, "--seed", "1", "--frame-rate", kFrameRate, "--renderer", "synthetic", "--json"};
}

// The scenarios' planner sections are the defaults: serve needs no --planner.
std::vector<std::string> serveArgs(const std::string& endpoint) {
  return {"serve", "--connect", endpoint, "--camera", kCamera, "--robot", kRobot, "--json"};
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// While a run writes its results folder, the folder is staged beside the path
// it names and put there whole at the end (docs/commands/outputs.md): the
// staging folder while the run goes, `dir` once it is in place.
std::filesystem::path live(const std::filesystem::path& dir) {
  if (std::filesystem::exists(dir)) return dir;
  const std::string prefix = "." + dir.filename().string() + ".quadtrack-";
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir.parent_path(), ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(prefix, 0) == 0 && n != prefix + "lock" && e.is_directory(ec)) return e.path();
  }
  return dir;
}

std::size_t lines(const std::string& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

std::vector<std::vector<double>> csvRows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(cell.empty() ? NAN : std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// One walk: sim and serve, both to their end.
struct Walk {
  nlohmann::json sim, serve;
  int sim_code = -1, serve_code = -1;
};
Walk walk(const std::string& scenario, const std::string& endpoint, const std::string& name,
          const std::vector<std::string>& sim_extra, const std::vector<std::string>& serve_extra,
          const std::string& noise = "2") {
  const Proc sim = start(plus(simArgs(scenario, endpoint, noise), sim_extra), name + "_sim");
  const Proc serve = start(plus(serveArgs(endpoint), serve_extra), name + "_serve");
  Walk w;
  w.serve_code = finish(serve);
  w.sim_code = finish(sim);
  w.serve = jsonOf(serve);
  w.sim = jsonOf(sim);
  return w;
}

void checkArrived(const Walk& w) {
  INFO(w.serve.dump() << "\n" << w.sim.dump());
  CHECK(w.serve_code == 0);
  CHECK(w.sim_code == 0);
  CHECK(w.serve["stopped_by"] == "goal");
  CHECK(w.serve["reached"] == true);
  CHECK(w.sim["fell"] == false);
  CHECK(w.sim["final_distance"].get<double>() < kGoalTol_m);
  CHECK(w.sim["ended_by"] == "stop");
  CHECK(w.sim["bad_messages"]["total"] == 0);
  CHECK(w.serve["bad_messages"]["total"] == 0);
}

}  // namespace

TEST_CASE("two lockstep runs over ipc walk the short walk to within 2 cm and give identical command logs") {
  const std::string scenario = kConfig + "short_walk.yaml";
  const auto log1 = test::freshDir("net_lockstep_1"), log2 = test::freshDir("net_lockstep_2");
  // With 2 grey levels of pixel noise, which no lossless coding compresses
  // much: the log's coding of each frame then costs the most, and however long
  // the server takes over a frame (its work, the log) it is never the robot
  // that is lost (its silence counts only once the server has answered).
  const Walk a = walk(scenario, ipc("lockstep1"), "lockstep1", {"--lockstep"}, {"--log", log1.string()});
  checkArrived(a);
  const Walk b = walk(scenario, ipc("lockstep2"), "lockstep2", {"--lockstep"}, {"--log", log2.string()});
  checkArrived(b);
  const std::string c1 = test::slurpFile((log1 / "commands.csv").string());
  CHECK(c1.size() > 1000);
  CHECK(c1 == test::slurpFile((log2 / "commands.csv").string()));
  CHECK(a.serve["commands"] == b.serve["commands"]);
  CHECK(a.serve["frames_dropped"] == 0);
  // Lockstep: the robot's clock waits for each frame's commands, all sent at once, numbered without a gap.
  CHECK(a.serve["send_after_due_ms"].is_null());
  CHECK(a.serve["realtime"].is_null());  // not asked
  CHECK(a.sim["realtime"].is_null());
  CHECK(a.sim["commands_lost"] == 0);
  CHECK(a.sim["commands_received"] == a.serve["commands_sent"]);

  // replay: the same commands byte for byte from the log alone.
  const std::string replayed = test::scratchPath("net_replay_commands.csv").string();
  const test::CliOutcome r = test::cli({"replay", log1.string(), "--camera", kCamera, "--robot", kRobot, "--commands",
                                        replayed, "--json"});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  CHECK(test::slurpFile(replayed) == c1);
  CHECK(nlohmann::json::parse(r.out)["stopped_by"] == "goal");
  // About 2 MB a frame of noise: not left in the scratch folder.
  for (const auto& dir : {log1, log2}) std::filesystem::remove_all(dir);
}

// Paced (the sim's clock at real time, which it says in its state messages),
// the server sends each command at its due time on that clock instead of a
// frame's at once (docs/commands/serve.md "Commands at their due time"): a
// newer frame's replace the rest, so fewer are sent than computed, and they
// are numbered as sent (no gap for the robot to count as lost). How close to
// their due times they leave is the machine's load (benchmarks, not here);
// the log replays byte for byte all the same, and what --realtime was granted
// is said, each part with the system's reason when refused. 4 s of robot time
// at 4 frames/s, so that a frame's commands reach 0.5 s beyond it: a loaded
// machine's second-long frame work still leaves some of them to be sent when
// due.
TEST_CASE("paced, the server sends each command at its due time, numbered as sent, and its log replays byte for byte") {
  const std::string scenario = kConfig + "short_walk.yaml";
  const auto log = test::freshDir("net_due");
  std::vector<std::string> sim_args = simArgs(scenario, ipc("due"), "0");
  sim_args[std::find(sim_args.begin(), sim_args.end(), "--frame-rate") - sim_args.begin() + 1] = "4";
  const Proc sim = start(plus(sim_args, {"--speed", "1", "--duration", "4", "--realtime"}), "due_sim");
  const Proc serve =
      start(plus(serveArgs(ipc("due")), {"--log", log.string(), "--robot-timeout", "1", "--realtime"}), "due_serve");
  Walk w;
  w.serve_code = finish(serve);
  w.sim_code = finish(sim);
  w.serve = jsonOf(serve);
  w.sim = jsonOf(sim);
  INFO(w.serve.dump() << "\n" << w.sim.dump());
  CHECK(w.sim_code == 0);
  CHECK(w.sim["ended_by"] == "duration");
  CHECK(w.sim["fell"] == false);
  CHECK(w.serve_code == 1);  // the sim ended first: robot_lost after --robot-timeout
  CHECK(w.serve["stopped_by"] == "robot_lost");
  REQUIRE(w.serve["send_after_due_ms"].is_object());
  CHECK(w.serve["commands_sent"].get<int>() > 0);
  CHECK(w.serve["commands_sent"].get<int>() < w.serve["commands"].get<int>());
  CHECK(w.sim["commands_lost"] == 0);
  CHECK(w.sim["commands_received"].get<int>() <= w.serve["commands_sent"].get<int>());
  CHECK(w.sim["command_arrival_jitter_ms"].is_object());
  // --realtime: each part granted, or refused with the system's reason (whether
  // it is granted is the machine's privilege, not this test's).
  for (const nlohmann::json* side : {&w.serve, &w.sim}) {
    const nlohmann::json& rt = (*side)["realtime"];
    REQUIRE(rt.is_object());
    CHECK(rt["sched_fifo"].get<bool>() == rt["sched_fifo_refused"].is_null());
    if (rt["sched_fifo_refused"].is_string())
      CHECK(rt["sched_fifo_refused"].get<std::string>().find("SCHED_FIFO") == 0);
    CHECK(rt["memory_locked"].get<bool>() == rt["memory_lock_refused"].is_null());
    if (rt["memory_lock_refused"].is_string())
      CHECK(rt["memory_lock_refused"].get<std::string>().find("mlockall") == 0);
  }
  const std::string replayed = test::scratchPath("net_due_replayed.csv").string();
  const test::CliOutcome r = test::cli({"replay", log.string(), "--camera", kCamera, "--robot", kRobot, "--commands",
                                        replayed, "--json"});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const std::string logged = test::slurpFile((log / "commands.csv").string());
  CHECK(logged.size() > 1000);
  CHECK(test::slurpFile(replayed) == logged);
}

// The sim's camera drawn by MuJoCo's lit arena (a lamp, shadows, specular
// highlights; docs/commands/vision.md) instead of the synthetic renderer: the
// server finds the world and the robot under that light and drives it. The
// lit arena renders through EGL in software, about 3 s of wall time a frame
// at load 12 (0.7 s CPU), so the walk is 2 s of robot time at 5 frames/s:
// every frame's pose within 5 mm of the truth, the goal where it is, the robot
// walking towards it; SIGINT then ends the server.
TEST_CASE("with the sim's camera drawn by MuJoCo's lit arena the server sees the robot within 5 mm and walks it") {
  const std::string scenario = kConfig + "short_walk.yaml";  // goal (0.2, 0.1), 0.224 m from the start
  const std::string endpoint = ipc("lit");
  const auto out = test::freshDir("net_lit"), log = test::freshDir("net_lit_log");
  std::vector<std::string> sim_args = simArgs(scenario, endpoint);
  sim_args[std::find(sim_args.begin(), sim_args.end(), "--frame-rate") - sim_args.begin() + 1] = "5";
  sim_args[std::find(sim_args.begin(), sim_args.end(), "--renderer") - sim_args.begin() + 1] = "mujoco";
  const Proc sim = start(plus(sim_args, {"--lockstep", "--duration", "2", "--out", out.string()}),
                         "lit_sim");
  const Proc serve = start(plus(serveArgs(endpoint), {"--robot-timeout", "120", "--log", log.string()}), "lit_serve");
  REQUIRE(finish(sim) == 0);
  kill(serve.pid, SIGINT);
  CHECK(finish(serve) == 0);
  const nlohmann::json r = jsonOf(serve), m = jsonOf(sim);
  INFO(r.dump() << "\n" << m.dump());
  CHECK(r["stopped_by"] == "signal");
  CHECK(r["frames"].get<int>() >= 10);
  CHECK(r["commands"].get<int>() > 0);
  CHECK(m["ended_by"] == "duration");
  CHECK(m["fell"] == false);
  CHECK(m["final_distance"].get<double>() < 0.224 - 0.005);  // it walked towards the goal
  const auto truth = csvRows((out / "poses.csv").string());
  const auto seen = csvRows((log / "estimates.csv").string());
  REQUIRE(seen.size() >= 10);
  REQUIRE(truth.size() >= seen.size());
  for (std::size_t k = 0; k < seen.size(); ++k) {
    CAPTURE(k);
    REQUIRE(seen[k][2] == 1);
    CHECK(std::hypot(seen[k][3] - truth[k][1], seen[k][4] - truth[k][2]) < 0.005);
    // The goal seen where it is: the detected distance is the true one within 5 mm.
    CHECK(std::abs(seen[k][8] - std::hypot(0.2 - seen[k][5], 0.1 - seen[k][6])) < 0.005);
  }
}

// About 3 minutes of wall time in lockstep (47.6 s of walk, 2 replans).
TEST_CASE("over loopback TCP the robot walks around an obstacle to within 2 cm") {
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(20000 + getpid() % 20000);
  const Walk w = walk(kData + "/net/obstacle_walk.yaml", endpoint, "tcp_obstacle", {"--lockstep"},
                      {"--planner", kData + "/net/obstacle_planner.yaml"});
  checkArrived(w);
  CHECK(w.serve["replans"].get<int>() >= 1);
}

TEST_CASE("the sim SIGKILLed mid-walk and restarted: the server resumes from the pose it sees and arrives") {
  const std::string scenario = kConfig + "short_walk.yaml";
  const std::string endpoint = ipc("restart");
  const auto log = test::freshDir("net_restart");
  // No pixel noise: the log (its lossless frames) is how the test sees the walk's progress.
  const Proc sim1 = start(plus(simArgs(scenario, endpoint, "0"), {"--lockstep"}), "restart_sim1");
  const Proc serve = start(plus(serveArgs(endpoint), {"--log", log.string(), "--robot-timeout", "60"}),
                           "restart_serve");
  // Mid-walk: a few hundred commands in.
  const auto t0 = std::chrono::steady_clock::now();
  while (lines((live(log) / "commands.csv").string()) < 200 &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 60)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(lines((live(log) / "commands.csv").string()) >= 200);
  kill(sim1.pid, SIGKILL);
  CHECK(finish(sim1) == -1);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const Proc sim2 = start(plus(simArgs(scenario, endpoint, "0"), {"--lockstep"}), "restart_sim2");
  const int serve_code = finish(serve);
  const int sim_code = finish(sim2);
  const nlohmann::json s = jsonOf(serve), r = jsonOf(sim2);
  INFO(s.dump() << "\n" << r.dump());
  CHECK(serve_code == 0);
  CHECK(s["stopped_by"] == "goal");
  CHECK(s["robot_restarts"] == 1);
  CHECK(sim_code == 0);
  CHECK(r["fell"] == false);
  CHECK(r["final_distance"].get<double>() < kGoalTol_m);
  // About 230 MB of lossless frames: not left in the scratch folder once read
  // (a failed REQUIRE above leaves it for a look).
  std::filesystem::remove_all(log);
}

TEST_CASE("the server SIGKILLed mid-walk: after watchdog + one control period no joint of the sim moves") {
  const std::string scenario = kConfig + "short_walk.yaml";
  const std::string endpoint = ipc("serverkill");
  const auto out = test::freshDir("net_serverkill");
  // Paced at half real time (slack for a loaded machine) for 12 s of walk;
  // the server killed 1.5 s after the robot started walking.
  const Proc sim = start(plus(simArgs(scenario, endpoint), {"--duration", "12", "--speed", "0.5", "--out", out.string()}),
                         "serverkill_sim");
  const Proc serve = start(serveArgs(endpoint), "serverkill_serve");
  auto walking = [&] {
    for (const auto& row : csvRows((live(out) / "poses.csv").string()))
      if (row.size() > 7 && row[7] == 0) return true;
    return false;
  };
  const auto t0 = std::chrono::steady_clock::now();
  while (!walking() && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 60)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(walking());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(serve.pid, SIGKILL);
  finish(serve);
  REQUIRE(finish(sim) == 0);
  const nlohmann::json r = jsonOf(sim);
  CHECK(r["watchdog_stops"].get<int>() >= 1);
  CHECK(r["ended_by"] == "duration");
  CHECK(r["fell"] == false);
  const auto rows = csvRows((out / "poses.csv").string());
  REQUIRE(rows.size() > 30);
  // The robot walked before the kill (not holding), then held to the end:
  // `walked` is the last frame it walked in, `hold` the first of the final hold.
  std::size_t walked = 0;
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (rows[k][7] == 0) walked = k;
  const std::size_t hold = walked + 1;
  REQUIRE(walked > 0);
  REQUIRE(hold + 3 < rows.size());
  // The hold starts by the first frame after watchdog (0.2 s) + one control
  // period (0.01 s) past the last command.
  const double last_command_s = rows.back()[8];
  CHECK(rows[hold][0] <= last_command_s + 0.2 + 0.01 + 1.0 / std::stod(kFrameRate) + 1e-9);
  // From then on the set points are frozen; the joints reach them as the
  // servos settle (robot_physics.yaml's kp 15 N m/rad: the step halves every
  // frame), then stand still: 0.25 s into the hold, no joint moves by more
  // than 0.5 mrad frame to frame.
  constexpr double kServoSettle_s = 0.25;
  double moved = 0;
  for (std::size_t k = hold + 1; k < rows.size(); ++k)
    if (rows[k - 1][0] >= rows[hold][0] + kServoSettle_s)
      for (std::size_t j = 9; j < rows[k].size(); ++j) moved = std::max(moved, std::abs(rows[k][j] - rows[k - 1][j]));
  CHECK(moved < 5e-4);
}

// The other half of "either side survives the other being restarted"
// (docs/commands/serve.md, Faults): after the server is SIGKILLed the robot
// holds; a new server is answered at its first message, finds the world and
// the robot where it stands in the next frames and walks it on. Paced at half
// real time (lockstep would wait out its 30 s for the dead server's answer);
// 2 s of walk, the hold, 2 s of walk again; then SIGINT to the server, which
// stands the robot and stops it. About 30 s of wall time at load 15.
TEST_CASE("the server SIGKILLed mid-walk and a new one started: the robot holds, then walks on under the new server") {
  const std::string scenario = kConfig + "short_walk.yaml";
  const std::string endpoint = ipc("serverrestart");
  const auto out = test::freshDir("net_serverrestart");
  const Proc sim = start(plus(simArgs(scenario, endpoint), {"--duration", "90", "--speed", "0.5", "--out", out.string()}),
                         "serverrestart_sim");
  const Proc serve1 = start(serveArgs(endpoint), "serverrestart_serve1");
  // Frames in which the robot walked (not holding), and after the last hold began.
  auto walked = [&](std::size_t from) {
    int n = 0;
    const auto rows = csvRows((live(out) / "poses.csv").string());
    for (std::size_t k = from; k < rows.size(); ++k)
      if (rows[k].size() > 7 && rows[k][7] == 0) ++n;
    return std::make_pair(n, rows.size());
  };
  auto waitWalked = [&](std::size_t from, int frames) {
    const auto t0 = std::chrono::steady_clock::now();
    while (walked(from).first < frames && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 90)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return walked(from).first >= frames;
  };
  REQUIRE(waitWalked(0, 20));  // 2 s of walk under the first server
  kill(serve1.pid, SIGKILL);
  CHECK(finish(serve1) == -1);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // the robot holds (watchdog 0.2 s)
  const std::size_t held_from = walked(0).second;
  const Proc serve2 = start(serveArgs(endpoint), "serverrestart_serve2");
  CHECK(waitWalked(held_from, 20));  // and walks again under the second
  kill(serve2.pid, SIGINT);  // serve stands the robot and sends it stop
  CHECK(finish(serve2) == 0);
  CHECK(finish(sim) == 0);
  const nlohmann::json s = jsonOf(serve2), r = jsonOf(sim);
  INFO(s.dump() << "\n" << r.dump());
  CHECK(s["stopped_by"] == "signal");
  CHECK(s["commands"].get<int>() > 0);
  CHECK(r["watchdog_stops"].get<int>() >= 1);
  CHECK(r["fell"] == false);
  CHECK(r["ended_by"] == "stop");
  CHECK(r["stop_reason"] == "signal");
  // The hold: right after the kill the robot stood (a frame holding between the two walks).
  const auto rows = csvRows((out / "poses.csv").string());
  bool walking = false, held = false;
  for (std::size_t k = 0; k < held_from && k < rows.size(); ++k) {
    held = held || (walking && rows[k][7] == 1);
    walking = walking || rows[k][7] == 0;
  }
  CHECK(held);
}

TEST_CASE("garbage, oversized and old-version messages are counted and dropped by the sim and by the server") {
  const std::string scenario = kConfig + "short_walk.yaml";
  // The sim: a client that sends only bad messages.
  const std::string endpoint = ipc("garbage_sim");
  const Proc sim = start(plus(simArgs(scenario, endpoint), {"--duration", "1.5"}), "garbage_sim");
  {
    net::Link client("--connect", endpoint);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    wire::JointCommand old;
    old.set_version(0);
    old.set_sequence(1);
    for (int i = 0; i < 12; ++i) old.add_q_rad(0), old.add_qdot_rad_s(0);
    for (int i = 0; i < 4; ++i) old.add_stance(true);
    // Each once, retried until the sim has bound (its setup takes seconds on
    // a loaded machine; ZeroMQ's immediate mode refuses until then).
    auto sendOnce = [](net::Link& link, const std::string& bytes) {
      for (int k = 0; k < 1200; ++k) {
        if (link.sendRaw("command", bytes)) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      return false;
    };
    REQUIRE(sendOnce(client, "\x0a\xff\xff\xff\xff garbage"));
    REQUIRE(sendOnce(client, std::string(100000, 'x')));
    REQUIRE(sendOnce(client, old.SerializeAsString()));
    // And to its frame connection, which the sim reads too.
    net::Link frames("--connect", net::frameEndpoint("--connect", endpoint), net::Link::serverFrames());
    REQUIRE(sendOnce(frames, "\x0a\xff\xff garbage on the frame connection"));
    REQUIRE(finish(sim) == 0);
  }
  const nlohmann::json r = jsonOf(sim);
  CHECK(r["bad_messages"]["malformed"].get<int>() >= 2);
  CHECK(r["bad_messages"]["oversized"] == 1);
  CHECK(r["bad_messages"]["wrong_version"] == 1);
  CHECK(r["commands_received"] == 0);

  // The server: a fake robot that sends only bad messages, then goes silent.
  const std::string robot_endpoint = ipc("garbage_robot");
  net::Port robot("--bind", robot_endpoint);
  const Proc serve = start(plus(serveArgs(robot_endpoint), {"--robot-timeout", "0.75"}), "garbage_serve");
  // The server's hello registers it (a hello is no message); within 30 s
  // (serve's start took over 5 s on the loaded 2-core machine).
  for (int k = 0; k < 600 && !robot.hasPeer(); ++k) REQUIRE(robot.receive(50) == std::nullopt);
  REQUIRE(robot.hasPeer());
  wire::RobotState old;
  old.set_version(2);
  old.set_sequence(1);
  robot.sendToLast(net::MessageKind::kRobotState, "\xff\xff garbage");
  robot.sendToLast(net::MessageKind::kRobotState, std::string(100000, 'x'));
  robot.sendToLast(net::MessageKind::kRobotState, old.SerializeAsString());
  const int code = finish(serve);
  const nlohmann::json s = jsonOf(serve);
  INFO(s.dump());
  CHECK(code == 1);
  CHECK(s["stopped_by"] == "robot_lost");
  CHECK(s["bad_messages"]["malformed"] == 1);
  CHECK(s["bad_messages"]["oversized"] == 1);
  CHECK(s["bad_messages"]["wrong_version"] == 1);
}

namespace {
// A camera whose first frame takes `hold` longer to draw: a robot busy over a
// frame (the lit arena, a PNG recording, on a loaded machine).
class SlowFirstFrame : public net::FrameRenderer {
 public:
  SlowFirstFrame(std::unique_ptr<net::FrameRenderer> camera, std::chrono::milliseconds hold)
      : camera_(std::move(camera)), hold_(hold) {}
  cv::Mat render(double t_s, const physics::SimState& state) override {
    if (!held_) std::this_thread::sleep_for(hold_);
    held_ = true;
    return camera_->render(t_s, state);
  }

 private:
  std::unique_ptr<net::FrameRenderer> camera_;
  std::chrono::milliseconds hold_;
  bool held_ = false;
};
}  // namespace

// A robot busy for longer than serve's --robot-timeout is not lost: its link
// says hello while it has nothing else to say, and the server counts the
// robot's silence from its last message of any kind (docs/commands/serve.md
// "Faults"). The sim runs in this process with a camera whose first frame
// takes twice the server's --robot-timeout (0.6 s) to draw: before, serve
// ended robot_lost during it. Lockstep, 3 frames; about 2 s of wall time.
TEST_CASE("a robot busy over a frame for longer than the robot timeout says hello meanwhile and is not lost") {
  const std::string endpoint = ipc("busy");
  const Scenario scenario = io::loadScenario(kConfig + "short_walk.yaml");
  const vision::CameraModel camera = vision::loadCamera(kCamera);
  const vision::Palette palette = vision::defaultPalette();
  net::SimParams p;
  p.bind = endpoint;
  p.lockstep = true;
  p.frame_rate_hz = 10;
  p.duration_s = 0.3;
  p.renderer = net::SimRenderer::kSynthetic;
  p.link = net::loadLinkParams(kRobot);
  SlowFirstFrame renderer(net::syntheticRenderer(camera, palette, scenario, p.camera), std::chrono::milliseconds(1200));
  const Proc serve = start(plus(serveArgs(endpoint), {"--robot-timeout", "0.6"}), "busy_serve");
  const net::SimSummary m = net::runSim(io::loadWalkingRobot(kRobot), physics::loadPhysicsParams(kRobot), scenario,
                                        camera, palette, p, &renderer);
  kill(serve.pid, SIGINT);  // the sim has ended (or serve took it for lost, then has ended)
  finish(serve);
  const nlohmann::json s = jsonOf(serve);
  INFO(s.dump() << "\n" << net::toJson(m).dump());
  CHECK(m.ended_by == net::SimEnd::kDuration);  // not by the server's stop
  CHECK(m.frames == 3);
  CHECK(m.frames_unanswered == 0);
  CHECK(s["frames"] == 3);
  CHECK(m.bad_messages.total() == 0);
  CHECK(s["bad_messages"]["total"] == 0);  // a hello is no bad message
}

// sim --out records a 4 s lockstep walk; serve --video --dry-run on its
// camera.mp4 must see the robot in every frame; the worst distance of its
// detections to the recorded truth, in metres.
double offlineWorst(const std::string& name, const std::string& coding) {
  const std::string scenario = kConfig + "short_walk.yaml";
  const auto out = test::freshDir("net_" + name);
  const Walk w = walk(scenario, ipc(name), name,
                      {"--lockstep", "--duration", "4", "--out", out.string(), "--out-video", coding}, {});
  REQUIRE(w.sim_code == 0);
  CHECK(w.sim["ended_by"] == "duration");
  const auto log = test::freshDir("net_" + name + "_log");
  const test::CliOutcome r = test::cli({"serve", "--video", (out / "camera.mp4").string(), "--as-fast-as-possible",
                                        "--dry-run", "--camera", kCamera, "--robot", kRobot, "--log", log.string(),
                                        "--json"});
  INFO(r.out << r.err);
  CHECK(r.code == 1);  // the camera ended before the walk
  CHECK(nlohmann::json::parse(r.out)["stopped_by"] == "camera_ended");
  const auto truth = csvRows((out / "poses.csv").string());
  const auto seen = csvRows((log / "estimates.csv").string());
  REQUIRE(seen.size() == truth.size());
  double worst = 0;
  int frames_seen = 0;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    if (seen[k][2] != 1) continue;
    ++frames_seen;
    worst = std::max(worst, std::hypot(seen[k][3] - truth[k][1], seen[k][4] - truth[k][2]));
  }
  CHECK(frames_seen == static_cast<int>(seen.size()));
  // A lossless recording is 1.8 MB a frame: not left behind.
  std::filesystem::remove_all(out);
  std::filesystem::remove_all(log);
  return worst;
}

// The offline check (docs/commands/serve.md), on a lossless recording (--out-video png): what serve
// sees in the video is what the camera drew (0.36 mm at worst, measured).
TEST_CASE("offline: serve --video on the sim's lossless recording sees the robot within 3 mm of the truth in every frame and stops when the video ends") {
  CHECK(offlineWorst("video_png", "png") < 0.003);
}

// Through MPEG-4 (mp4v, 4:2:0) the marker's colour edges move with the halved
// colour resolution: the detections lie about a millimetre off on average,
// 3.1-3.6 mm at worst (H.264 and MJPEG, also 4:2:0, the same;
// docs/commands/serve.md "Offline"). Held at 4 mm: the bound of that codec.
TEST_CASE("offline: through the MPEG-4 recording (4:2:0) the robot is seen within 4 mm in every frame") {
  CHECK(offlineWorst("video", "mpeg4") < 0.004);
}

TEST_CASE("a camera device that does not exist is exit 2 with one line") {
  const test::CliOutcome r = test::cli({"serve", "--camera-device", "/dev/video99", "--dry-run", "--camera", kCamera});
  test::checkBadInput(r, "--camera-device");
  test::checkBadInput(test::cli({"serve", "--video", "/nonexistent.mp4", "--dry-run", "--camera", kCamera}), "--video");
  // An endpoint that cannot be bound: a 127.0.0.1 port this test listens on
  // (the system's pick of a free one).
  const int held = socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(held >= 0);
  sockaddr_in at{};
  at.sin_family = AF_INET;
  at.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t at_size = sizeof at;
  REQUIRE(bind(held, reinterpret_cast<sockaddr*>(&at), sizeof at) == 0);
  REQUIRE(listen(held, 1) == 0);
  REQUIRE(getsockname(held, reinterpret_cast<sockaddr*>(&at), &at_size) == 0);
  const std::string taken = "tcp://127.0.0.1:" + std::to_string(ntohs(at.sin_port));
  test::checkBadInput(test::cli({"sim", "--scenario", kConfig + "short_walk.yaml", "--camera", kCamera, "--renderer",
                                 "synthetic", "--bind", taken}),
                      "--bind");
  close(held);
  test::checkBadInput(test::cli({"serve", "--camera", kCamera}), "--connect");
}

// What a device is asked for is stated or left to the device (none), never 0.
TEST_CASE("serve's --camera-size and --camera-fps are a size and a rate before a device is opened") {
  const std::vector<std::string> device = {"serve", "--camera-device", "/dev/video99", "--dry-run", "--camera", kCamera};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = device;
    args.insert(args.end(), extra.begin(), extra.end());
    return test::cli(args);
  };
  test::checkBadInput(with({"--camera-size", "0", "480"}),
                      "quadtrack: key '--camera-size': expected a width and height of at least 1 px, 25000000 "
                      "pixels at most, found 0 480");
  test::checkBadInput(with({"--camera-size", "100000", "100000"}), "--camera-size");
  test::checkBadInput(with({"--camera-fps", "0"}), "quadtrack: key '--camera-fps': expected a finite number > 0, found 0");
  // Stated and sound: the device is the next thing to fail.
  test::checkBadInput(with({"--camera-size", "640", "480", "--camera-fps", "30"}), "--camera-device");
}

// Their values are enums (net::SimRenderer, net::VideoCoding): a name outside
// the table is refused before any file is read, naming the flag and the names.
TEST_CASE("sim's --renderer and --out-video take only the names of their tables") {
  const std::vector<std::string> sim = {"sim", "--scenario", kConfig + "short_walk.yaml", "--camera", kCamera,
                                        "--bind", "ipc://never-bound.ipc"};
  const auto with = [&sim](std::vector<std::string> extra) {
    std::vector<std::string> args = sim;
    args.insert(args.end(), extra.begin(), extra.end());
    return test::cli(args);
  };
  test::CliOutcome r = with({"--renderer", "Mujoco"});
  test::checkBadInput(r, "quadtrack: key '--renderer': expected one of mujoco, synthetic, found 'Mujoco'");
  r = with({"--renderer", "synthetic", "--out", "never-written", "--out-video", "h264"});
  test::checkBadInput(r, "quadtrack: key '--out-video': expected one of mpeg4, png, found 'h264'");
  CHECK_FALSE(std::filesystem::exists("never-written"));
}
