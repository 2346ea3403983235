#include "quadtrack/app/walk_job.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <exception>
#include <thread>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/io/walk_results.hpp"
#include "quadtrack/walk/stability.hpp"

namespace quadtrack::app {

namespace fs = std::filesystem;

namespace {

constexpr int kMarginZoomCycles = 4;  // the margin figure's close-up

// A name as gnuplot's enhanced text shows it (an underscore is a subscript).
std::string label(const std::string& name) {
  std::string out;
  for (char c : name) {
    if (c == '_' || c == '^' || c == '{' || c == '}' || c == '@' || c == '&' || c == '~') out += '\\';
    if (c == '\'') {
      out += "''";
      continue;
    }
    out += c;
  }
  return out;
}

std::string polygonsDat(const std::vector<std::vector<Eigen::Vector2d>>& polygons) {
  std::ostringstream out;
  out << "# x y: support polygon (closed) at each leg lift, blank-line separated\n";
  for (const std::vector<Eigen::Vector2d>& p : polygons) {
    for (const Eigen::Vector2d& v : p) out << v.x() << ' ' << v.y() << '\n';
    if (!p.empty()) out << p.front().x() << ' ' << p.front().y() << '\n';
    out << '\n';
  }
  return out.str();
}

std::string pathDat(const std::vector<Eigen::Vector2d>& path) {
  std::ostringstream out;
  out << "# x y: planned path\n";
  out.precision(10);
  for (const Eigen::Vector2d& p : path) out << p.x() << ' ' << p.y() << '\n';
  return out.str();
}

std::string footholdsDat(const GaitSchedule& s) {
  std::ostringstream out;
  out << "# x y: every foothold of every leg\n";
  out.precision(10);
  for (const std::vector<Foothold>& fs : s.footholds)
    for (const Foothold& f : fs) out << f.p_W.x() << ' ' << f.p_W.y() << '\n';
  return out.str();
}

std::string comDat(const WalkResult& w) {
  std::ostringstream out;
  out << "# x y: the CoM's floor path (recorded samples)\n";
  out.precision(10);
  for (const WalkSample& s : w.samples) out << s.com_W.x() << ' ' << s.com_W.y() << '\n';
  return out.str();
}

// The figures' columns of feet.csv and joints.csv, small enough for gnuplot to
// read in a fraction of the time the whole CSV files take (the paper walk's
// feet.csv is 43 MB).
std::string errorDat(const WalkResult& w) {
  std::ostringstream out;
  out << "# t |e| per leg (eq. 12), in the hips' order\n";
  out.precision(8);
  for (const WalkSample& s : w.samples) {
    out << s.t_s;
    for (const LegSample& l : s.legs) out << ' ' << l.e_H.norm();
    out << '\n';
  }
  return out.str();
}

std::string jointsDat(const WalkResult& w) {
  std::ostringstream out;
  out << "# t q1 q2 q3 of the first leg [rad]\n";
  out.precision(8);
  for (const WalkSample& s : w.samples) {
    const Eigen::Vector3d& q = s.legs[0].q_rad;
    out << s.t_s << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << '\n';
  }
  return out.str();
}

std::string script(const WalkInputs& in, const WalkOutcome& o) {
  const auto file = [](const std::string& name) { return gnuplotPath(name); };
  const auto png = [](const std::string& name) { return gnuplotOutput(name); };
  const RobotDescription& r = in.robot;
  std::ostringstream g;
  g << "# quadtrack walk figures; redraw with: gnuplot <results>/plot/walk.gp\n"
    << "set terminal pngcairo size 1000,800 enhanced font 'DejaVu Sans,11'\n"
    << "set key outside right top box opaque; set grid\n"
    << "set output " << png("walk_top_view.png") << "\n"
    << "set title 'walk: path, footholds and the support polygon at each leg lift (top view)'\n"
    << "set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n";
  int id = 1;
  for (const CircleObstacle& ob : in.scenario.obstacles)
    g << "set object " << id++ << " circle at " << ob.center_W.x() << "," << ob.center_W.y()
      << " size " << std::max(ob.radius_m, 0.03) << " fc rgb 'black' fs solid 1.0 front\n";
  g << "set datafile separator whitespace\n"
    << "plot " << file("plot/walk_support.dat")
    << " using 1:2 with lines lw 0.5 lc rgb '#90c0ff' title 'support polygons at lifts', "
    << file("plot/walk_path.dat") << " using 1:2 with lines lw 1 dt 2 lc rgb '#808080' title 'planned path', "
    << file("plot/walk_footholds.dat")
    << " using 1:2 with points pt 7 ps 0.3 lc rgb '#c00000' title 'footholds', "
    << file("plot/walk_com.dat") << " using 1:2 with lines lw 1.5 lc rgb 'black' title 'CoM'\n"
    << "set output; unset object; set size noratio; set datafile separator ','\n"
    << "set output " << png("walk_margin.png") << "\n"
    << "set multiplot layout 2,1 title 'static stability margin (McGhee-Frank): signed "
       "distance of the CoM to the support polygon'\n"
    << "set xlabel 't [s]'; set ylabel 'margin [m]'\n"
    << "margin_plot = \"plot " << file("body.csv")
    << " using 1:7 every ::1 with lines lw 1 title 'margin', " << r.gait.min_margin_m
    << " with lines dt 2 lc rgb 'red' title 'gait.min\\\\_margin', 0 with lines lc rgb 'black' "
       "notitle\"\n"
    << "set title 'the whole walk'; eval margin_plot\n"
    << "set title 'the first " << kMarginZoomCycles << " cycles'; set xrange [0:"
    << kMarginZoomCycles * r.gait.cycle_time_s << "]; eval margin_plot\n"
    << "unset multiplot; set autoscale x; set output\n"
    << "set output " << png("walk_tracking_error.png") << "\n"
    << "set title 'tracking error |e| = |p_d - p_e| per leg (eq. 12)'\n"
    << "set ylabel '|e| [m]'; set logscale y; set format y '%.0e'\n"
    << "set datafile separator whitespace\n"
    << "plot ";
  for (int i = 0; i < kWalkLegs; ++i)
    g << (i ? ", " : "") << file("plot/walk_error.dat") << " using 1:" << i + 2
      << " with lines lw 1 title '" << label(r.robot.legs[i].name) << "'";
  g << "\nset output; unset logscale y; set format y '%g'\n"
    << "set output " << png("walk_joints.png") << "\n"
    << "set title 'joint angles of " << label(r.robot.legs[0].name) << "'\n"
    << "set ylabel 'angle [rad]'\n"
    << "plot for [i=2:4] " << file("plot/walk_joints.dat")
    << " using 1:i with lines lw 1.5 title sprintf('q_%d', i-1)\n"
    << "set output\n";
  (void)o;
  return g.str();
}

}  // namespace

WalkOutcome computeWalk(const WalkInputs& inputs) {
  validate(inputs.scenario);
  PlanResult p = plan(makeField(inputs.scenario), inputs.scenario.planner, inputs.scenario.start_W);
  std::vector<CrabStep> steps =
      discretizePath(p.path_W, walkStepLength(inputs.robot, inputs.scenario.step_r_m));
  return walkPlanned(inputs, std::move(p), std::move(steps));
}

WalkOutcome walkPlanned(const WalkInputs& inputs, PlanResult plan, std::vector<CrabStep> steps) {
  WalkOutcome o;
  o.plan = std::move(plan);
  o.steps = std::move(steps);
  o.walk_plan = WalkPlan{o.steps, inputs.scenario.goal_W, inputs.scenario.planner.goal_tolerance_m};
  o.walk = simulateWalk(inputs.robot, o.walk_plan, inputs.options);
  return o;
}

std::vector<std::vector<Eigen::Vector2d>> liftPolygons(const GaitSchedule& s) {
  std::vector<double> lifts;
  for (const std::vector<Foothold>& fs : s.footholds)
    for (const Foothold& f : fs)
      if (std::isfinite(f.t_lift_s)) lifts.push_back(f.t_lift_s);
  std::sort(lifts.begin(), lifts.end());
  std::vector<std::vector<Eigen::Vector2d>> polygons;
  for (double t : lifts) {
    const GaitState g = evaluate(s, t + 1e-9);
    std::vector<Eigen::Vector2d> feet;
    for (const FootState& f : g.feet)
      if (f.stance) feet.push_back(f.p_W.head<2>());
    polygons.push_back(supportPolygon(feet));
  }
  return polygons;
}

const std::vector<std::string>& walkFigureNames() {
  static const std::vector<std::string> names = {"walk_top_view.png", "walk_margin.png",
                                                 "walk_tracking_error.png", "walk_joints.png"};
  return names;
}

const std::vector<std::string>& walkFileNames() {
  static const std::vector<std::string> names = {
      "summary.json",         "body.csv",          "feet.csv",
      "joints.csv",           "footholds.csv",     kWalkAnimationName,
      "plot/walk_path.dat",   "plot/walk_support.dat", "plot/walk_footholds.dat",
      "plot/walk_com.dat",    "plot/walk_error.dat", "plot/walk_joints.dat",
      "plot/walk.gp",         "plot/walk.gp.log"};
  return names;
}

nlohmann::json walkSummary(const WalkInputs& inputs, const WalkOutcome& o,
                           const FigureReport* figures, const AnimationReport* animation) {
  using outputs::field;
  const double step_length_m = walkStepLength(inputs.robot, inputs.scenario.step_r_m);
  return io::outputJson([&](auto& a) {
    a(outputs::embedded("walk", "walk.schema.json",
                        [&] { return io::walkJson(inputs.robot, o.walk, step_length_m); }));
    a(outputs::embedded("plan", "plan.schema.json", [&] { return io::planJson(o.plan, o.steps.size()); }));
    a(outputs::object("inputs", [&](auto& i) {
      i(field("scenario", inputs.scenario_source));
      i(field("robot", inputs.robot_source));
      i(field("feed_forward", inputs.options.feed_forward));
      i(field("allow_unstable", inputs.options.allow_unstable));
      i(field("control_dt", inputs.robot.controller.dt_s).unit("s"));
      i(field("record_interval", inputs.options.record_interval_s).unit("s"));
      i(field("min_margin", inputs.robot.gait.min_margin_m).unit("m"));
      i(field("goal", inputs.scenario.goal_W).unit("m"));
    }));
    if (figures != nullptr) a(outputs::object("figures", [&](auto& f) { describeFigures(f, *figures); }));
    if (animation != nullptr) a(outputs::object("animation", [&](auto& f) { describeAnimation(f, *animation); }));
  });
}

WrittenWalk writeWalkFiles(const WalkInputs& inputs, const WalkOutcome& o,
                           io::ResultFolder& folder, bool draw_figures,
                           const WalkAnimator& animator) {
  // Everything goes into the staging folder and is named by its final path.
  const std::string& dir = folder.dir();
  WrittenWalk written;
  const auto put = [&](const std::string& name, const std::string& content) {
    io::writeFileAtomic(folder.file(name), content);
    written.files.push_back(folder.finalFile(name));
  };
  const RobotDescription& r = inputs.robot;
  put("body.csv", io::bodyCsv(r, o.walk));
  put("feet.csv", io::feetCsv(r, o.walk));
  put("joints.csv", io::jointsCsv(r, o.walk));
  put("footholds.csv", io::footholdsCsv(r, o.walk));
  if (!draw_figures) {
    written.figures.error = "not requested (--no-figures)";
    written.animation.error = "not requested (--no-figures)";
    return written;
  }
  io::ensureDirectory(folder.file("plot"));
  io::writeFileAtomic(folder.file("plot/walk_path.dat"), pathDat(o.plan.path_W));
  io::writeFileAtomic(folder.file("plot/walk_support.dat"),
                      polygonsDat(liftPolygons(o.walk.schedule)));
  io::writeFileAtomic(folder.file("plot/walk_footholds.dat"), footholdsDat(o.walk.schedule));
  io::writeFileAtomic(folder.file("plot/walk_com.dat"), comDat(o.walk));
  io::writeFileAtomic(folder.file("plot/walk_error.dat"), errorDat(o.walk));
  io::writeFileAtomic(folder.file("plot/walk_joints.dat"), jointsDat(o.walk));
  // The animation is encoded while gnuplot (a child process) draws: on two
  // cores the two take the time of the longer one.
  std::thread video;
  std::exception_ptr video_error;
  if (animator) {
    video = std::thread([&] {
      try {
        written.animation = animator(folder.file(kWalkAnimationName), inputs, o);
      } catch (...) {
        video_error = std::current_exception();
      }
    });
  } else {
    written.animation.error = "not built (the animation needs QUADTRACK_WITH_VISION: OpenCV)";
  }
  try {
    written.figures =
        runGnuplotScript(dir, folder.path(), "walk.gp", script(inputs, o), walkFigureNames());
  } catch (...) {
    if (video.joinable()) video.join();
    throw;
  }
  if (video.joinable()) video.join();
  if (video_error) std::rethrow_exception(video_error);
  written.files.insert(written.files.end(), written.figures.files.begin(),
                       written.figures.files.end());
  if (animator) {
    written.animation.file = folder.finalName(written.animation.file);
    if (written.animation.written) written.files.push_back(written.animation.file);
  }
  return written;
}

WrittenWalk writeWalk(const WalkInputs& inputs, const WalkOutcome& o, io::ResultFolder& folder,
                      bool draw_figures, const WalkAnimator& animator, const WalkExtras& extras) {
  WrittenWalk written = writeWalkFiles(inputs, o, folder, draw_figures, animator);
  if (extras.write) {
    for (const std::string& f : extras.write(folder.dir(), draw_figures))
      written.files.push_back(folder.finalName(f));
  }
  written.summary = walkSummary(inputs, o, &written.figures, &written.animation);
  written.summary["walk"].update(extras.walk_fields);
  io::writeFileAtomic(folder.file("summary.json"), written.summary.dump(2) + "\n");
  written.files.push_back(folder.finalFile("summary.json"));
  folder.commit();
  return written;
}

WrittenWalk writeWalk(const WalkInputs& inputs, const WalkOutcome& o, const std::string& out_dir,
                      bool draw_figures, const WalkAnimator& animator, const WalkExtras& extras) {
  io::ResultFolder folder(out_dir, kWalkCommand);
  return writeWalk(inputs, o, folder, draw_figures, animator, extras);
}

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::string beyondReachReport(const WalkInputs& in, const ReachViolation& v) {
  std::ostringstream s;
  s << std::setprecision(6) << "quadtrack walk: " << in.robot_source << ": leg " << v.leg_name
    << " cannot follow its foot target at t = " << v.t_s << " s ("
    << (v.swing ? "swing" : "stance") << "): beta = " << v.beta_H_rad
    << " rad in its hip frame, r = " << v.r_m << " m from home, r_max = " << v.r_max_m
    << " m (joint limits and home IK branch; see quadtrack reach --robot)";
  return s.str();
}

std::string beyondServosReport(const WalkInputs& in, const ServoViolation& v) {
  return "quadtrack walk: " + in.robot_source + ": " + v.key + ": expected " + v.expected +
         ", found " + v.found;
}

std::string walkReport(const WalkInputs& in, const WalkOutcome& o) {
  std::ostringstream out;
  out << std::setprecision(6);
  out << "quadtrack walk: scenario " << in.scenario_source << "; robot " << in.robot_source << "\n";
  out << "plan:  " << statusName(o.plan.status) << " after " << o.plan.iterations
      << " iterations; path " << o.plan.path_length_m << " m; " << o.steps.size()
      << " crab steps of r = " << walkStepLength(in.robot, in.scenario.step_r_m) << " m";
  if (in.robot.gait.step_length_m) out << " (gait.step_length; the scenario's r is " << in.scenario.step_r_m << " m)";
  out << "\n";
  return out.str() + walkGaitReport(in, o);
}

std::string walkGaitReport(const WalkInputs& in, const WalkOutcome& o) {
  const WalkResult& w = o.walk;
  const GaitParams& g = w.schedule.gait;
  std::ostringstream out;
  out << std::setprecision(6);
  out << "gait:  order " << joined(g.order) << (w.schedule.order_chosen ? " (auto)" : "")
      << "; duty factor " << g.duty_factor << "; cycle " << g.cycle_time_s << " s; swing height "
      << g.swing_height_m << " m; sway " << (g.sway ? "on" : "off");
  // What a robot file states beyond the defaults: the body height, the sway's amplitude and timing.
  if (g.body_height_m) out << "; body height " << *g.body_height_m << " m";
  if (g.sway && (g.sway_slack_m != kSwaySlack_m || g.sway_spread > 0.0))
    out << " (slack " << g.sway_slack_m << " m, spread " << g.sway_spread << ")";
  out << "; pdot_d feed-forward " << (in.options.feed_forward ? "on" : "off") << "\n";
  if (!w.schedule.order_changes.empty()) {
    const std::size_t turns = w.schedule.order_changes.size();
    out << "turns: order re-chosen at " << turns << (turns == 1 ? " turn" : " turns")
        << " (the crab direction more than " << kTurnThreshold_rad * 180.0 / M_PI
        << " deg from the stretch's, a better order for the new one):";
    for (const OrderChange& c : w.schedule.order_changes) {
      std::vector<std::string> names;
      for (int i : c.order) names.push_back(in.robot.robot.legs[static_cast<std::size_t>(i)].name);
      out << (&c == &w.schedule.order_changes.front() ? " " : "; ") << "cycle " << c.cycle
          << " (beta " << std::setprecision(3) << c.beta_rad << " rad) " << joined(names)
          << std::setprecision(6);
    }
    out << "\n";
  }
  out << "walk:  " << (w.reached ? "reached" : "did NOT reach") << " the goal: CoM "
      << w.final_distance_m << " m from it after " << w.steps << " crab steps in " << w.cycles
      << " cycles (" << w.duration_s << " s, CoM path " << w.body_path_length_m << " m)\n";
  out << "       " << (w.stable ? "stable" : "NOT stable") << ": min margin "
      << w.min_stability_margin_m << " m at t = " << w.min_margin_time_s << " s (gait.min_margin "
      << in.robot.gait.min_margin_m << " m)";
  if (w.first_unstable) {
    const UnstableEvent& u = *w.first_unstable;
    out << "; first below it at t = " << u.t_s << " s, margin " << u.margin_m << " m, "
        << (u.leg ? in.robot.robot.legs[static_cast<std::size_t>(*u.leg)].name + " in the air"
                  : std::string("four feet down"));
  }
  out << "\n       max tracking error " << w.max_tracking_error_m << " m; max joint speed "
      << w.max_joint_speed_rad_s << " rad/s at t = " << w.max_joint_speed_time_s
      << " s; joint-limit hits " << w.joint_limit_hits << "\n";
  const ServoDemand& d = w.servo_demand;
  out << "servos: planned joint speed max " << d.speed.value << " rad/s (" << d.speed.ratio
      << " of max_speed) at t = " << d.speed.t_s << " s; quasi-static torque max " << d.torque.value
      << " N m (" << d.torque.ratio << " of max_torque) at t = " << d.torque.t_s
      << " s; shortest cycle time within the servos " << d.min_cycle_time_s << " s\n";
  return out.str();
}

}  // namespace quadtrack::app
