#include "src/cli/verify_report.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::verify {

namespace {

using io::finiteOrNull;
using io::jsonArray;
using nlohmann::json;

json directionJson(const DirectionReach& d, const RobotParams& robot) {
  json j;
  j["beta"] = d.beta_rad;
  j["r_max"] = finiteOrNull(d.r_max_m);
  j["status"] = d.solve.status;
  j["iterations"] = d.solve.iterations;
  j["warm_start"] = d.warm_started;
  if (robot.legs.size() > 1) j["leg"] = robot.legs[static_cast<std::size_t>(d.leg)].name;
  return j;
}

json stateJson(const LyapunovState& s) {
  json j;
  j["q"] = jsonArray(s.q_rad);
  j["target"] = jsonArray(s.p_d_H);
  j["e"] = jsonArray(s.e_H);
  j["V_before"] = s.V_before;
  j["V_after"] = s.V_after;
  j["ratio"] = finiteOrNull(s.ratio);
  j["q_next"] = jsonArray(s.q_next_rad);
  j["e_next"] = jsonArray(s.e_next_H);
  j["vdot_continuous"] = s.vdot;
  j["sigma_min"] = s.sigma_min_m;
  j["damping"] = s.lambda_m;
  j["clamped"] = s.clamped;
  j["speed_limited"] = s.speed_limited;
  j["cause"] = causeName(s.cause);
  j["found_by"] = s.found_by;
  return j;
}

std::string legName(const RobotParams& robot, int leg) {
  return robot.legs[static_cast<std::size_t>(leg)].name;
}

}  // namespace

json envelopeJson(const ReachEnvelope& envelope, const std::vector<ReachEnvelope>& per_leg,
                  const RobotParams& robot, const ReachParams& params) {
  json j;
  json entries = json::array();
  for (const DirectionReach& d : envelope.directions) entries.push_back(directionJson(d, robot));
  j["envelope"] = entries;
  j["min_r_max"] = finiteOrNull(envelope.min_r_max_m);
  j["argmin_beta"] = finiteOrNull(envelope.argmin_beta_rad);
  json solver;
  solver["name"] = "ipopt";
  solver["iterations"] = envelope.iterations;
  solver["failures"] = envelope.failures;
  solver["iterations_per_direction"] =
      envelope.directions.empty()
          ? 0.0
          : static_cast<double>(envelope.iterations) /
                static_cast<double>(envelope.directions.size() * robot.legs.size());
  solver["warm_start"] = params.warm_start;
  solver["segment_samples"] = params.segment_samples;
  j["solver"] = solver;
  j["sigma_min"] = params.sigma_min_m;
  if (robot.legs.size() > 1) {
    json legs = json::array();
    for (std::size_t i = 0; i < robot.legs.size(); ++i) {
      const RobotLeg& leg = robot.legs[i];
      json l;
      l["name"] = leg.name;
      l["hip_position"] = jsonArray(leg.p_BH_m);
      l["hip_yaw"] = leg.yaw_rad;
      l["foot_home_body"] = jsonArray(hipToBody(leg, footPosition(leg.leg, leg.leg.home_rad)));
      l["min_r_max"] = finiteOrNull(per_leg[i].min_r_max_m);
      l["argmin_beta"] = finiteOrNull(per_leg[i].argmin_beta_rad);
      l["failures"] = per_leg[i].failures;
      legs.push_back(l);
    }
    j["legs"] = legs;
  }
  return j;
}

json nearestJson(const NearestPoint& p) {
  json j;
  j["reachable"] = p.reachable;
  if (p.reachable) j["q"] = jsonArray(p.q_rad);
  j["q_nearest"] = jsonArray(p.q_rad);
  j["nearest"] = jsonArray(p.nearest_H);
  j["distance"] = p.distance_m;
  j["sigma_min"] = p.sigma_min_m;
  j["solver"] = {{"name", "ipopt"},
                 {"starts", p.starts},
                 {"failures", p.failures},
                 {"iterations", p.iterations}};
  return j;
}

json stepCheckJson(const StepCheckResult& check, const std::vector<int>& lines,
                   const RobotParams& robot) {
  json j;
  j["steps"] = check.steps.size();
  j["violations"] = check.violations;
  j["failures"] = check.failures;
  if (check.worst >= 0) {
    const StepCheck& s = check.steps[static_cast<std::size_t>(check.worst)];
    json w;
    w["index"] = check.worst;
    w["line"] = lines[static_cast<std::size_t>(check.worst)];
    w["r"] = s.r_m;
    w["beta"] = s.beta_rad;
    w["r_max"] = finiteOrNull(s.r_max_m);
    w["margin"] = finiteOrNull(s.margin_m);
    w["violation"] = s.violation;
    w["status"] = s.status;
    w["leg"] = legName(robot, s.leg);
    j["worst"] = w;
  } else {
    j["worst"] = nullptr;
  }
  j["solver"] = {{"name", "ipopt"}, {"iterations", check.iterations}};
  return j;
}

