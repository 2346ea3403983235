// quadtrack export mjcf, and walk --physics / --closed-loop (the physics
// component, src/physics/, and the closed loop, src/loop/).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cmath>
#include <ctime>
#include <unistd.h>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/walk_physics.hpp"
#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/physics/offscreen.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "src/cli/cli.hpp"
#ifdef QUADTRACK_WITH_LOOP
#include "quadtrack/loop/closed_loop.hpp"
#include "quadtrack/vision/vision_config.hpp"
#endif
#ifdef QUADTRACK_WITH_VISION
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#endif

namespace quadtrack::cli {

namespace {

using nlohmann::json;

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


double cpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

json nullable(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

// The walk JSON's "physics".
json physicsJson(const physics::PhysicsRobot& robot, const physics::PhysicsReport& r, double wall_s,
                 double cpu_s, const Eigen::Vector2d& goal_W) {
  return json{{"engine", "mujoco"},
              {"fell", r.fell},
              {"fell_time", nullable(r.fell_time_s)},
              {"max_roll", r.max_roll_rad},
              {"max_pitch", r.max_pitch_rad},
              {"max_foot_slip", r.max_foot_slip_m},
              {"mean_foot_slip", r.mean_foot_slip_m},
              {"path_deviation", r.path_deviation_m},
              {"final_deviation", r.final_deviation_m},
              {"min_contact_margin", nullable(r.min_contact_margin_m)},
              {"min_contact_margin_why_null", std::isfinite(r.min_contact_margin_m)
                                                  ? json(nullptr)
                                                  : json("no foot touched the floor at t = " +
                                                         formatNumber(r.min_margin_time_s) + " s")},
              {"min_margin_time", r.min_margin_time_s},
              {"min_stance_normal_force", nullable(r.min_stance_normal_force_N)},
              {"min_stance_normal_force_time", r.min_stance_normal_force_time_s},
              {"min_stance_normal_force_leg", r.min_stance_normal_force_leg >= 0
                                                  ? json(robot.legs[static_cast<std::size_t>(r.min_stance_normal_force_leg)].name)
                                                  : json(nullptr)},
              {"stance_contact_losses", r.stance_contact_losses},
              {"longest_stance_contact_loss", r.longest_stance_contact_loss_s},
              {"stance_contact_loss_time", r.stance_contact_loss_time_s},
              {"stance_contact_loss_lead", nullable(r.stance_contact_loss_lead_s)},
              {"touch_downs", r.contacts},
              {"max_joint_torque", r.max_joint_torque_N_m},
              {"max_joint_torque_time", r.max_joint_torque_time_s},
              {"max_joint_torque_at", {{"leg", robot.legs[static_cast<std::size_t>(r.max_joint_torque_leg)].name},
                                       {"joint", r.max_joint_torque_joint + 1}}},
              {"max_joint_speed", r.max_joint_speed_rad_s},
              {"max_joint_speed_time", r.max_joint_speed_time_s},
              {"max_joint_speed_at", {{"leg", robot.legs[static_cast<std::size_t>(r.max_joint_speed_leg)].name},
                                      {"joint", r.max_joint_speed_joint + 1}}},
              {"final_distance", (r.final_com_W_m.head<2>() - goal_W).norm()},
              {"simulated_time", r.simulated_time_s},
              {"wall_time", wall_s},
              {"cpu_time", cpu_s},
              {"real_time_factor", cpu_s > 0 ? json(r.simulated_time_s / cpu_s) : json(nullptr)},
              {"model", {{"kp", robot.physics.kp_N_m_rad},
                         {"kv", robot.physics.kv_N_m_s_rad},
                         {"friction", robot.physics.friction},
                         {"timestep", robot.physics.timestep_s},
                         {"total_mass", physics::totalMass(robot)}}}};
}

std::string physicsCsv(const physics::PhysicsWalkResult& w, std::size_t legs) {
  std::ostringstream c;
  c << std::setprecision(9) << "t,com_x,com_y,com_z,plan_com_x,plan_com_y,roll,pitch,yaw,contact_margin";
  for (std::size_t i = 0; i < legs; ++i) c << ",contact" << i << ",normal_force" << i;
  c << "\n";
  for (const physics::PhysicsSample& s : w.samples) {
    c << s.t_s << "," << s.com_body_W_m.x() << "," << s.com_body_W_m.y() << "," << s.com_body_W_m.z() << ","
      << s.com_plan_W_m.x() << "," << s.com_plan_W_m.y() << "," << s.roll_rad << "," << s.pitch_rad << ","
      << s.yaw_rad << "," << (std::isfinite(s.contact_margin_m) ? s.contact_margin_m : std::nan(""));
    for (std::size_t i = 0; i < legs; ++i) c << "," << (s.in_contact[i] ? 1 : 0) << "," << s.normal_force_N[i];
    c << "\n";
  }
  return c.str();
}

std::string slipCsv(const physics::PhysicsWalkResult& w, const physics::PhysicsRobot& robot) {
  std::ostringstream c;
  c << std::setprecision(9) << "stay,leg,t_touch_down,t_lift_off,slip\n";
  for (std::size_t k = 0; k < w.contacts.size(); ++k) {
    const physics::FootContact& f = w.contacts[k];
    c << k << "," << robot.legs[f.leg].name << "," << f.t_begin_s << "," << f.t_end_s << "," << f.slip_m << "\n";
  }
  return c.str();
}

std::string physicsScript(bool closed_loop) {
  const auto file = [](const std::string& name) { return app::gnuplotPath(name); };
  std::ostringstream g;
  g << "# quadtrack walk --physics figures; redraw with: gnuplot <results>/plot/physics.gp\n"
    << app::gnuplotPreamble() << "set terminal pngcairo size 1000,800 enhanced font 'DejaVu Sans,11'\n"
    << "set key outside right top box opaque; set grid; set datafile separator ','\n"
    << "set output " << app::gnuplotOutput("physics_com_path.png") << "\n"
    << "set title 'CoM under MuJoCo against the kinematic walk (top view)'\n"
    << "set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n"
    << "plot " << file("physics.csv") << " using 5:6 every ::1 with lines lw 2 lc rgb '#909090' title 'kinematic', "
    << file("physics.csv") << " using 2:3 every ::1 with lines lw 1 lc rgb 'black' title 'MuJoCo'\n"
    << "set output; set size noratio\n"
    << "set output " << app::gnuplotOutput("physics_slip.png") << "\n"
    << "set title 'foot slip per stay on the floor (largest horizontal drift from touch-down)'\n"
    << "set xlabel 'touch-down time [s]'; set ylabel 'slip [m]'\n"
    << "plot " << file("slip.csv") << " using 3:5 every ::1 with impulses lw 1 title 'slip'\n"
    << "set output\n";
  if (closed_loop)
    g << "set output " << app::gnuplotOutput("closed_loop_estimate.png") << "\n"
      << "set title 'closed loop: the camera-filter estimate against the simulated body (top view)'\n"
      << "set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n"
      << "plot " << file("closed_loop.csv") << " using 2:3 every ::1 with lines lw 2 lc rgb '#909090' title 'true (MuJoCo)', "
      << file("closed_loop.csv") << " using 4:5 every ::1 with lines lw 1 lc rgb 'blue' title 'estimate', "
      << file("open_loop.csv") << " using 2:3 every ::1 with lines lw 1 dt 2 lc rgb 'red' title 'open loop (true)'\n"
      << "set output; set size noratio\n";
  return g.str();
}

#ifdef QUADTRACK_WITH_VISION
// Frames to an MP4 (OpenCV's mp4v), through a partial file renamed when complete.
std::string writeVideo(const std::string& path, const std::vector<cv::Mat>& frames, double fps) {
  if (frames.empty()) return "no frames";
  const std::string partial = path + ".partial.mp4";
  cv::VideoWriter writer(partial, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, frames.front().size());
  if (!writer.isOpened()) return "OpenCV's VideoWriter cannot open " + partial + " (mp4v)";
  for (const cv::Mat& f : frames) writer.write(f);
  writer.release();
  if (std::rename(partial.c_str(), path.c_str()) != 0) return "cannot rename " + partial;
  return "";
}

// Frames to an MP4 as they come (the closed loop's animation: a long walk's
// frames are not held in memory), in a scratch file moved into the results
// folder when the walk writes its files.
class StreamedVideo {
 public:
  explicit StreamedVideo(double fps)
      : fps_(fps),
        scratch_((std::filesystem::temp_directory_path() /
                  ("quadtrack_" + std::to_string(::getpid()) + "_closed_loop.partial.mp4")).string()) {}
  ~StreamedVideo() { std::remove(scratch_.c_str()); }
  void add(const cv::Mat& frame) {
    if (!writer_.isOpened() && error_.empty()) {
      writer_.open(scratch_, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps_, frame.size());
      if (!writer_.isOpened()) error_ = "OpenCV's VideoWriter cannot open " + scratch_ + " (mp4v)";
    }
    if (writer_.isOpened()) writer_.write(frame), ++frames_;
  }
  // Empty when the video is at `path`.
  std::string moveTo(const std::string& path) {
    if (!error_.empty()) return error_;
    if (frames_ == 0) return "no frames";
    writer_.release();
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

 private:
  double fps_;
  std::string scratch_, error_;
  cv::VideoWriter writer_;
  int frames_ = 0;
};
#endif

// MuJoCo's own view of the simulated walk: real time for the first seconds,
// then one frame per gait cycle. Empty error when written.
std::string physicsAnimation(const std::string& path, const physics::PhysicsRobot& robot,
                             const physics::PhysicsWalkResult& w, double cycle_s, std::string* renderer,
                             int* frames_out) {
#ifdef QUADTRACK_WITH_VISION
  constexpr double kFps = 25.0, kDetail_s = 8.0;
  try {
    physics::ViewParams view;
    view.width = 640;
    view.height = 480;
    physics::OffscreenRenderer r(robot, view);
    *renderer = r.description();
    std::vector<cv::Mat> frames;
    double next = 0.0;
    for (std::size_t k = 0; k < w.samples.size(); ++k) {
      const physics::PhysicsSample& s = w.samples[k];
      if (s.t_s + 1e-9 < next && k + 1 != w.samples.size()) continue;
      next += s.t_s < kDetail_s ? 1.0 / kFps : cycle_s;
      const physics::RgbImage img = r.render(s.qpos);
      cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      frames.push_back(bgr);
    }
    *frames_out = static_cast<int>(frames.size());
    return writeVideo(path, frames, kFps);
  } catch (const std::exception& e) {
    return e.what();
  }
#else
  (void)path, (void)robot, (void)w, (void)cycle_s, (void)renderer, (void)frames_out;
  return "not built (the video needs OpenCV: QUADTRACK_WITH_VISION)";
#endif
}

std::string fixed(double v, int digits = 4) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

void registerPhysicsCommands(Registry& registry) {
  CLI::App* group = commandGroup(registry.app, "export", "Write a description in another tool's format");
  CLI::App* mjcf = group->add_subcommand(
      "mjcf", "The robot as a MuJoCo model (MJCF XML) on a floor plane, for MuJoCo's own viewer");
  struct Opts {
    std::string robot, out = "robot.xml";
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  mjcf->add_option("--robot", o->robot, "Robot YAML with an optional physics section (default: the default robot)");
  mjcf->add_option("--out", o->out, "MJCF file to write")->capture_default_str();
  mjcf->add_flag("--json", o->json, "Print the model's summary as JSON");
  mjcf->callback([&registry, o] {
    registry.select([o](Streams& s) {
      const PhysicsInputs in = loadPhysicsInputs(o->robot);
      const physics::PhysicsRobot robot = physics::physicsRobot(in.robot, in.physics);
      // Loaded by MuJoCo before it is written: a file that MuJoCo refuses is never left behind.
      const physics::Simulation sim(robot);
      io::writeFileAtomic(o->out, sim.mjcf());
      const double mass = physics::totalMass(robot);
      if (o->json) {
        s.out << json{{"file", o->out},
                      {"robot", in.source},
                      {"legs", robot.legs.size()},
                      {"hinge_joints", 3 * robot.legs.size()},
                      {"actuators", sim.actuatorCount()},
                      {"total_mass", mass},
                      {"standing_height", robot.body.standing_height_m},
                      {"timestep", robot.physics.timestep_s}}
                     .dump(2)
              << "\n";
      } else {
        s.out << "quadtrack export mjcf: " << o->out << " (robot " << in.source << "): "
              << robot.legs.size() << " legs, " << 3 * robot.legs.size() << " limited hinge joints, "
              << sim.actuatorCount() << " servos (position kp " << formatNumber(robot.physics.kp_N_m_rad)
              << " N m/rad, velocity kv " << formatNumber(robot.physics.kv_N_m_s_rad)
              << " N m s/rad), total mass " << formatNumber(mass) << " kg\n";
      }
      return kExitOk;
    });
  });

  // --- walk --physics / --camera / --closed-loop ------------------------------
  CLI::App* walk = registry.app.get_subcommand("walk");
  struct WalkOpts {
    std::string physics, camera, palette;
    bool closed_loop = false, no_heading_feedback = false;
    double noise = 0.0, frame_rate = 30.0;
    unsigned long seed = 0;
    int replan_every = 10;
  };
  auto w = std::make_shared<WalkOpts>();
  walk->add_option("--physics", w->physics, "Walk under rigid-body physics: 'mujoco' (the robot file's physics section)");
  walk->add_option("--camera", w->camera,
                   "Ceiling camera YAML: watch the walk under physics (render and detect every frame), "
                   "with --closed-loop replan from its estimate");
  walk->add_flag("--closed-loop", w->closed_loop, "Close the loop through the camera (needs --camera)");
  walk->add_option("--palette", w->palette, "Palette YAML of the camera's renderer and detector (default: built-in)");
  walk->add_option("--noise", w->noise, "Camera pixel noise, sigma in grey levels")->capture_default_str();
  walk->add_option("--seed", w->seed, "Seed of the camera noise")->capture_default_str();
  walk->add_option("--frame-rate", w->frame_rate, "Camera frames per simulated second [Hz]")->capture_default_str();
  walk->add_option("--replan-every", w->replan_every, "Crab steps walked between replans")->capture_default_str();
  walk->add_flag("--no-heading-feedback", w->no_heading_feedback,
                 "Camera positions only: the heading from motion even when the marker shows it (for comparison)");
  WalkExtension extension;
  extension.file_names = {"physics.csv", "slip.csv", "physics.mp4", "closed_loop.csv", "open_loop.csv",
                          "closed_loop.mp4", "physics_com_path.png", "physics_slip.png",
                          "closed_loop_estimate.png", "plot/physics.gp", "plot/physics.gp.log"};
  extension.check = [w](const app::WalkInputs&) {
    if (!w->physics.empty() && w->physics != "mujoco")
      throw ParamError("--physics", "'mujoco'", "'" + w->physics + "'");
    if (w->closed_loop && w->camera.empty())
      throw ParamError("--closed-loop", "a camera to close the loop through (--camera C.yaml)", "none");
    requirePositive("--frame-rate", w->frame_rate);
    if (w->replan_every <= 0)
      throw ParamError("--replan-every", "a number of crab steps > 0", std::to_string(w->replan_every));
    requireNonNegative("--noise", w->noise);
#ifndef QUADTRACK_WITH_LOOP
    if (!w->camera.empty())
      throw ParamError("--camera", "a build with vision (QUADTRACK_WITH_VISION) for the camera's loop", "none");
#endif
  };
  extension.run = [w](const app::WalkInputs& in, const app::WalkOutcome& outcome,
                      bool figures) -> std::optional<WalkAddition> {
    if (w->physics.empty() && w->camera.empty()) return std::nullopt;
    physics::PhysicsParams params;
    if (!in.robot_path.empty()) params = physics::loadPhysicsParams(in.robot_path);
    const physics::PhysicsRobot robot = physics::physicsRobot(in.robot, params);
    WalkAddition add;
    auto result = std::make_shared<physics::PhysicsWalkResult>();
    const Eigen::Vector2d goal = in.scenario.goal_W;
    std::vector<std::pair<std::string, std::string>> texts;
    auto frames = std::make_shared<std::vector<std::vector<std::uint8_t>>>();
    bool loop_files = false;
#ifdef QUADTRACK_WITH_LOOP
    auto loop_video = std::make_shared<StreamedVideo>(15.0);
#endif
    if (w->camera.empty()) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = cpuSeconds();
      *result = physics::simulateWalkPhysics(in.robot, outcome.walk.schedule, params, in.options);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu = cpuSeconds() - c0;
      add.extras.walk_fields["physics"] = physicsJson(robot, result->report, wall, cpu, goal);
    } else {
#ifdef QUADTRACK_WITH_LOOP
      const vision::CameraModel camera = vision::loadCamera(w->camera);
      const vision::Palette palette = w->palette.empty() ? vision::defaultPalette() : vision::loadPalette(w->palette);
      loop::ClosedLoopParams lp;
      lp.frame_rate_hz = w->frame_rate;
      lp.replan_every = w->replan_every;
      lp.camera.noise_sigma = w->noise;
      lp.camera.seed = w->seed;
      lp.heading_feedback = !w->no_heading_feedback;
      lp.animation_every = figures ? std::max(1, static_cast<int>(std::lround(w->frame_rate / 5.0))) : 0;
      lp.animation_sink = [loop_video](const cv::Mat& frame) { loop_video->add(frame); };
      auto run = [&](bool closed) {
        loop::ClosedLoopParams p = lp;
        p.closed = closed;
        if (!closed) p.animation_every = w->closed_loop ? 0 : lp.animation_every;
        const auto t0 = std::chrono::steady_clock::now();
        loop::ClosedLoopResult r = loop::runScenarioLoop(in.robot, params, in.scenario, camera, palette, p);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return std::make_pair(std::move(r), wall);
      };
      auto open = run(false);
      std::optional<std::pair<loop::ClosedLoopResult, double>> closed;
      if (w->closed_loop) closed = run(true);
      const loop::ClosedLoopResult& main = closed ? closed->first : open.first;
      const double main_wall = closed ? closed->second : open.second;
      *result = main.physics;
      add.extras.walk_fields["physics"] = physicsJson(robot, main.physics.report, main_wall, main.cpu_time_s, goal);
      json clearances = json::array();
      for (const loop::ObstacleClearance& c : main.clearances)
        clearances.push_back({{"obstacle", c.obstacle}, {"moving", c.moving}, {"min_clearance", c.min_clearance_m}, {"t", c.t_s}});
      add.extras.walk_fields["closed_loop"] = {
          {"closed", w->closed_loop},
          {"frames", main.frames},
          {"replans", main.replans},
          {"max_estimation_error", main.max_estimation_error_m},
          {"mean_estimation_error", main.mean_estimation_error_m},
          {"max_heading_error", main.max_heading_error_rad},
          {"mean_heading_error", main.mean_heading_error_rad},
          {"final_heading_error", main.final_heading_error_rad},
          {"heading_source", main.heading_from_marker ? "marker" : "motion"},
          {"heading_measurements", main.heading_measurements},
          {"max_yaw", main.max_yaw_rad},
          {"final_yaw", main.final_yaw_rad},
          {"open_loop_final_heading_error", open.first.final_heading_error_rad},
          {"final_distance", main.final_distance_m},
          {"reached", main.reached},
          {"open_loop_final_distance", open.first.final_distance_m},
          {"missed_frames", main.missed},
          {"rejected_measurements", main.rejected},
          {"clearances", clearances},
          {"walk_time", main.walk_time_s},
          {"real_time_factor", main.cpu_time_s > 0 ? json(main.walk_time_s / main.cpu_time_s) : json(nullptr)},
          {"frame_ms", {{"render", main.mean_render_ms}, {"detect", main.mean_detect_ms}, {"estimate", main.mean_estimate_ms}}},
          {"camera", w->camera},
          {"noise", w->noise},
          {"seed", w->seed},
          {"frame_rate", w->frame_rate},
          {"replan_every", w->replan_every}};
      auto estimatesCsv = [](const loop::ClosedLoopResult& r) {
        std::ostringstream c;
        c << std::setprecision(9) << "t,true_x,true_y,estimate_x,estimate_y,true_heading,estimate_heading,seen\n";
        for (const loop::EstimateSample& e : r.estimates)
          c << e.t_s << "," << e.true_W_m.x() << "," << e.true_W_m.y() << "," << e.estimate_W_m.x() << ","
            << e.estimate_W_m.y() << "," << e.true_heading_rad << "," << e.estimate_heading_rad << "," << (e.seen ? 1 : 0) << "\n";
        return c.str();
      };
      texts.emplace_back("closed_loop.csv", estimatesCsv(main));
      texts.emplace_back("open_loop.csv", estimatesCsv(open.first));
      loop_files = true;
      std::ostringstream line;
      line << "camera: " << main.frames << " frames at " << formatNumber(w->frame_rate) << " Hz, noise "
           << formatNumber(w->noise) << " grey levels; estimate error max " << fixed(main.max_estimation_error_m)
           << " m, mean " << fixed(main.mean_estimation_error_m) << " m; heading error max "
           << fixed(main.max_heading_error_rad) << " rad, final " << fixed(main.final_heading_error_rad) << " rad (from the "
           << (main.heading_from_marker ? "marker" : "motion") << "); body yaw max " << fixed(main.max_yaw_rad) << " rad; "
           << main.replans << " replans";
      add.lines.push_back(line.str());
      std::ostringstream cmp;
      cmp << "goal:  closed loop CoM " << (closed ? fixed(closed->first.final_distance_m) : std::string("-"))
          << " m from it, open loop " << fixed(open.first.final_distance_m) << " m (same physics, seed "
          << w->seed << ")";
      add.lines.push_back(cmp.str());
      for (const loop::ObstacleClearance& c : main.clearances)
        add.lines.push_back("       obstacle " + std::to_string(c.obstacle) + (c.moving ? " (moving)" : "") +
                            ": min clearance " + fixed(c.min_clearance_m) + " m at t = " + fixed(c.t_s, 2) + " s");
      std::ostringstream perf;
      perf << "       per frame: render " << fixed(main.mean_render_ms, 3) << " ms, detect " << fixed(main.mean_detect_ms, 3)
           << " ms, estimate " << fixed(main.mean_estimate_ms, 3) << " ms; "
           << fixed(main.cpu_time_s > 0 ? main.walk_time_s / main.cpu_time_s : 0.0, 1) << "x real time (CPU)";
      add.lines.push_back(perf.str());
#endif
    }
    const physics::PhysicsReport& r = result->report;
    std::ostringstream line;
    line << "physics: MuJoCo " << (r.fell ? "FELL" : "did not fall") << "; max roll " << fixed(r.max_roll_rad)
         << " rad, pitch " << fixed(r.max_pitch_rad) << " rad; foot slip max " << fixed(r.max_foot_slip_m)
         << " m, mean " << fixed(r.mean_foot_slip_m) << " m; CoM " << fixed(r.path_deviation_m)
         << " m from the kinematic path at most; contact margin min " << fixed(r.min_contact_margin_m)
         << " m; stance normal force min " << fixed(r.min_stance_normal_force_N, 3) << " N";
    if (r.stance_contact_losses > 0)
      line << " (a stance foot off the floor " << r.stance_contact_losses << " times, longest "
           << fixed(1e3 * r.longest_stance_contact_loss_s, 0) << " ms, " << fixed(1e3 * r.stance_contact_loss_time_s, 0)
           << " ms in all, every one within " << (std::isfinite(r.stance_contact_loss_lead_s) ? fixed(1e3 * r.stance_contact_loss_lead_s, 0) + " ms" : std::string("-"))
           << " before that foot's lift-off)";
    line << "; servos max " << fixed(r.max_joint_torque_N_m, 3) << " N m at t = " << fixed(r.max_joint_torque_time_s, 3)
         << " s, " << fixed(r.max_joint_speed_rad_s, 2) << " rad/s at t = " << fixed(r.max_joint_speed_time_s, 3) << " s";
    add.lines.insert(add.lines.begin(), line.str());
    texts.emplace_back("physics.csv", physicsCsv(*result, robot.legs.size()));
    texts.emplace_back("slip.csv", slipCsv(*result, robot));
    const double cycle = in.robot.gait.cycle_time_s;
    auto error = std::make_shared<std::string>();
    add.extras.write = [texts, result, robot, cycle, error, loop_files
#ifdef QUADTRACK_WITH_LOOP
                        , loop_video
#endif
    ](const std::string& dir, bool draw) {
      std::vector<std::string> files;
      for (const auto& [name, content] : texts) {
        io::writeFileAtomic(io::joinPath(dir, name), content);
        files.push_back(io::joinPath(dir, name));
      }
      if (!draw) return files;
      const std::string abs = std::filesystem::absolute(dir).lexically_normal().string();
      std::vector<std::string> names = {"physics_com_path.png", "physics_slip.png"};
      if (loop_files) names.push_back("closed_loop_estimate.png");
      const app::FigureReport fig = app::runGnuplotScript(abs, dir, "physics.gp", physicsScript(loop_files), names);
      files.insert(files.end(), fig.files.begin(), fig.files.end());
      if (!fig.drawn) *error = "quadtrack walk: physics figures not drawn: " + fig.error;
      std::string renderer;
      int count = 0;
      const std::string video = io::joinPath(dir, "physics.mp4");
      const std::string why = physicsAnimation(video, robot, *result, cycle, &renderer, &count);
      if (why.empty()) files.push_back(video);
      else if (error->empty()) *error = "quadtrack walk: physics animation not written: " + why;
#ifdef QUADTRACK_WITH_LOOP
      if (loop_files) {
        const std::string path = io::joinPath(dir, "closed_loop.mp4");
        const std::string why_loop = loop_video->moveTo(path);
        if (why_loop.empty()) files.push_back(path);
        else if (error->empty()) *error = "quadtrack walk: camera animation not written: " + why_loop;
      }
#endif
      return files;
    };
    add.error_ptr = error;
    return add;
  };
  registry.walk_extensions.push_back(std::move(extension));
}

}  // namespace quadtrack::cli
