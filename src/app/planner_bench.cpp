#include "quadtrack/app/planner_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::app {

namespace fs = std::filesystem;

namespace {

std::string fixed(double v, int digits) { return std::isnan(v) ? "-" : formatFixed(v, digits); }

}  // namespace

std::vector<PlannerVariant> plannerVariants() {
  return {{"gradient", PlannerMethod::kGradient, Repulsion::kFiras},
          {"gradient+ge_cui", PlannerMethod::kGradient, Repulsion::kGeCui},
          {"escape", PlannerMethod::kEscape, Repulsion::kFiras},
          {"escape+ge_cui", PlannerMethod::kEscape, Repulsion::kGeCui},
          {"navigation", PlannerMethod::kNavigation, Repulsion::kFiras}};
}

PlannerBench benchPlanners(const std::vector<BenchWorld>& worlds,
                           const PlannerBenchSettings& settings) {
  fields::validate(settings, "");
  const double min_clearance_m = settings.min_clearance_m;
  if (worlds.empty()) throw ParamError("worlds", "at least one world", "none");
  if (settings.figure_world && *settings.figure_world >= static_cast<int>(worlds.size()))
    throw ParamError(fields::keyOf(&PlannerBenchSettings::figure_world),
                     "an index in [0, " + std::to_string(worlds.size() - 1) + "]",
                     std::to_string(*settings.figure_world));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PlannerBench bench;
  bench.min_clearance_m = min_clearance_m;
  std::vector<std::vector<PlanResult>> results;
  for (const PlannerVariant& v : plannerVariants()) {
    VariantStats row;
    row.variant = v;
    row.worlds = static_cast<int>(worlds.size());
    double ratio_sum = 0.0, clearance_sum = 0.0, time_sum = 0.0;
    int with_obstacles = 0;
    row.worst_clearance_m = std::numeric_limits<double>::infinity();
    std::vector<PlanResult> plans;
    for (const BenchWorld& w : worlds) {
      Scenario s = w.scenario;
      s.planner.method = v.method;
      s.field.repulsion = v.repulsion;
      const auto t0 = std::chrono::steady_clock::now();
      PlanResult r = plan(makeField(s), s.planner, s.start_W);
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      time_sum += t;
      row.worst_time_s = std::max(row.worst_time_s, t);
      row.statuses.push_back(statusName(r.status));
      if (r.reached()) {
        ++row.reached;
        if (std::isfinite(r.min_clearance_m)) {
          clearance_sum += r.min_clearance_m;
          ++with_obstacles;
          row.worst_clearance_m = std::min(row.worst_clearance_m, r.min_clearance_m);
        }
        if (r.min_clearance_m >= min_clearance_m) {
          ++row.successes;
          const double straight = (s.goal_W - s.start_W).norm();
          ratio_sum += straight > 0.0 ? r.path_length_m / straight : 1.0;
        }
      }
      plans.push_back(std::move(r));
    }
    row.mean_length_ratio = row.successes > 0 ? ratio_sum / row.successes : nan;
    row.mean_clearance_m = with_obstacles > 0 ? clearance_sum / with_obstacles : nan;
    if (with_obstacles == 0) row.worst_clearance_m = nan;
    row.mean_time_s = time_sum / row.worlds;
    bench.rows.push_back(row);
    results.push_back(std::move(plans));
  }
  bench.figure_world = settings.figure_world.value_or(0);
  if (!settings.figure_world) {
    for (std::size_t i = 0; i < worlds.size(); ++i) {
      const PlanResult& g = results.front()[i];
      if (!(g.reached() && g.min_clearance_m >= min_clearance_m)) {
        bench.figure_world = static_cast<int>(i);
        break;
      }
    }
  }
  for (const std::vector<PlanResult>& plans : results)
    bench.figure_paths.push_back(plans[static_cast<std::size_t>(bench.figure_world)].path_W);
  return bench;
}

std::string plannerBenchTable(const PlannerBench& b) {
  std::ostringstream t;
  t << std::left << std::setw(17) << "method" << std::right << std::setw(9) << "success"
    << std::setw(9) << "reached" << std::setw(8) << "length" << std::setw(11) << "clearance"
    << std::setw(8) << "worst" << std::setw(11) << "ms/plan" << "\n";
  for (const VariantStats& r : b.rows) {
    std::ostringstream rate;
    rate << r.successes << "/" << r.worlds;
    t << std::left << std::setw(17) << r.variant.name << std::right << std::setw(9) << rate.str()
      << std::setw(9) << r.reached << std::setw(8) << fixed(r.mean_length_ratio, 3)
      << std::setw(11) << fixed(r.mean_clearance_m, 3) << std::setw(8)
      << fixed(r.worst_clearance_m, 3) << std::setw(11) << fixed(1e3 * r.mean_time_s, 3) << "\n";
  }
  return t.str();
}

