#include "quadtrack/app/figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "quadtrack/io/files.hpp"

namespace quadtrack::app {

namespace fs = std::filesystem;

namespace {

constexpr int kGridSize = 141;  // samples per axis of the field grid

struct Bounds {
  double x0, x1, y0, y1;
};

Bounds arenaBounds(const Scenario& s, const std::vector<Eigen::Vector2d>& path) {
  Bounds b{std::min(s.start_W.x(), s.goal_W.x()), std::max(s.start_W.x(), s.goal_W.x()),
           std::min(s.start_W.y(), s.goal_W.y()), std::max(s.start_W.y(), s.goal_W.y())};
  const auto grow = [&b](double x, double y, double pad) {
    b.x0 = std::min(b.x0, x - pad);
    b.x1 = std::max(b.x1, x + pad);
    b.y0 = std::min(b.y0, y - pad);
    b.y1 = std::max(b.y1, y + pad);
  };
  for (const CircleObstacle& o : s.obstacles) grow(o.center_W.x(), o.center_W.y(), o.radius_m);
  for (const Eigen::Vector2d& p : path) grow(p.x(), p.y(), 0.0);
  const double pad = 0.1 * std::max(b.x1 - b.x0, b.y1 - b.y0) + 0.5;
  return Bounds{b.x0 - pad, b.x1 + pad, b.y0 - pad, b.y1 + pad};
}

// U is infinite at obstacle boundaries; the plots clip it at a multiple of its
// value at the start so that the attractive bowl stays visible (as in Fig. 6).
double displayCap(const PotentialField& field, const Scenario& s) {
  const FieldSample at_start = field.evaluate(s.start_W);
  return std::max(1.0, 1.5 * at_start.value);
}

// gnuplot writes its contour table whitespace-separated whatever the data
// separator, so plot/*.dat files are whitespace-separated and the obstacles,
// start and goal are drawn as objects (independent of any file).
std::string fieldGrid(const PotentialField& field, const Bounds& b, double cap) {
  std::ostringstream out;
  out << "# x y U (clipped at " << cap << "; inside obstacles = cap)\n";
  for (int i = 0; i < kGridSize; ++i) {
    const double x = b.x0 + (b.x1 - b.x0) * i / (kGridSize - 1);
    for (int j = 0; j < kGridSize; ++j) {
      const double y = b.y0 + (b.y1 - b.y0) * j / (kGridSize - 1);
      const FieldSample f = field.evaluate(Eigen::Vector2d(x, y));
      out << x << ' ' << y << ' ' << (f.valid ? std::min(f.value, cap) : cap) << '\n';
    }
    out << '\n';
  }
  return out.str();
}

std::string pathWithPotential(const PotentialField& field, const std::vector<Eigen::Vector2d>& path,
                              double cap) {
  std::ostringstream out;
  out << "# x y U along the planned path\n";
  for (const Eigen::Vector2d& p : path) {
    const FieldSample f = field.evaluate(p);
    out << p.x() << ' ' << p.y() << ' ' << (f.valid ? std::min(f.value, cap) : cap) << '\n';
  }
  return out.str();
}

// Fig. 8's data, one block each (gnuplot "index"): 0 the leg's links (hip,
// joint 2, joint 3, foot) at t = 0, 1 the same at the end, 2 the foot path,
// 3 p_e0, 4 p_d. `cube` receives a cube around all of it (centre, half side)
// so the axes can share one scale.
std::string legPoses(const LegParams& leg, const TrackResult& step, Eigen::Vector4d* cube) {
  std::ostringstream out;
  out << "# x y z; blocks: leg at t = 0, leg at the end, foot path, p_e0, p_d\n";
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  const auto put = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  };
  const std::vector<DhRow> rows = dhTable(leg);
  for (const TrackSample* s : {&step.samples.front(), &step.samples.back()}) {
    const Eigen::Vector3d theta = s->q_rad + leg.theta_offset_rad;
    put(Eigen::Vector3d::Zero());
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (std::size_t i = 0; i < rows.size(); ++i) {
      T = T * dhChainTransform({rows[i]}, theta.segment<1>(static_cast<Eigen::Index>(i)));
      put(T.block<3, 1>(0, 3));
    }
    out << "\n\n";
  }
  const std::size_t stride = std::max<std::size_t>(1, step.samples.size() / 2000);
  for (std::size_t k = 0; k < step.samples.size(); k += stride) put(step.samples[k].p_e_H);
  put(step.samples.back().p_e_H);
  out << "\n\n";
  put(step.samples.front().p_e_H);
  out << "\n\n";
  put(step.samples.back().p_d_H);
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  *cube << center, 0.5 * (hi - lo).maxCoeff() * 1.1 + 1e-3;
  return out.str();
}

// Obstacles (filled), their Q* influence (dashed), start and goal, as objects.
std::string worldObjects(const Scenario& s) {
  std::ostringstream g;
  int id = 1;
  for (const CircleObstacle& o : s.obstacles) {
    g << "set object " << id++ << " circle at " << o.center_W.x() << "," << o.center_W.y()
      << " size " << o.radius_m + s.field.q_star_m
      << " fs empty border lc rgb '#505050' dt 2 lw 1 front\n";
    g << "set object " << id++ << " circle at " << o.center_W.x() << "," << o.center_W.y()
      << " size " << std::max(o.radius_m, 0.03) << " fc rgb 'black' fs solid 1.0 front\n";
  }
  g << "set label 1 '' at " << s.start_W.x() << "," << s.start_W.y()
    << " point pt 7 ps 2 lc rgb 'blue' front\n";
  g << "set label 2 '' at " << s.goal_W.x() << "," << s.goal_W.y()
    << " point pt 5 ps 2 lc rgb '#00a000' front\n";
  return g.str();
}

const char* kWorldKey =
    "keyentry with circles fs solid 1.0 lc rgb 'black' title 'obstacles', "
    "keyentry with lines dt 2 lc rgb '#505050' title 'Q* influence', "
    "keyentry with points pt 7 ps 2 lc rgb 'blue' title 'start', "
    "keyentry with points pt 5 ps 2 lc rgb '#00a000' title 'goal'";

std::string script(const Scenario& s, const Bounds& b, double cap, const Eigen::Vector4d& cube) {
  const auto in = [](const std::string& name) { return gnuplotPath(name); };
  const auto out_png = [](const std::string& name) { return gnuplotOutput(name); };
  std::ostringstream g;
  g << "# quadtrack figures (Figs. 5-10 of the paper);\n"
    << "# redraw with: gnuplot <results>/plot/figures.gp\n"
    << "set terminal pngcairo size 1000,800 enhanced font 'DejaVu Sans,11'\n"
    << "grid = " << in("plot/field_grid.dat") << "\n"
    << "upath = " << in("plot/path_u.dat") << "\n"
    << "legcsv = " << in("leg_step.csv") << "\n"
    << "set xrange [" << b.x0 << ":" << b.x1 << "]; set yrange [" << b.y0 << ":" << b.y1 << "]\n"
    << "set key outside right top box opaque\n"
    // Contour lines of the clipped field, computed by gnuplot into a table.
    << "set datafile separator whitespace\n"
    << "set contour base; set cntrparam levels incremental 0," << cap / 20 << "," << cap << "\n"
    << "unset surface; set table " << in("plot/contours.dat") << "\n"
    << "splot grid using 1:2:3 with lines\n"
    << "unset table; unset contour; set surface\n"
    // Fig. 5
    << "set output " << out_png("fig5_path.png") << "\n"
    << "set title 'Fig. 5: planned path over the potential field U (clipped at " << cap << ")'\n"
    << "set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n"
    << "set palette rgb 33,13,10; set cbrange [0:" << cap << "]; set cblabel 'U'\n"
    << "set colorbox user origin screen 0.86, screen 0.12 size screen 0.02, screen 0.5\n"
    << worldObjects(s)
    << "plot grid using 1:2:3 with image notitle, "
    << in("plot/contours.dat") << " using 1:2 with lines lc rgb '#404040' lw 0.6 title 'U contours', "
    << "upath using 1:2 with lines lw 3 lc rgb 'red' title 'path', " << kWorldKey << "\n"
    << "set output\n"
    << "unset object; unset label\n"
    // Fig. 6
    << "set output " << out_png("fig6_field.png") << "\n"
    << "set title 'Fig. 6: potential function U(x, y) (clipped at " << cap << ")'\n"
    << "set size noratio; set zlabel 'U' rotate; set view 55,35; set xyplane 0\n"
    << "set pm3d noborder; unset colorbox\n"
    // Drawn in order, the path (lifted slightly) stays on top of the surface.
    << "splot grid using 1:2:3 with pm3d notitle, "
    << "upath using 1:2:($3 + " << cap / 100 << ") with lines lw 3 lc rgb 'red' title 'path'\n"
    << "set output; unset pm3d; set colorbox default\n"
    // Fig. 7
    << "set datafile separator ','\n"
    << "set output " << out_png("fig7_steps.png") << "\n"
    << "set title sprintf('Fig. 7: path discretized into crab steps (r = %g m)', " << s.step_r_m
    << ")\nset size ratio -1\n"
    << worldObjects(s)
    << "plot " << in("path.csv") << " using 1:2 every ::1 with lines lc rgb '#a0a0a0' lw 5 "
    << "title 'path', " << in("steps.csv") << " using 3:4 every ::1 with points pt 7 ps 0.3 "
    << "lc rgb 'red' title 'step end points', " << kWorldKey << "\n"
    << "set output\n"
    << "unset object; unset label; set size noratio; set autoscale xy\n"
    // Fig. 8
    << "set output " << out_png("fig8_foot_step.png") << "\n"
    << "set title 'Fig. 8: foot trajectory of one leg step (hip frame)'\n"
    << "set xlabel 'x [m]'; set ylabel 'y [m]'; set zlabel 'z [m]' rotate; set view 60,30\n"
    // Equal scales: the straight-line step must not be stretched into a curve
    // by autoscaling a sub-micrometre z range.
    << "set xrange [" << cube(0) - cube(3) << ":" << cube(0) + cube(3) << "]; set yrange ["
    << cube(1) - cube(3) << ":" << cube(1) + cube(3) << "]; set zrange [" << cube(2) - cube(3)
    << ":" << cube(2) + cube(3) << "]\n"
    << "set view equal xyz; set xyplane 0; set datafile separator whitespace\n"
    << "legdat = " << in("plot/leg_pose.dat") << "\n"
    << "splot legdat index 0 using 1:2:3 with linespoints lw 2 pt 7 lc rgb '#909090' "
    << "title 'leg at t = 0', legdat index 1 using 1:2:3 with linespoints lw 2 pt 7 "
    << "lc rgb '#303030' title 'leg at the end', legdat index 2 using 1:2:3 with lines lw 3 "
    << "lc rgb 'blue' title 'foot p_e(t)', legdat index 3 using 1:2:3 with points pt 7 ps 2 "
    << "lc rgb 'black' title 'p_{e0}', legdat index 4 using 1:2:3 with points pt 5 ps 2 "
    << "lc rgb 'red' title 'p_d'\n"
    << "set output\n"
    << "set view noequal; set autoscale; set datafile separator ','\n"
    // Fig. 9
    << "set output " << out_png("fig9_joint_angles.png") << "\n"
    << "set title 'Fig. 9: joint angles during one step'\n"
    << "set xlabel 't [s]'; set ylabel 'angle [rad]'; set grid\n"
    << "plot for [i=2:4] legcsv using 1:i every ::1 with lines lw 2 "
    << "title sprintf('theta_%d', i-1)\n"
    << "set output\n"
    // Fig. 10
    << "set output " << out_png("fig10_error.png") << "\n"
    << "set title 'Fig. 10: operational-space error e = p_d - p_e'\nset ylabel 'error [m]'\n"
    << "plot legcsv using 1:14 every ::1 with lines lw 2 title 'e_x', "
    << "legcsv using 1:15 every ::1 with lines lw 2 title 'e_y', "
    << "legcsv using 1:16 every ::1 with lines lw 2 title 'e_z', "
    << "legcsv using 1:17 every ::1 with lines lw 1 dt 2 lc rgb 'black' title '|e|'\n"
    << "set output\n";
  return g.str();
}

}  // namespace

