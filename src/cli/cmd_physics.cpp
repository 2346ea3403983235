// quadtrack export mjcf, and walk --physics / --camera / --closed-loop (the
// physics component, src/physics/, and the closed loop, src/loop/: their
// reports and files are theirs, physics/summary.hpp, loop/summary.hpp).

#include <memory>
#include <optional>
#include <ostream>
#include <sstream>

#include "quadtrack/app/result_files.hpp"
#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/summary.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "src/cli/cli.hpp"
#ifdef QUADTRACK_WITH_LOOP
#include "quadtrack/loop/summary.hpp"
#include "quadtrack/vision/vision_config.hpp"
#endif

namespace quadtrack::cli {

namespace {

// The robot file's robot and physics section, or the default robot.
struct PhysicsInputs {
  RobotParams robot;
  physics::PhysicsParams physics;
  std::string source;
};

PhysicsInputs loadPhysicsInputs(const std::string& path) {
  PhysicsInputs in;
  if (path.empty()) {
    in.robot = defaultRobot().robot;
    in.source = "built-in: default robot (Tables II/III leg, X layout)";
    return in;
  }
  in.robot = io::loadRobotConfig(path);
  try {
    validateStance(in.robot);
  } catch (const ParamError& e) {
    throw io::InputError(path, e.key(), e.expected(), e.found());
  }
  in.physics = physics::loadPhysicsParams(path);
  in.source = path;
  return in;
}


void registerExportMjcf(Registry& registry) {
  CLI::App* group = commandGroup(registry.app, "export", "Write a description in another tool's format");
  CLI::App* mjcf = group->add_subcommand(
      "mjcf", "The robot as a MuJoCo model (MJCF XML) on a floor plane, for MuJoCo's own viewer");
  struct Opts {
    std::string robot, out = "robot.xml";
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  mjcf->add_option("--robot", o->robot, "Robot YAML with an optional physics section (default: the default robot)");
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".xml";
    f.example = {"--robot", "@examples/config/robot_physics.yaml", "--out", "{out}"};
    addOutput(registry, mjcf, "--out", o->out, "MJCF file to write", f)->capture_default_str();
  }
  mjcf->add_flag("--json", o->json, "Print the model's summary as JSON");
  mjcf->callback([&registry, o] {
    registry.select([o](Streams& s) {
      io::OutputFile out({"--out", o->out}, "quadtrack export mjcf", {{"--robot", o->robot}});
      const PhysicsInputs in = loadPhysicsInputs(o->robot);
      const physics::PhysicsRobot robot = physics::physicsRobot(in.robot, in.physics);
      // Loaded by MuJoCo before it is written: a file that MuJoCo refuses is never left behind.
      const physics::Simulation sim(robot);
      out.write(sim.mjcf());
      out.commit();
      if (o->json)
        s.out << physics::modelJson(o->out, in.source, robot, sim).dump(2) << "\n";
      else
        s.out << physics::modelReport(o->out, in.source, robot, sim);
      return kExitOk;
    });
  });
}

// --- walk --physics / --camera / --closed-loop --------------------------------

struct WalkOpts {
  std::string physics;
  std::string camera;
  std::string palette;
#ifdef QUADTRACK_WITH_LOOP
  // The loop's settings, bound to walk's flags (each flag's name from its
  // field's description). walk only watches unless --closed-loop is given.
  loop::ClosedLoopParams loop = watching();
  bool no_heading_feedback = !loop::ClosedLoopParams{}.heading_feedback;

