#include "quadtrack/tune/summary.hpp"

#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/tune/tune_json.hpp"

namespace quadtrack::tune {

namespace {

std::string duration(double s) {
  if (s < 60.0) return formatSignificant(std::ceil(s), 3) + " s";
  const long total = std::lround(s);
  return std::to_string(total / 60) + " min " + std::to_string(total % 60) + " s";
}

}  // namespace

// --- calibrate leg -------------------------------------------------------------

std::string CalibrationSummary::briefReport() const {
  const CalibrationResult& r = result;
  std::ostringstream s;
  s << "calibrate leg: " << r.measurements << " measurements, " << r.inliers() << " inliers, "
    << r.outliers.size() << " outliers (residual > " << formatSignificant(r.outlier_threshold_m * 1e3, 4)
    << " mm); RMS residual " << formatSignificant(r.rms_m * 1e3, 4) << " mm, noise "
    << formatSignificant(r.noise_sigma_m * 1e3, 4) << " mm per axis; Ceres " << r.termination << " after "
    << r.iterations << " iterations";
  return s.str();
}

std::string CalibrationSummary::fullReport() const {
  const CalibrationResult& r = result;
  std::ostringstream out;
  out << briefReport() << "\n";
  const Eigen::Matrix<double, 6, 1> from =
      (Eigen::Matrix<double, 6, 1>() << start.a_m, start.theta_offset_rad).finished();
  for (int i = 0; i < kLegParameterCount; ++i) {
    const char* unit = i < 3 ? " m" : " rad";
    out << "  " << std::left << std::setw(7) << legParameterName(i) << std::right << std::setw(14)
        << formatSignificant(r.estimate(i), 8) << unit;
    if (r.determined[static_cast<std::size_t>(i)])
      out << "  std " << formatSignificant(r.std_dev(i), 3) << unit;
    else
      out << "  not determined (held)";
    out << "  (start " << formatSignificant(from(i)) << ")\n";
  }
  std::string strong;
  for (int i = 0; i < kLegParameterCount; ++i)
    for (int j = i + 1; j < kLegParameterCount; ++j)
      if (std::abs(r.correlation(i, j)) >= 0.5)
        strong += std::string(strong.empty() ? "" : ", ") + legParameterName(i) + "/" +
                  legParameterName(j) + " " + formatSignificant(r.correlation(i, j), 3);
  out << "  correlations |rho| >= 0.5: " << (strong.empty() ? "none" : strong) << "\n";
  if (!r.outliers.empty()) {
    out << "  outliers (data row: file line):";
    for (int i : r.outliers) out << " " << i << ":" << lines[static_cast<std::size_t>(i)];
    out << "\n";
  }
  return out.str();
}

nlohmann::json CalibrationSummary::toJson() const { return calibrationJson(result, lines); }

CalibrationSummary calibrateLegCsv(const std::string& measurements_csv, const LegParams& start,
                                   const CalibrationOptions& options) {
  CalibrationSummary s;
  s.start = start;
  const std::vector<LegMeasurement> data = loadMeasurementsCsv(measurements_csv, &s.lines);
  s.result = io::withFile(measurements_csv, [&] { return calibrateLeg(data, start, options); });
  return s;
}

// --- simulate measurements, scenarios generate -----------------------------------

std::string simulatedMeasurementsReport(const SimulatedMeasurements& sim,
                                        const MeasurementSimParams& params,
                                        const std::string& file, const std::string& leg_source) {
  std::ostringstream s;
  s << "wrote " << file << ": " << sim.measurements.size() << " measurements of " << leg_source
    << " (noise " << params.noise_m << " m per axis, " << sim.outliers.size() << " outliers, seed "
    << params.seed << ")\n";
  return s.str();
}

std::string scenarioSetReport(const std::vector<Scenario>& worlds, const ScenarioGenParams& params,
                              const std::string& folder) {
  std::ostringstream s;
  s << "wrote " << worlds.size() << " worlds to " << folder << "/ (obstacles "
    << params.min_obstacles << ":" << params.max_obstacles << ", seed " << params.seed
    << ", a path with clearance " << params.clearance_m << " m in each)\n";
  return s.str();
}

// --- tune planner ----------------------------------------------------------------

namespace {

void plannerTable(std::ostream& out, const PlannerTuningResult& r) {
  const WorldSetStats* cols[4] = {&r.before, &r.after, &r.holdout_before, &r.holdout_after};
  const auto cell = [](double v, int precision) {
    return std::isfinite(v) ? formatSignificant(v, precision) : std::string("-");
  };
  const auto row = [&](const std::string& label,
                       const std::function<std::string(const WorldSetStats&)>& f) {
    out << "  " << std::left << std::setw(22) << label << std::right;
    for (int c = 0; c < 4; ++c) out << std::setw(c == 2 ? 14 : 11) << f(*cols[c]);
    out << "\n";
  };
  out << "  " << std::left << std::setw(22) << "" << std::right << std::setw(22)
      << ("tuning (" + std::to_string(r.before.worlds) + " worlds)") << std::setw(25)
      << ("held out (" + std::to_string(r.holdout_before.worlds) + " worlds)") << "\n";
  row("", [&](const WorldSetStats& st) {
    return &st == &r.before || &st == &r.holdout_before ? "Table I" : "tuned";
  });
  row("success rate",
      [&](const WorldSetStats& st) { return st.worlds > 0 ? formatSignificant(st.successRate(), 3) : "-"; });
  row("  95 % interval", [&](const WorldSetStats& st) {
    if (st.worlds == 0) return std::string("-");
    const SuccessInterval ci = wilsonInterval95(st.successes, st.worlds);
    std::ostringstream text;
    text << std::fixed << std::setprecision(2) << ci.lo << "-" << ci.hi;
    return text.str();
  });
  for (const auto& entry : kPlanFailureNames) {
    row(std::string("  ") + entry.name, [&, key = entry.value](const WorldSetStats& st) {
      return std::to_string(st.failures[key]);
    });
  }
  row("mean clearance [m]", [&](const WorldSetStats& st) { return cell(st.mean_clearance_m, 4); });
  row("worst clearance [m]", [&](const WorldSetStats& st) { return cell(st.worst_clearance_m, 4); });
  row("length ratio (mean)", [&](const WorldSetStats& st) { return cell(st.mean_length_ratio, 5); });
  row("length ratio (worst)",
      [&](const WorldSetStats& st) { return cell(st.worst_length_ratio, 5); });
}

}  // namespace

std::string PlannerTuningSummary::plannerYaml() const { return io::toYaml(result.planner); }

std::string PlannerTuningSummary::fullReport() const {
  const PlannerTuningResult& r = result;
  const PlannerTuningParams& p = params;
  std::ostringstream out;
  out << "tune planner: " << r.evaluations << " evaluations with " << p.algorithm.name() << " (";
  for (std::size_t i = 0; i < r.stages.size(); ++i) out << (i ? "; " : "") << r.stages[i];
  if (r.stages.empty()) out << "no stage run";
  out << "); success = reached with clearance >= " << p.min_clearance_m << " m\n";
  const int copies = r.perturbed_after.worlds - r.after.worlds;
  out << "  objective over " << r.after.worlds << " tuning worlds";
  if (copies > 0) out << " and " << copies << " copies perturbed by up to " << p.perturbation_m << " m";
  out << ": success " << formatSignificant(r.perturbed_before.successRate(), 3) << " (Table I) -> "
      << formatSignificant(r.perturbed_after.successRate(), 3) << " (tuned)\n";
  if (std::isfinite(r.tuned.inflation_m)) {
    out << "  tuned: planner.navigation.inflation " << formatSignificant(r.tuned.inflation_m)
        << " m (the worlds': " << formatSignificant(worlds_inflation_m)
        << " m; method navigation does not use eta, zeta and Q*)\n";
  } else {
    out << "  tuned: eta " << formatSignificant(r.tuned.eta) << ", zeta " << formatSignificant(r.tuned.zeta) << ", Q* "
        << formatSignificant(r.tuned.q_star_m) << " m (Table I: " << formatSignificant(FieldParams{}.eta) << ", "
        << formatSignificant(FieldParams{}.zeta) << ", " << formatSignificant(FieldParams{}.q_star_m) << " m)";
    if (std::isfinite(r.tuned.walk_clearance_m))
      out << ", planner.escape.walk_clearance " << formatSignificant(r.tuned.walk_clearance_m)
          << " m (the worlds': " << formatSignificant(worlds_walk_clearance_m) << " m)";
    out << "\n";
  }
  plannerTable(out, r);
  out << plannerYaml();
  return out.str();
}

nlohmann::json PlannerTuningSummary::toJson() const { return plannerTuningJson(result, params); }

// --- tune controller ---------------------------------------------------------------

namespace {

void gainLine(std::ostream& out, const char* label, const GainEvaluation& ev) {
  out << "  " << label << ": K = [";
  for (int i = 0; i < 3; ++i) {
    out << (i ? "; " : "");
    for (int j = 0; j < 3; ++j) out << (j ? " " : "") << formatSignificant(ev.K(i, j), 5);
  }
  out << "] 1/s; worst settle time "
      << (std::isnan(ev.worst_settle_time_s) ? std::string("never (a step does not settle)")
                                             : formatSignificant(ev.worst_settle_time_s, 4) + " s")
      << "; peak joint speed " << formatSignificant(ev.peak_joint_speed_rad_s, 4) << " rad/s"
      << (ev.feasible ? "" : " (over the limit)") << "\n";
}

}  // namespace

std::string ControllerTuningSummary::fullReport() const {
  const ControllerTuningResult& r = result;
  const ControllerTuningParams& p = params;
  std::ostringstream out;
  out << "tune controller: " << r.evaluations << " evaluations with " << p.algorithm.name() << ", "
      << gainFormName(p.form) << " K, " << p.directions << " directions, r = " << p.step_r_m
      << " m, joint-speed limit " << p.max_joint_speed_rad_s << " rad/s\n";
  gainLine(out, "leg file", r.before);
  gainLine(out, "tuned   ", r.after);
  out << "  beta [rad]  settle [s]  peak joint speed [rad/s]\n";
  for (const DirectionOutcome& d : r.after.directions)
    out << "  " << std::setw(10) << formatSignificant(d.beta_rad, 4) << "  " << std::setw(10)
        << (d.converged ? formatSignificant(d.settle_time_s, 4) : std::string("never")) << "  " << std::setw(10)
        << formatSignificant(d.peak_joint_speed_rad_s, 4) << "\n";
  return out.str();
}

nlohmann::json ControllerTuningSummary::toJson() const {
  return controllerTuningJson(result, params);
}

// --- progress ----------------------------------------------------------------------

std::string progressReport(const std::string& label, const OptimizationProgress& p,
                           const std::string& best, bool done) {
  std::string line = label + ": " + std::to_string(p.evaluations) + "/" +
                     std::to_string(p.max_evaluations) + " evaluations";
  if (p.replayed > 0) line += " (" + std::to_string(p.replayed) + " from the checkpoint)";
  if (p.have_best) line += ", best " + best;
  line += done ? ", done in " + duration(p.elapsed_s) : ", about " + duration(p.remaining_s) + " left";
  return line;
}

std::string plannerBestReport(const Evaluation& best, int plans_per_evaluation) {
  return describeObjective(best.objective, plans_per_evaluation);
}

std::string controllerBestReport(const Evaluation& best, bool feasible) {
  return "worst settle time " + formatSignificant(best.objective, 4) + " s" +
         (feasible ? "" : " (over the speed limit)");
}

}  // namespace quadtrack::tune
