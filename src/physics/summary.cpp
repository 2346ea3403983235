#include "quadtrack/physics/summary.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/common/cpu_time.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/csv_writer.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::physics {

namespace {

using nlohmann::json;

std::string fixed(double v, int digits = 4) { return formatFixed(v, digits); }

constexpr int kCsvDigits = 9;

template <typename Archive>
void describeModel(Archive& a, const std::string& file, const std::string& source, const PhysicsRobot& robot,
                   int actuators) {
  using outputs::field;
  a(field("file", file).doc("the MJCF file written"));
  a(field("robot", source).doc("the robot file"));
  a(field("legs", robot.legs.size()).atLeast(1));
  a(field("hinge_joints", 3 * robot.legs.size()));
  a(field("actuators", actuators).nonNegative());
  a(field("total_mass", totalMass(robot)).positive().unit("kg"));
  a(field("standing_height", robot.body.standing_height_m).unit("m"));
  a(field("timestep", robot.physics.timestep_s).positive().unit("s"));
}

}  // namespace

json modelJson(const std::string& file, const std::string& source, const PhysicsRobot& robot,
               const Simulation& sim) {
  const int actuators = sim.actuatorCount();
  return io::outputJson([&](auto& a) { describeModel(a, file, source, robot, actuators); });
}

io::OutputFormat modelOutputFormat() {
  return {"export-mjcf", "quadtrack export mjcf --json",
          "The MJCF model written for MuJoCo (docs/commands/physics.md).", [] {
            const std::string none;
            const PhysicsRobot robot;
            return io::OutputSchema::described(
                [&](io::OutputSchema& a) { describeModel(a, none, none, robot, 0); });
          }};
}

std::string modelReport(const std::string& file, const std::string& source,
                        const PhysicsRobot& robot, const Simulation& sim) {
  std::ostringstream s;
  s << "quadtrack export mjcf: " << file << " (robot " << source << "): " << robot.legs.size()
    << " legs, " << 3 * robot.legs.size() << " limited hinge joints, " << sim.actuatorCount()
    << " servos (position kp " << formatNumber(robot.physics.kp_N_m_rad) << " N m/rad, velocity kv "
    << formatNumber(robot.physics.kv_N_m_s_rad) << " N m s/rad), total mass "
    << formatNumber(totalMass(robot)) << " kg\n";
  return s.str();
}

std::string PhysicsWalkSummary::briefReport() const {
  const PhysicsReport& r = walk.report;
  std::ostringstream line;
  line << "physics: MuJoCo " << (r.fell ? "FELL" : "did not fall") << "; max roll "
       << fixed(r.max_roll_rad) << " rad, pitch " << fixed(r.max_pitch_rad)
       << " rad; foot slip max " << fixed(r.max_foot_slip_m) << " m, mean "
       << fixed(r.mean_foot_slip_m) << " m; CoM " << fixed(r.path_deviation_m)
       << " m from the kinematic path at most; contact margin min "
       << fixed(r.min_contact_margin_m) << " m; stance normal force min "
       << fixed(r.min_stance_normal_force_N, 3) << " N";
  if (r.stance_contact_losses > 0)
    line << " (a stance foot off the floor " << r.stance_contact_losses << " times, longest "
         << fixed(1e3 * r.longest_stance_contact_loss_s, 0) << " ms, "
         << fixed(1e3 * r.stance_contact_loss_time_s, 0) << " ms in all, every one within "
         << (std::isfinite(r.stance_contact_loss_lead_s)
                 ? fixed(1e3 * r.stance_contact_loss_lead_s, 0) + " ms"
                 : std::string("-"))
         << " before that foot's lift-off)";
  line << "; servos max " << fixed(r.max_joint_torque_N_m, 3) << " N m at t = "
       << fixed(r.max_joint_torque_time_s, 3) << " s, " << fixed(r.max_joint_speed_rad_s, 2)
       << " rad/s at t = " << fixed(r.max_joint_speed_time_s, 3) << " s";
  return line.str();
}