  static loop::ClosedLoopParams watching() {
    loop::ClosedLoopParams p;
    p.closed = false;
    return p;
  }
  loop::ClosedLoopParams loopParams() const {
    loop::ClosedLoopParams p = loop;
    p.heading_feedback = !no_heading_feedback;
    return p;
  }
#endif
};

void addWalkOptions(CLI::App* walk, WalkOpts* w) {
  walk->add_option("--physics", w->physics, "Walk under rigid-body physics: 'mujoco' (the robot file's physics section)");
  walk->add_option("--camera", w->camera,
                   "Ceiling camera YAML: watch the walk under physics (render and detect every frame), "
                   "with --closed-loop replan from its estimate");
#ifdef QUADTRACK_WITH_LOOP
  using P = loop::ClosedLoopParams;
  using C = loop::CeilingCameraParams;
  walk->add_flag(flagName(&P::closed), w->loop.closed, "Close the loop through the camera (needs --camera)");
#endif
  walk->add_option("--palette", w->palette, "Palette YAML of the camera's renderer and detector (default: built-in)");
#ifdef QUADTRACK_WITH_LOOP
  walk->add_option(flagName(&C::noise_sigma), w->loop.camera.noise_sigma, "Camera pixel noise, sigma in grey levels")
      ->capture_default_str();
  walk->add_option(flagName(&C::seed), w->loop.camera.seed, "Seed of the camera noise")->capture_default_str();
  walk->add_option(flagName(&P::frame_rate_hz), w->loop.frame_rate_hz, "Camera frames per simulated second [Hz]")
      ->capture_default_str();
  walk->add_option(flagName(&P::replan_every), w->loop.replan_every, "Crab steps walked between replans")
      ->capture_default_str();
  walk->add_flag(flagName(&P::heading_feedback), w->no_heading_feedback,
                 "Camera positions only: the heading from motion even when the marker shows it (for comparison)");
#endif
}

#ifdef QUADTRACK_WITH_LOOP
// The loop's errors name its fields (their descriptions give the flags) or
// the camera file's section (--camera's).
FlagMap loopFlags() { return flagsOf<loop::ClosedLoopParams>("", {{vision::kCameraSection, "--camera"}}); }
#endif

void checkWalkOptions(const WalkOpts& w) {
  if (!w.physics.empty() && w.physics != "mujoco")
    throw ParamError("--physics", "'mujoco'", "'" + w.physics + "'");
#ifdef QUADTRACK_WITH_LOOP
  if (w.loop.closed && w.camera.empty())
    throw ParamError(flagName(&loop::ClosedLoopParams::closed),
                     "a camera to close the loop through (--camera C.yaml)", "none");
  withFlags(loopFlags(), [&] { loop::validate(w.loopParams()); });
#else
  // Without the loop (no vision) walk has no camera flags but --camera,
  // refused here with the reason.
  if (!w.camera.empty())
    throw ParamError("--camera", "a build with vision (QUADTRACK_WITH_VISION) for the camera's loop", "none");
#endif
}

WalkAddition walkAddition(std::vector<std::string> lines, nlohmann::json fields,
                          app::ResultFiles files) {
  WalkAddition add;
  add.lines = std::move(lines);
  add.extras.walk_fields = std::move(fields);
  auto error = std::make_shared<std::string>();
  add.extras.write = [files = std::move(files), error](const std::string& dir, bool draw) {
    const app::WrittenFiles written = app::writeResultFiles(dir, draw, files);
    if (!written.error.empty()) *error = "quadtrack walk: " + written.error;
    return written.files;
  };
  add.error_ptr = error;
  return add;
}

WalkAddition physicsWalk(const WalkOpts& w, const app::WalkInputs& in, const app::WalkOutcome& outcome,
                         bool figures) {
  physics::PhysicsParams params;
  if (!in.robot_path.empty()) params = physics::loadPhysicsParams(in.robot_path);
#ifdef QUADTRACK_WITH_LOOP
  const physics::FrameEncoder encoder = loop::mp4Encoder();
  if (!w.camera.empty()) {
    const loop::CameraWalkSummary c = withFlags(loopFlags(), [&] {
      return loop::walkWithCamera(in.robot, params, in.scenario, w.camera, w.palette, w.loopParams(),
                                  figures, in.stream_dir);
    });
    const physics::PhysicsWalkSummary p = c.physics();
    std::vector<std::string> lines = c.reportLines();
    lines.insert(lines.begin(), p.briefReport());
    return walkAddition(std::move(lines), {{"physics", p.toJson()}, {"closed_loop", c.toJson()}},
                        loop::walkFiles(c));
  }
#else
  const physics::FrameEncoder encoder;  // this build cannot encode video
  (void)w;        // no camera flags but --camera, refused before the walk
  (void)figures;  // it asks for the camera walk's animation only
#endif
  const physics::PhysicsWalkSummary p = physics::walkUnderPhysics(
      in.robot, outcome.walk.schedule, params, in.options, in.scenario.goal_W);
  return walkAddition({p.briefReport()}, {{"physics", p.toJson()}}, physics::walkFiles(p, encoder));
}

}  // namespace

void registerPhysicsCommands(Registry& registry) {
  describeSection(registry, "robot", io::kPhysicsSection,
                  fields::describeTree<physics::PhysicsParams>());
  registry.output_formats.push_back(physics::modelOutputFormat());
  describeOutputSection(registry, "walk", "physics", physics::PhysicsWalkSummary::outputSection);
#ifdef QUADTRACK_WITH_LOOP
  describeOutputSection(registry, "walk", "closed_loop", loop::CameraWalkSummary::outputSection);
#endif
  registerExportMjcf(registry);
  auto w = std::make_shared<WalkOpts>();
  CLI::App* walk = registry.app.get_subcommand("walk");
  addWalkOptions(walk, w.get());
  {
    OutputFlag f;
    f.example = {"--scenario", "@tests/data/cli/tiny_walk.yaml", "--physics", "mujoco", "--no-figures",
                 "--out", "{out}"};
    f.variant = {"--no-feed-forward"};
    f.label = "physics";
    f.kill_test = true;
    declareOutput(registry, walk, "--out", f);
#ifdef QUADTRACK_WITH_LOOP
    f.example = {"--scenario", "@tests/data/cli/tiny_walk.yaml", "--robot", "@examples/config/robot_physics.yaml",
                 "--camera", "@examples/config/ceiling_camera.yaml", "--closed-loop", "--no-figures",
                 "--out", "{out}"};
    f.variant = {"--noise", "2"};
    f.label = "closed loop";
    f.kill_test = false;  // the physics walk's folder, written the same way
    declareOutput(registry, walk, "--out", f);
#endif
  }
  WalkExtension extension;
  extension.file_names = {"physics.csv", "slip.csv", "physics.mp4", "closed_loop.csv", "open_loop.csv",
                          "closed_loop.mp4", "physics_com_path.png", "physics_slip.png",
                          "closed_loop_estimate.png", "plot/physics.gp", "plot/physics.gp.log"};
  // Every check that can refuse runs before the kinematic walk: the camera
  // must see the start and the goal.
  extension.check = [w](const app::WalkInputs& in) {
    checkWalkOptions(*w);
#ifdef QUADTRACK_WITH_LOOP
    if (!w->camera.empty())
      withFlags(loopFlags(), [&] { loop::requireCameraSees(vision::loadCamera(w->camera), in.scenario); });
#else
    (void)in;
#endif
  };
  extension.inputs = [w]() -> std::vector<io::PathArg> {
    return {{"--camera", w->camera}, {"--palette", w->palette}};
  };
  extension.run = [w](const app::WalkInputs& in, const app::WalkOutcome& outcome,
                      bool figures) -> std::optional<WalkAddition> {
    if (w->physics.empty() && w->camera.empty()) return std::nullopt;
    try {
      return physicsWalk(*w, in, outcome, figures);
    } catch (const ParamError& e) {
      // A robot file's physics that MuJoCo cannot integrate (physics/simulation.cpp).
      if (e.key() != io::kPhysicsSection || in.robot_path.empty()) throw;
      throw io::InputError(in.robot_path, e.key(), e.expected(), e.found());
    }
  };
  registry.walk_extensions.push_back(std::move(extension));
}

}  // namespace quadtrack::cli