const std::vector<std::string>& figureNames() {
  static const std::vector<std::string> names = {
      "fig5_path.png",         "fig6_field.png",        "fig7_steps.png",
      "fig8_foot_step.png",    "fig9_joint_angles.png", "fig10_error.png"};
  return names;
}

const std::vector<std::string>& figureDataNames() {
  static const std::vector<std::string> names = {
      "plot/field_grid.dat", "plot/path_u.dat",  "plot/leg_pose.dat",
      "plot/contours.dat",   "plot/figures.gp", "plot/figures.gp.log"};
  return names;
}

FigureReport drawFigures(const std::string& out_dir, const Scenario& scenario,
                         const std::vector<Eigen::Vector2d>& path_W, const LegParams& leg,
                         const TrackResult& step, const std::string& display_dir) {
  const std::string dir = fs::absolute(out_dir).lexically_normal().string();
  const std::string plot_dir = io::joinPath(dir, "plot");
  io::ensureDirectory(plot_dir);
  const PotentialField field = makeField(scenario);
  const Bounds bounds = arenaBounds(scenario, path_W);
  const double cap = displayCap(field, scenario);
  io::writeFileAtomic(io::joinPath(plot_dir, "field_grid.dat"), fieldGrid(field, bounds, cap));
  io::writeFileAtomic(io::joinPath(plot_dir, "path_u.dat"), pathWithPotential(field, path_W, cap));
  Eigen::Vector4d cube;
  io::writeFileAtomic(io::joinPath(plot_dir, "leg_pose.dat"), legPoses(leg, step, &cube));
  return runGnuplotScript(dir, display_dir.empty() ? out_dir : display_dir, "figures.gp", script(scenario, bounds, cap, cube),
                          figureNames());
}

}  // namespace quadtrack::app