namespace {

template <typename Archive>
void describePhysicsWalk(Archive& a, const PhysicsWalkSummary& summary) {
  using outputs::field;
  using outputs::object;
  const PhysicsReport& r = summary.walk.report;
  const PhysicsRobot& robot = summary.robot;
  // Which servo: the leg's name and the joint, 1-based as in the robot file's links.
  const auto jointAt = [&robot](int leg, int joint) {
    return [&robot, leg, joint](auto& o) {
      o(field("leg", outputs::nameAt(robot.legs, leg)));
      o(field("joint", joint + 1).in(1, 3));
    };
  };
  const std::optional<std::string> weakest_leg =
      r.min_stance_normal_force_leg ? std::optional(outputs::nameAt(robot.legs, *r.min_stance_normal_force_leg))
                                    : std::nullopt;
  const std::optional<std::string> no_margin =
      std::isfinite(r.min_contact_margin_m)
          ? std::nullopt
          : std::optional("no foot touched the floor at t = " + formatNumber(r.min_margin_time_s) + " s");
  a(field("engine", std::string("mujoco")).choices({"mujoco"}));
  a(field("fell", r.fell));
  a(field("fell_time", r.fell_time_s).finiteOrNull().unit("s").doc("null when it did not fall"));
  a(field("max_roll", r.max_roll_rad).nonNegative().unit("rad"));
  a(field("max_pitch", r.max_pitch_rad).nonNegative().unit("rad"));
  a(field("max_foot_slip", r.max_foot_slip_m).nonNegative().unit("m"));
  a(field("mean_foot_slip", r.mean_foot_slip_m).nonNegative().unit("m"));
  a(field("path_deviation", r.path_deviation_m).nonNegative().unit("m"));
  a(field("final_deviation", r.final_deviation_m).nonNegative().unit("m"));
  a(field("min_contact_margin", r.min_contact_margin_m)
        .finiteOrNull()
        .unit("m")
        .doc("signed distance of the robot's CoM to the hull of the feet in contact (a segment or a "
             "point for fewer than three: negative, no inside); null when no foot touched "
             "(min_contact_margin_why_null)"));
  a(field("min_contact_margin_why_null", no_margin));
  a(field("min_margin_time", r.min_margin_time_s).nonNegative().unit("s"));
  a(field("min_stance_normal_force", r.min_stance_normal_force_N)
        .finiteOrNull()
        .nonNegative()
        .unit("N")
        .doc("null without a stance sample past its load transfer"));
  a(field("min_stance_normal_force_time", r.min_stance_normal_force_time_s).nonNegative().unit("s"));
  a(field("min_stance_normal_force_leg", weakest_leg).doc("hip name, null without stance samples"));
  a(field("stance_contact_losses", r.stance_contact_losses)
        .nonNegative()
        .doc("runs of samples with a stance foot (past its 50 ms load transfer) off the floor"));
  a(field("longest_stance_contact_loss", r.longest_stance_contact_loss_s).nonNegative().unit("s"));
  a(field("stance_contact_loss_time", r.stance_contact_loss_time_s).nonNegative().unit("s").doc("all losses together"));
  a(field("stance_contact_loss_lead", r.stance_contact_loss_lead_s)
        .finiteOrNull()
        .nonNegative()
        .unit("s")
        .doc("longest time from a stance's first loss to that foot's lift-off; null for a loss in the "
             "stance the walk ends in"));
  a(field("touch_downs", r.contacts).nonNegative());
  a(field("max_joint_torque", r.max_joint_torque_N_m)
        .nonNegative()
        .unit("N m")
        .doc("of MuJoCo's servos, over joints and samples"));
  a(field("max_joint_torque_time", r.max_joint_torque_time_s).nonNegative().unit("s"));
  a(object("max_joint_torque_at", jointAt(r.max_joint_torque_leg, r.max_joint_torque_joint)));
  a(field("max_joint_speed", r.max_joint_speed_rad_s)
        .nonNegative()
        .unit("rad/s")
        .doc("of MuJoCo's servos, over joints and samples"));
  a(field("max_joint_speed_time", r.max_joint_speed_time_s).nonNegative().unit("s"));
  a(object("max_joint_speed_at", jointAt(r.max_joint_speed_leg, r.max_joint_speed_joint)));
  a(field("final_distance", (r.final_com_W_m.head<2>() - summary.goal_W).norm()).nonNegative().unit("m"));
  a(field("simulated_time", r.simulated_time_s).nonNegative().unit("s"));
  a(field("wall_time", summary.wall_time_s).nonNegative().unit("s"));
  a(field("cpu_time", summary.cpu_time_s).nonNegative().unit("s"));
  a(field("real_time_factor", r.simulated_time_s / summary.cpu_time_s)
        .nullUnless(summary.cpu_time_s > 0)
        .nonNegative()
        .doc("simulated / CPU time; null when no CPU time was measured"));
  a(object("model", [&](auto& m) {
    m(field("kp", robot.physics.kp_N_m_rad).nonNegative().unit("N m/rad"));
    m(field("kv", robot.physics.kv_N_m_s_rad).nonNegative().unit("N m s/rad"));
    m(field("friction", robot.physics.friction).nonNegative());
    m(field("timestep", robot.physics.timestep_s).nonNegative().unit("s"));
    m(field("total_mass", totalMass(robot)).nonNegative().unit("kg"));
  }));
}

}  // namespace

json PhysicsWalkSummary::toJson() const {
  return io::outputJson([&](auto& a) { describePhysicsWalk(a, *this); });
}

