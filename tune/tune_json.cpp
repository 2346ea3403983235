// The JSON of tune's results: the objects `calibrate leg`, `simulate
// measurements`, `scenarios generate`, `tune planner` and `tune controller`
// print with --json.

#include "quadtrack/tune/tune_json.hpp"

#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

namespace quadtrack::tune {

namespace {

using io::finiteOrNull;
using nlohmann::json;

// Rows of a matrix as arrays (NaN and inf as null).
template <typename Derived>
json rowsJson(const Eigen::MatrixBase<Derived>& m) {
  json out = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) out.push_back(io::jsonArray(m.row(i)));
  return out;
}

}  // namespace

json calibrationJson(const CalibrationResult& r, const std::vector<int>& lines) {
  json j;
  j["a"] = io::jsonArray(r.estimate.head<3>());
  j["theta_offset"] = io::jsonArray(r.estimate.tail<3>());
  j["std"] = {{"a", io::jsonArray(r.std_dev.head<3>())},
              {"theta_offset", io::jsonArray(r.std_dev.tail<3>())}};
  j["rms"] = r.rms_m;
  j["outliers"] = r.outliers;
  j["warnings"] = r.warnings;
  json names = json::array(), determined = json::array();
  for (int i = 0; i < kLegParameterCount; ++i) {
    names.push_back(legParameterName(i));
    determined.push_back(r.determined[static_cast<std::size_t>(i)]);
  }
  j["parameters"] = names;
  j["determined"] = determined;
  j["correlation"] = rowsJson(r.correlation);
  json outlier_lines = json::array();
  for (int i : r.outliers) outlier_lines.push_back(lines[static_cast<std::size_t>(i)]);
  j["outlier_lines"] = outlier_lines;
  j["noise_sigma"] = finiteOrNull(r.noise_sigma_m);
  j["outlier_threshold"] = r.outlier_threshold_m;
  j["measurements"] = r.measurements;
  j["inliers"] = r.inliers();
  j["iterations"] = r.iterations;
  j["converged"] = r.converged;
  j["termination"] = r.termination;
  return j;
}

json simulatedMeasurementsJson(const SimulatedMeasurements& sim,
                               const MeasurementSimParams& params, const std::string& file) {
  return {{"file", file},
          {"count", sim.measurements.size()},
          {"noise", params.noise_m},
          {"seed", params.seed},
          {"outliers", sim.outliers}};
}

json scenarioSetJson(const std::vector<Scenario>& worlds, const std::vector<std::string>& files,
                     std::uint64_t seed) {
  json list = json::array();
  for (std::size_t i = 0; i < worlds.size(); ++i) {
    list.push_back({{"file", files.at(i)},
                    {"obstacles", worlds[i].obstacles.size()},
                    {"across_line", obstaclesAcrossLine(worlds[i])},
                    {"start", io::jsonArray(worlds[i].start_W)},
                    {"goal", io::jsonArray(worlds[i].goal_W)}});
  }
  return {{"count", worlds.size()}, {"seed", seed}, {"worlds", list}};
}

namespace {
json failuresJson(const fields::EnumCounts<PlanFailure>& failures) {
  json out = json::object();
  for (const auto& entry : kPlanFailureNames) out[entry.name] = failures[entry.value];
  return out;
}
}  // namespace

json worldSetStatsJson(const WorldSetStats& st) {
  const SuccessInterval ci = wilsonInterval95(st.successes, st.worlds);
  return {{"worlds", st.worlds},
          {"successes", st.successes},
          {"success_rate", st.worlds > 0 ? json(st.successRate()) : json(nullptr)},
          {"success_ci95", st.worlds > 0 ? json::array({ci.lo, ci.hi}) : json(nullptr)},
          {"failures", failuresJson(st.failures)},
          {"mean_clearance", finiteOrNull(st.mean_clearance_m)},
          {"worst_clearance", finiteOrNull(st.worst_clearance_m)},
          {"length_ratio", finiteOrNull(st.mean_length_ratio)},
          {"worst_length_ratio", finiteOrNull(st.worst_length_ratio)},
          {"objective", st.objective}};
}

json plannerSectionJson(const io::PlannerConfig& c) {
  return io::fieldsJson(c)[kPlannerSection];
}

json plannerTuningJson(const PlannerTuningResult& r, const PlannerTuningParams& p) {
  json stages = r.stages;
  return {{"params",
           {{"eta", r.tuned.eta},
            {"zeta", r.tuned.zeta},
            {"q_star", r.tuned.q_star_m},
            {"inflation", finiteOrNull(r.tuned.inflation_m)},
            {"walk_clearance", finiteOrNull(r.tuned.walk_clearance_m)}}},
          {"before", worldSetStatsJson(r.before)},
          {"after", worldSetStatsJson(r.after)},
          {"holdout",
           {{"before", worldSetStatsJson(r.holdout_before)},
            {"after", worldSetStatsJson(r.holdout_after)}}},
          {"evaluations", r.evaluations},
          {"planner", plannerSectionJson(r.planner)},
          {"min_clearance", p.min_clearance_m},
          {"worst_success_clearance", finiteOrNull(r.worst_success_clearance_m)},
          {"perturbation",
           {{"size", p.perturbation_m},
            {"copies", r.perturbed_after.worlds - r.after.worlds},
            {"before", worldSetStatsJson(r.perturbed_before)},
            {"after", worldSetStatsJson(r.perturbed_after)}}},
          {"algorithm", p.algorithm.name()},
          {"stages", stages},
          {"worlds", {{"training", r.training}, {"holdout", r.holdout}}},
          {"warnings", r.warnings}};
}

json gainEvaluationJson(const GainEvaluation& ev) {
  json dirs = json::array();
  for (const DirectionOutcome& d : ev.directions) {
    dirs.push_back({{"beta", d.beta_rad},
                    {"converged", d.converged},
                    {"settle_time", finiteOrNull(d.settle_time_s)},
                    {"peak_joint_speed", d.peak_joint_speed_rad_s}});
  }
  return {{"K", rowsJson(ev.K)},
          {"worst_settle_time", finiteOrNull(ev.worst_settle_time_s)},
          {"peak_joint_speed", ev.peak_joint_speed_rad_s},
          {"feasible", ev.feasible},
          {"directions", dirs}};
}

json controllerTuningJson(const ControllerTuningResult& r, const ControllerTuningParams& p) {
  json j = gainEvaluationJson(r.after);
  j["form"] = gainFormName(p.form);
  j["max_joint_speed"] = p.max_joint_speed_rad_s;
  j["evaluations"] = r.evaluations;
  j["algorithm"] = p.algorithm.name();
  j["stages"] = r.stages;
  j["before"] = gainEvaluationJson(r.before);
  j["warnings"] = r.warnings;
  return j;
}

}  // namespace quadtrack::tune