namespace {

template <typename Archive>
void describeBench(Archive& a, const PlannerBench& b, const std::vector<BenchWorld>& worlds) {
  using outputs::field;
  const auto figure = static_cast<std::size_t>(b.figure_world);
  a(field("worlds", worlds.size()).atLeast(1));
  a(field("min_clearance", b.min_clearance_m).nonNegative().unit("m").doc("what a success needs"));
  a(outputs::list("methods", b.rows, [](auto& m, const VariantStats& r) {
     m(field("name", r.variant.name));
     m(field("method", r.variant.method));
     m(field("repulsion", r.variant.repulsion));
     m(field("worlds", r.worlds));
     m(field("reached", r.reached));
     m(field("successes", r.successes).doc("reached with the required clearance"));
     m(field("success_rate", r.successRate()));
     m(field("mean_length_ratio", r.mean_length_ratio).finiteOrNull().doc("path / straight line, over successes"));
     m(field("mean_clearance", r.mean_clearance_m).finiteOrNull().unit("m"));
     m(field("worst_clearance", r.worst_clearance_m).finiteOrNull().unit("m"));
     m(field("mean_time_per_plan", r.mean_time_s).unit("s").doc("wall time"));
     m(field("worst_time_per_plan", r.worst_time_s).unit("s"));
     m(field("statuses", r.statuses).doc("per world, in the worlds' order"));
   }).doc("one row per planner variant"));
  a(field("figure_world", figure < worlds.size() ? worlds[figure].name : std::string())
        .doc("the world drawn"));
}

}  // namespace

nlohmann::json plannerBenchJson(const PlannerBench& b, const std::vector<BenchWorld>& worlds) {
  return io::outputJson([&](auto& a) { describeBench(a, b, worlds); });
}

io::OutputFormat plannerBenchOutputFormat() {
  return {"bench-planners", "quadtrack bench planners --json",
          "Every planner method over a set of worlds (docs/commands/planners.md). SI units; times in "
          "seconds.",
          [] {
            const PlannerBench bench;
            const std::vector<BenchWorld> worlds;
            return io::OutputSchema::described([&](io::OutputSchema& a) { describeBench(a, bench, worlds); });
          }};
}

FigureReport writePlannerBench(io::ResultFolder& folder, const PlannerBench& b,
                               const std::vector<BenchWorld>& worlds, bool figure,
                               std::vector<std::string>* files) {
  std::ostringstream csv;
  csv << std::setprecision(17)
      << "method,repulsion,worlds,reached,successes,success_rate,mean_length_ratio,"
         "mean_clearance,worst_clearance,mean_time_per_plan\n";
  for (const VariantStats& r : b.rows)
    csv << methodName(r.variant.method) << "," << repulsionName(r.variant.repulsion) << ","
        << r.worlds << "," << r.reached << "," << r.successes << "," << r.successRate() << ","
        << r.mean_length_ratio << "," << r.mean_clearance_m << "," << r.worst_clearance_m << ","
        << r.mean_time_s << "\n";
  io::writeFileAtomic(folder.file("planners.csv"), csv.str());
  files->push_back(folder.finalFile("planners.csv"));
  if (!figure) {
    folder.commit();
    return FigureReport{false, {}, "not requested (--no-figures)"};
  }
  const std::string& dir = folder.dir();
  io::ensureDirectory(io::joinPath(dir, "plot"));

  const Scenario& s = worlds[static_cast<std::size_t>(b.figure_world)].scenario;
  std::ostringstream g;
  g << "# quadtrack bench planners: one world's path per method;\n"
    << "# redraw with: gnuplot <results>/plot/planner_paths.gp\n"
    << "set terminal pngcairo size 1000,800 enhanced font 'DejaVu Sans,11'\n"
    << "set output " << gnuplotOutput("planner_paths.png") << "\n"
    << "set title noenhanced " << gnuplotQuoted("Paths per method in " +
                                     worlds[static_cast<std::size_t>(b.figure_world)].name)
    << "\nset xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1\n"
    << "set key outside right top box opaque noenhanced\n";
  int id = 1;
  for (const CircleObstacle& o : s.obstacles)
    g << "set object " << id++ << " circle at " << o.center_W.x() << "," << o.center_W.y()
      << " size " << std::max(o.radius_m, 0.03) << " fc rgb 'black' fs solid 1.0 front\n";
  g << "set label 1 '' at " << s.start_W.x() << "," << s.start_W.y()
    << " point pt 7 ps 2 lc rgb 'blue' front\n"
    << "set label 2 '' at " << s.goal_W.x() << "," << s.goal_W.y()
    << " point pt 5 ps 2 lc rgb '#00a000' front\n"
    << "plot ";
  for (std::size_t k = 0; k < b.rows.size(); ++k) {
    const std::string name = "plot/planner_paths_" + std::to_string(k) + ".dat";
    std::ostringstream dat;
    dat << std::setprecision(17);
    for (const Eigen::Vector2d& p : b.figure_paths[k]) dat << p.x() << " " << p.y() << "\n";
    io::writeFileAtomic(io::joinPath(dir, name), dat.str());
    g << (k ? ", " : "") << gnuplotPath(name) << " using 1:2 with lines lw 2 title "
      << gnuplotQuoted(b.rows[k].variant.name + " (" + b.rows[k].statuses[static_cast<std::size_t>(
                                                            b.figure_world)] + ")");
  }
  g << "\nset output\n";
  FigureReport report =
      runGnuplotScript(dir, folder.path(), "planner_paths.gp", g.str(), {"planner_paths.png"});
  files->insert(files->end(), report.files.begin(), report.files.end());
  folder.commit();
  return report;
}

FigureReport writePlannerBench(const std::string& out_dir, const PlannerBench& b,
                               const std::vector<BenchWorld>& worlds, bool figure,
                               std::vector<std::string>* files) {
  io::ResultFolder folder(out_dir, kPlannerBenchCommand);
  return writePlannerBench(folder, b, worlds, figure, files);
}


}  // namespace quadtrack::app