io::OutputSection PhysicsWalkSummary::outputSection() {
  const PhysicsWalkSummary summary;
  return io::outputSection("walk --physics mujoco or --camera (docs/commands/physics.md)",
                           [&](io::OutputSchema& a) { describePhysicsWalk(a, summary); });
}

std::string PhysicsWalkSummary::samplesCsv() const {
  const std::size_t legs = robot.legs.size();
  std::vector<std::string> header = {"t",          "com_x", "com_y", "com_z", "plan_com_x",
                                     "plan_com_y", "roll",  "pitch", "yaw",   "contact_margin"};
  for (std::size_t i = 0; i < legs; ++i) {
    header.push_back("contact" + std::to_string(i));
    header.push_back("normal_force" + std::to_string(i));
  }
  io::CsvWriter csv(header);
  for (const PhysicsSample& s : walk.samples) {
    csv.number(s.t_s, kCsvDigits).numbers(s.com_body_W_m, kCsvDigits);
    csv.number(s.com_plan_W_m.x(), kCsvDigits).number(s.com_plan_W_m.y(), kCsvDigits);
    csv.number(s.roll_rad, kCsvDigits).number(s.pitch_rad, kCsvDigits).number(s.yaw_rad, kCsvDigits);
    // An empty cell without a foot in contact: no support polygon (docs/commands/physics.md)
    if (std::isfinite(s.contact_margin_m))
      csv.number(s.contact_margin_m, kCsvDigits);
    else
      csv.none();
    for (std::size_t i = 0; i < legs; ++i)
      csv.integer(s.in_contact[i] ? 1 : 0).number(s.normal_force_N[i], kCsvDigits);
    csv.endRow();
  }
  return csv.take();
}

std::string PhysicsWalkSummary::slipCsv() const {
  io::CsvWriter csv({"stay", "leg", "t_touch_down", "t_lift_off", "slip"});
  for (std::size_t k = 0; k < walk.contacts.size(); ++k) {
    const FootContact& f = walk.contacts[k];
    csv.integer(static_cast<long long>(k)).text(robot.legs[f.leg].name);
    csv.number(f.t_begin_s, kCsvDigits).number(f.t_end_s, kCsvDigits).number(f.slip_m, kCsvDigits);
    csv.endRow();
  }
  return csv.take();
}

PhysicsWalkSummary walkUnderPhysics(const RobotDescription& robot, const GaitSchedule& schedule,
                                    const PhysicsParams& physics, const WalkOptions& options,
                                    const Eigen::Vector2d& goal_W) {
  PhysicsWalkSummary s;
  s.robot = physicsRobot(robot, physics);
  s.goal_W = goal_W;
  s.cycle_time_s = robot.gait.cycle_time_s;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpuSeconds();
  s.walk = simulateWalkPhysics(robot, schedule, physics, options);
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.cpu_time_s = cpuSeconds() - c0;
  return s;
}

std::vector<std::string> figureNames(bool closed_loop) {
  std::vector<std::string> names = {"physics_com_path.png", "physics_slip.png"};
  if (closed_loop) names.push_back("closed_loop_estimate.png");
  return names;
}

std::string figuresScript(bool closed_loop) {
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

std::string writeAnimation(const std::string& path, const PhysicsWalkSummary& summary,
                           const FrameEncoder& encode) {
  if (!encode) return "not built (the video needs OpenCV: QUADTRACK_WITH_VISION)";
  constexpr double kFps = 25.0, kDetail_s = 8.0;
  try {
    ViewParams view;
    view.width = 640;
    view.height = 480;
    OffscreenRenderer renderer(summary.robot, view);
    const std::unique_ptr<FrameStream> video = encode(path, kFps);
    const std::vector<PhysicsSample>& samples = summary.walk.samples;
    double next = 0.0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const PhysicsSample& s = samples[k];
      if (s.t_s + 1e-9 < next && k + 1 != samples.size()) continue;
      next += s.t_s < kDetail_s ? 1.0 / kFps : summary.cycle_time_s;
      video->add(renderer.render(s.qpos));
    }
    return video->finish();
  } catch (const std::exception& e) {
    return e.what();
  }
}

app::ResultFiles walkFiles(const PhysicsWalkSummary& summary, const FrameEncoder& encode) {
  app::ResultFiles files;
  files.texts = {{"physics.csv", summary.samplesCsv()}, {"slip.csv", summary.slipCsv()}};
  files.figures_label = "physics figures";
  files.script_name = "physics.gp";
  files.script = figuresScript(false);
  files.figures = figureNames(false);
  auto shared = std::make_shared<const PhysicsWalkSummary>(summary);
  files.videos.push_back({"physics.mp4", "physics animation", [shared, encode](const std::string& path) {
                            return writeAnimation(path, *shared, encode);
                          }});
  return files;
}

}  // namespace quadtrack::physics
