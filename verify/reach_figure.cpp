#include "quadtrack/verify/reach_figure.hpp"

#include <filesystem>
#include <sstream>

#include "quadtrack/io/files.hpp"

namespace quadtrack::verify {

const char* envelopeFigureName() { return "reach_envelope.png"; }

app::FigureReport drawEnvelope(const std::string& out_dir, const ReachEnvelope& envelope,
                               const std::vector<ReachEnvelope>& per_leg, const RobotParams& robot,
                               const StepCheckResult* check, const std::string& display_dir) {
  namespace fs = std::filesystem;
  const std::string dir = fs::absolute(out_dir).lexically_normal().string();
  const std::string plot_dir = io::joinPath(dir, "plot");
  io::ensureDirectory(plot_dir);

  // Blocks (gnuplot "index"): 0 the envelope, 1.. each leg's (a robot), then
  // the steps within and beyond it. Each curve is closed; failed directions
  // are NaN, which gnuplot leaves out.
  double r_top = 0.0;
  std::ostringstream data;
  const auto curve = [&](const ReachEnvelope& env) {
    for (std::size_t k = 0; k <= env.directions.size(); ++k) {
      const DirectionReach& d = env.directions[k % env.directions.size()];
      const double beta = k == env.directions.size() ? d.beta_rad + 2.0 * M_PI : d.beta_rad;
      data << beta << ' ' << (d.solve.usable ? d.r_max_m : std::nan("")) << '\n';
      if (d.solve.usable) r_top = std::max(r_top, d.r_max_m);
    }
    data << "\n\n";
  };
  curve(envelope);
  const bool robot_legs = robot.legs.size() > 1;
  if (robot_legs)
    for (const ReachEnvelope& env : per_leg) curve(env);
  const int step_block = 1 + (robot_legs ? static_cast<int>(per_leg.size()) : 0);
  if (check != nullptr) {
    for (int violation = 0; violation < 2; ++violation) {
      data << "# steps " << (violation ? "beyond" : "within") << " r_max\n";
      bool any = false;
      for (const StepCheck& s : check->steps) {
        if (s.violation != (violation == 1)) continue;
        data << s.beta_rad << ' ' << s.r_m << '\n';
        r_top = std::max(r_top, s.r_m);
        any = true;
      }
      if (!any) data << "NaN NaN\n";  // keeps the block (and its key entry) valid
      data << "\n\n";
    }
  }
  const std::string data_path = io::joinPath(plot_dir, "reach_envelope.dat");
  io::writeFileAtomic(data_path, data.str());

  std::ostringstream g;
  g << "# quadtrack reach: r_max(beta) in the hip frame (beta from +y towards +x, eq. 11)\n"
    << "set terminal pngcairo size 900,900 enhanced font 'DejaVu Sans,11'\n"
    << "set output " << app::gnuplotOutput(envelopeFigureName()) << "\n"
    << "dat = " << app::gnuplotPath("plot/reach_envelope.dat") << "\n"
    << "set polar; set angles radians; set theta top clockwise\n"
    << "set size square; unset border; set grid r polar 0.5235987756 lt 1 lw 0.5 lc rgb '#b0b0b0'\n"
    << "unset xtics; unset ytics; set ttics 0,30 format '%g°'\n"
    << "set rrange [0:" << (r_top > 0.0 ? 1.1 * r_top : 1.0) << "]; set rtics format '%.3f'\n"
    << "set key outside bottom center horizontal\n"
    << "set title sprintf('Crab-step reach r_{max}({/Symbol b}) [m]: min %.4f m at "
       "{/Symbol b} = %.1f°', "
    << (std::isfinite(envelope.min_r_max_m) ? envelope.min_r_max_m : 0.0) << ", "
    << (std::isfinite(envelope.argmin_beta_rad) ? envelope.argmin_beta_rad * 180.0 / M_PI : 0.0)
    << ")\n"
    << "plot dat index 0 using 1:2 with lines lw 3 lc rgb 'black' title '"
    << (robot_legs ? "r_{max}, all legs (minimum)" : "r_{max}") << "'";
  if (robot_legs) {
    for (std::size_t i = 0; i < robot.legs.size(); ++i)
      g << ", dat index " << i + 1 << " using 1:2 with lines lw 1 dt 2 title "
        << app::gnuplotQuoted(robot.legs[i].name) << " noenhanced";
  }
  if (check != nullptr) {
    g << ", dat index " << step_block << " using 1:2 with points pt 7 ps 0.6 lc rgb '#00a000' "
      << "title 'planned steps within r_{max}', dat index " << step_block + 1
      << " using 1:2 with points pt 7 ps 0.9 lc rgb 'red' title 'planned steps beyond r_{max}'";
  }
  g << "\nset output\n";
  return app::runGnuplotScript(dir, display_dir, "reach_envelope.gp", g.str(),
                               {envelopeFigureName()});
}

}  // namespace quadtrack::verify
