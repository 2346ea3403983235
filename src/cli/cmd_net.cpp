// quadtrack sim, serve, replay (src/net/; docs/commands/serve.md): flags, one
// library call, its report.
#include <csignal>
#include <iostream>

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/net/link_config.hpp"
#include "quadtrack/net/serve.hpp"
#include "quadtrack/net/sim.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "src/cli/cli.hpp"

namespace quadtrack::cli {
namespace {

// SIGINT/SIGTERM end a run cleanly (the walk's stop, the summary printed).
std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted.store(true); }
void catchSignals() {
  g_interrupted.store(false);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
}

struct Common {
  std::string camera, robot, palette;
  bool json = false;
  RobotDescription description() const { return robot.empty() ? defaultRobot() : io::loadWalkingRobot(robot); }
  net::LinkParams link() const { return robot.empty() ? net::LinkParams{} : net::loadLinkParams(robot); }
  vision::Palette loadPalette() const { return palette.empty() ? vision::defaultPalette() : vision::loadPalette(palette); }
};

void addCommon(CLI::App* c, Common& o) {
  c->add_option("--camera", o.camera, "Ceiling camera YAML (image size, floor homography, lens)")->required();
  c->add_option("--robot", o.robot, "Robot YAML (default: the built-in robot); its link section has the rates");
  c->add_option("--palette", o.palette, "Palette YAML of the renderer and detector (default: built-in)");
  c->add_flag("--json", o.json, "Print one JSON summary object");
}

int print(Streams& s, bool json, const nlohmann::json& j, const std::string& text) {
  if (json)
    s.out << j.dump(2) << "\n";
  else
    s.out << text;
  return kExitOk;
}

struct SimOpts : Common {
  std::string scenario;
  net::SimParams p;
  // The enum fields' flags, read by enumFlag.
  std::string renderer = fields::nameOf(net::SimParams{}.renderer);
  std::string out_video = fields::nameOf(net::SimParams{}.out_video);
  std::string out;  // --out's text, SimParams::out_dir when given
};

// sim's run once its flags are parsed: the files read, one runSim, its report.
int runSimCommand(SimOpts& o, bool supersample_given, bool out_video_given, Streams& s) {
  o.p.renderer = enumFlag(&net::SimParams::renderer, o.renderer);
  o.p.out_video = enumFlag(&net::SimParams::out_video, o.out_video);
  // The synthetic camera has no MuJoCo pixels: the flag would be silently ignored.
  if (supersample_given && o.p.renderer != net::SimRenderer::kMujoco)
    throw ParamError(flagName(&net::SimParams::lit_supersample),
                     "no " + flagName(&net::SimParams::lit_supersample) + " with " +
                         flagName(&net::SimParams::renderer) + " " + o.renderer,
                     "it given");
  if (!o.out.empty()) o.p.out_dir = o.out;
  if (out_video_given && !o.p.out_dir)
    throw ParamError(flagName(&net::SimParams::out_video),
                     "--out DIR with " + flagName(&net::SimParams::out_video), "no --out");
  const RobotDescription d = o.description();
  const physics::PhysicsParams physics = o.robot.empty() ? physics::PhysicsParams{} : physics::loadPhysicsParams(o.robot);
  o.p.link = o.link();
  o.p.inputs = {{"--scenario", o.scenario}, {"--camera", o.camera}, {"--robot", o.robot}, {"--palette", o.palette}};
  const Scenario scenario = io::loadScenario(o.scenario);
  const vision::CameraModel camera = vision::loadCamera(o.camera);
  const vision::Palette palette = o.loadPalette();
  const net::SimSummary r = withFlags(flagsOf<net::SimParams>(), [&] {
    for (const std::string& w : net::simWarnings(scenario, palette, o.p)) s.err << "quadtrack sim: warning: " << w << "\n";
    catchSignals();
    return net::runSim(d, physics, scenario, camera, palette, o.p, nullptr, &g_interrupted);
  });
  if (!r.out_error.empty()) s.err << "quadtrack sim: " << r.out_error << "\n";
  print(s, o.json, net::toJson(r), net::simReport(r));
  return r.out_error.empty() ? kExitOk : kExitFailure;
}

void registerSim(Registry& registry) {
  auto o = std::make_shared<SimOpts>();
  CLI::App* c = registry.app.add_subcommand("sim", "The robot under MuJoCo and its ceiling camera, on the wire");
  addCommon(c, *o);
  c->add_option("--scenario", o->scenario, "Scenario YAML: the arena (start, goal, obstacles)")->required();
  c->add_option("--bind", o->p.bind, "Endpoint to bind (tcp://127.0.0.1:PORT or ipc://PATH)")->required();
  c->add_flag("--lockstep", o->p.lockstep, "Advance only when the server has answered each frame");
  c->add_option(flagName(&loop::CeilingCameraParams::noise_sigma), o->p.camera.noise_sigma,
                "Camera pixel noise, sigma in grey levels")->capture_default_str();
  c->add_option(flagName(&loop::CeilingCameraParams::seed), o->p.camera.seed, "Seed of the camera noise")
      ->capture_default_str();
  c->add_option(flagName(&net::SimParams::frame_rate_hz), o->p.frame_rate_hz, "Camera frames per simulated second [Hz]")
      ->capture_default_str();
  c->add_option(flagName(&net::SimParams::speed), o->p.speed, "Simulated seconds per real second (paced runs)")
      ->capture_default_str();
  c->add_option(flagName(&net::SimParams::duration_s), o->p.duration_s, "Simulated walk time at most [s]")
      ->capture_default_str();
  const std::vector<std::string> sim_quick = {
      "--scenario", "@examples/config/short_walk.yaml", "--camera",
      "@examples/config/ceiling_camera.yaml", "--bind", "{ipc}", "--duration", "0.3", "--speed", "100",
      "--renderer", "synthetic"};
  {
    OutputFlag f;
    f.example = sim_quick;
    f.example.insert(f.example.end(), {"--out", "{out}"});
    f.variant = {"--noise", "2"};
    f.kill_test = true;
    addOutput(registry, c, "--out", o->out, "Folder for camera.mp4 and poses.csv (the true poses)", f);
  }
  c->add_option(flagName(&net::SimParams::renderer), o->renderer,
                "The camera: mujoco (MuJoCo's lit arena) or synthetic (the vision renderer, far cheaper)")
      ->capture_default_str();
  CLI::Option* supersample =
      c->add_option(flagName(&net::SimParams::lit_supersample), o->p.lit_supersample, "mujoco renderer: MuJoCo pixels per camera pixel (per side)")
          ->capture_default_str();
  CLI::Option* out_video =
      c->add_option(flagName(&net::SimParams::out_video), o->out_video,
                    "--out's camera.mp4: mpeg4 (4:2:0, small) or png (lossless PNG frames)")
          ->capture_default_str();
  c->add_flag(flagName(&net::SimParams::realtime), o->p.realtime,
              "Ask for real time (SCHED_FIFO for the link and the steps, memory locked); --json says what was granted");
  c->callback([o, supersample, out_video, &registry] {
    registry.select([o, supersample, out_video](Streams& s) {
      return runSimCommand(*o, supersample->count() > 0, out_video->count() > 0, s);
    });
  });
}

// The pilot's flags, bound to `pilot`'s fields (its defaults are theirs).
void addPilot(CLI::App* c, std::string& planner, net::PilotParams& pilot) {
  c->add_option("--planner", planner, "Planner YAML (field and planner sections; default: the paper's)");
  c->add_option("--step", pilot.step_r_m, "Crab step length r [m]")->capture_default_str();
  c->add_option(flagName(&net::PilotParams::replan_every), pilot.replan_every, "Crab steps walked between replans")
      ->capture_default_str();
}

// The flags' settings with the link and the planner file.
net::PilotParams pilotParams(const Common& o, const std::string& planner, const net::PilotParams& flags) {
  net::PilotParams p = flags;
  p.link = o.link();
  if (!planner.empty()) p.planner = io::loadPlannerConfig(planner);
  return p;
}

void registerServe(Registry& registry) {
  struct Opts : Common {
    std::string planner;
    net::PilotParams pilot;
    std::vector<int> size;
    double fps = 0.0;
    std::string status, log;  // the flags' text: ServeParams's when given
    net::ServeParams p;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = registry.app.add_subcommand("serve", "The server: camera frames in, joint commands out");
  addCommon(c, *o);
  addPilot(c, o->planner, o->pilot);
  c->add_option("--connect", o->p.connect, "The robot's endpoint (commands out; its state and frames in)");
  c->add_option("--video", o->p.video, "Frames from a video file (paced at its frame rate)");
  c->add_flag("--as-fast-as-possible", o->p.as_fast_as_possible, "With --video: no pacing");
  c->add_option("--camera-device", o->p.device, "Frames from a V4L2 camera (/dev/videoN)");
  c->add_option("--camera-size", o->size, "The device's image size W H [px]")->expected(2);
  c->add_option("--camera-fps", o->fps, "The device's frame rate [Hz]");
  c->add_option("--status", o->status, "Endpoint to bind for status clients (status out, stop in)");
  {
    // A recording of sim's camera, served offline: the video ends, so the
    // walk ends by camera_ended (exit 1) with its log written.
    OutputFlag f;
    f.prepare = {{"sim", "--scenario", "@examples/config/short_walk.yaml", "--camera",
                  "@examples/config/ceiling_camera.yaml", "--bind", "{ipc}", "--duration", "0.3",
                  "--speed", "100", "--renderer", "synthetic", "--out", "{prep}/rec"}};
    f.example = {"--video", "@{prep}/rec/camera.mp4", "--camera", "@examples/config/ceiling_camera.yaml",
                 "--dry-run", "--as-fast-as-possible", "--log", "{out}"};
    f.variant = {"--step", "0.03"};
    f.exit_code = kExitFailure;
    f.kill_test = true;
    addOutput(registry, c, "--log", o->log, "Folder for the log: frames, estimates, commands, events", f);
  }
  c->add_flag("--dry-run", o->p.dry_run, "No robot: commands only logged (with --video or --camera-device)");
  c->add_option("--robot-timeout", o->p.robot_timeout_s, "Wait this long for a silent robot [s]")->capture_default_str();
  c->add_flag("--send-at-once", o->p.send_at_once,
              "Send each frame's commands at once, not each at its due time (a robot that buffers them)");
  c->add_flag(flagName(&net::ServeParams::realtime), o->p.realtime,
              "Ask for real time (SCHED_FIFO for the command sender, memory locked); --json says what was granted");
  c->callback([o, c, &registry] {
    if (o->size.size() == 2) o->p.camera_size_px = std::array<int, 2>{o->size[0], o->size[1]};
    if (c->count("--camera-fps") > 0) o->p.camera_fps = o->fps;
    if (c->count("--status") > 0) o->p.status = o->status;
    if (c->count("--log") > 0) o->p.log_dir = o->log;
    registry.select([o](Streams& s) {
      const RobotDescription d = o->description();
      o->p.pilot = pilotParams(*o, o->planner, o->pilot);
      const vision::CameraModel camera = vision::loadCamera(o->camera);
      const vision::Palette palette = o->loadPalette();
      catchSignals();
      const net::ServeSummary r =
          withFlags(flagsOf<net::ServeParams>("", flagsOf<net::PilotParams>()),
                    [&] { return net::runServe(d, camera, palette, o->p, &g_interrupted); });
      if (!r.log_error.empty()) s.err << "quadtrack serve: " << r.log_error << "\n";
      print(s, o->json, net::toJson(r), net::serveReport(r));
      return r.log_error.empty() ? net::exitCode(r.stopped_by) : kExitFailure;
    });
  });
}

void registerReplay(Registry& registry) {
  struct Opts : Common {
    std::string planner, dir, commands;
    net::PilotParams pilot;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = registry.app.add_subcommand("replay", "The server's pipeline on a serve --log folder, offline");
  addCommon(c, *o);
  addPilot(c, o->planner, o->pilot);
  c->add_option("dir", o->dir, "The folder serve --log wrote")->required();
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".csv";
    f.prepare = {{"sim", "--scenario", "@examples/config/short_walk.yaml", "--camera",
                  "@examples/config/ceiling_camera.yaml", "--bind", "{ipc}", "--duration", "0.3",
                  "--speed", "100", "--renderer", "synthetic", "--out", "{prep}/rec"},
                 {"serve", "--video", "{prep}/rec/camera.mp4", "--camera",
                  "@examples/config/ceiling_camera.yaml", "--dry-run", "--as-fast-as-possible",
                  "--log", "{prep}/log"}};
    f.example = {"@{prep}/log", "--camera", "@examples/config/ceiling_camera.yaml", "--commands", "{out}"};
    addOutput(registry, c, "--commands", o->commands, "Where to write the commands (commands.csv's format)", f)
        ->required();
  }
  c->callback([o, &registry] {
    registry.select([o](Streams& s) {
      const RobotDescription d = o->description();
      const net::PilotParams p = pilotParams(*o, o->planner, o->pilot);
      const vision::CameraModel camera = vision::loadCamera(o->camera);
      const vision::Palette palette = o->loadPalette();
      const net::ServeSummary r = withFlags(flagsOf<net::PilotParams>(), [&] {
        return net::runReplay(d, camera, palette, p, o->dir, o->commands,
                              {{"--camera", o->camera}, {"--robot", o->robot}, {"--palette", o->palette},
                               {"--planner", o->planner}});
      });
      // The log replayed: its commands are the result, however its walk ended.
      return print(s, o->json, net::toJson(r), net::serveReport(r));
    });
  });
}

}  // namespace

void registerNetCommands(Registry& registry) {
  describeSection(registry, "robot", io::kLinkSection, fields::describeTree<net::LinkParams>());
  registry.output_formats.push_back(net::serveOutputFormat());
  registry.output_formats.push_back(net::simOutputFormat());
  registerSim(registry);
  registerServe(registry);
  registerReplay(registry);
}

}  // namespace quadtrack::cli