json lyapunovJson(const LyapunovReport& r, const std::optional<MaxDtResult>& max_dt,
                  const ControllerParams& params, const LyapunovRegion& region) {
  json j;
  j["verdict"] = r.holds ? "holds" : "violated";
  j["worst_decrease_ratio"] = finiteOrNull(r.worst_ratio);
  j["counterexample"] = (!r.holds && r.worst) ? stateJson(*r.worst) : json(nullptr);
  j["checked"] = {{"samples", r.samples}, {"starts", r.starts}};
  j["max_dt"] = (max_dt && max_dt->max_dt_s) ? json(*max_dt->max_dt_s) : json(nullptr);
  j["worst_state"] = r.worst ? stateJson(*r.worst) : json(nullptr);
  json by_cause;
  for (int k = 0; k < kCauseCount; ++k)
    by_cause[causeName(static_cast<DecreaseCause>(k))] =
        r.violations_by_cause[static_cast<std::size_t>(k)];
  j["sampling"] = {{"worst_ratio", r.sampling_worst_ratio},
                   {"violations", r.sampling_violations},
                   {"violations_by_cause", by_cause},
                   {"excluded", r.excluded},
                   {"continuous_worst_rate", finiteOrNull(r.continuous_worst_rate)}};
  j["optimisation"] = {{"method", "nlopt_cobyla"},
                       {"worst_ratio", r.optimisation_worst_ratio},
                       {"failures", r.optimisation_failures},
                       {"probes", r.probes},
                       {"probe_worst_ratio", r.probe_worst_ratio}};
  j["region"] = {{"radius", region.radius_m},
                 {"sigma_min", region.sigma_min_m},
                 {"exclude_clamped", region.exclude_clamped}};
  j["controller"] = {{"dt", params.dt_s},
                     {"integrator", integratorName(params.integrator)},
                     {"max_joint_speed", finiteOrNull(params.max_joint_speed_rad_s)}};
  if (max_dt) {
    json m;
    m["runs"] = max_dt->runs;
    m["violated_dt"] = finiteOrNull(max_dt->violated_dt_s);
    m["violation"] = max_dt->violation ? stateJson(*max_dt->violation) : json(nullptr);
    m["note"] = max_dt->note;
    j["max_dt_search"] = m;
  } else {
    j["max_dt_search"] = nullptr;
  }
  return j;
}

json descentJson(const DescentReport& r, const Scenario& scenario) {
  json j;
  j["status"] = statusName(r.plan.status);
  j["iterations"] = r.plan.iterations;
  j["decreasing"] = r.violations == 0;
  j["violations"] = r.violations;
  if (r.first_violation >= 0) {
    j["first_violation"] = {{"iteration", r.first_violation},
                            {"U_before", r.first_U_before},
                            {"U_after", finiteOrNull(r.first_U_after)}};
  } else {
    j["first_violation"] = nullptr;
  }
  j["max_increase"] = finiteOrNull(r.max_increase);
  j["alpha"] = scenario.planner.alpha;
  j["max_step"] = scenario.planner.max_step_m;
  const auto index = [](int i) { return i >= 0 ? json(i) : json(nullptr); };
  j["alpha_max"] = finiteOrNull(r.alpha_max);
  j["alpha_max_iteration"] =
      std::isfinite(r.alpha_max) ? index(r.alpha_max_iteration) : json(nullptr);
  j["alpha_max_unshortened"] = finiteOrNull(r.alpha_max_unshortened);
  j["alpha_max_unshortened_iteration"] = std::isfinite(r.alpha_max_unshortened)
                                             ? index(r.alpha_max_unshortened_iteration)
                                             : json(nullptr);
  return j;
}

std::string envelopeCsv(const ReachEnvelope& envelope, const RobotParams& robot) {
  std::ostringstream out;
  out << "beta,r_max,leg,iterations,warm_start,status\n";
  for (const DirectionReach& d : envelope.directions) {
    out << io::exactNumber(d.beta_rad) << ','
        << (d.solve.usable ? io::exactNumber(d.r_max_m) : std::string()) << ','
        << legName(robot, d.leg) << ',' << d.solve.iterations << ',' << (d.warm_started ? 1 : 0)
        << ',' << d.solve.status << '\n';
  }
  return out.str();
}

std::string stepCheckCsv(const StepCheckResult& check, const std::vector<int>& lines,
                         const RobotParams& robot) {
  std::ostringstream out;
  out << "step,line,r,beta,r_max,margin,violation,leg,status\n";
  for (std::size_t i = 0; i < check.steps.size(); ++i) {
    const StepCheck& s = check.steps[i];
    const bool ok = std::isfinite(s.r_max_m);
    out << i << ',' << lines[i] << ',' << io::exactNumber(s.r_m) << ','
        << io::exactNumber(s.beta_rad) << ',' << (ok ? io::exactNumber(s.r_max_m) : "") << ','
        << (ok ? io::exactNumber(s.margin_m) : "") << ',' << (s.violation ? 1 : 0) << ','
        << legName(robot, s.leg) << ',' << s.status << '\n';
  }
  return out.str();
}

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
