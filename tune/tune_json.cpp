// The JSON of tune's results: the objects `calibrate leg`, `simulate
// measurements`, `scenarios generate`, `tune planner` and `tune controller`
// print with --json.

#include "quadtrack/tune/tune_json.hpp"

#include <array>

#include "quadtrack/common/output_fields.hpp"
#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

namespace quadtrack::tune {

namespace {

using nlohmann::json;
using outputs::field;
using outputs::object;

template <typename Archive>
void describeCalibration(Archive& a, const CalibrationResult& r, const std::vector<int>& lines) {
  const Eigen::Vector3d a_m = r.estimate.head<3>(), offset_rad = r.estimate.tail<3>();
  const Eigen::Vector3d a_std = r.std_dev.head<3>(), offset_std = r.std_dev.tail<3>();
  a(field("a", a_m).unit("m").doc("the link lengths a1..a3"));
  a(field("theta_offset", offset_rad).unit("rad").doc("the joint offsets"));
  a(object("std", [&](auto& d) {
     d(field("a", a_std).finiteOrNull().unit("m"));
     d(field("theta_offset", offset_std).finiteOrNull().unit("rad"));
   }).doc("standard deviations; null where a parameter is undetermined"));
  a(field("rms", r.rms_m).unit("m").doc("of the inliers' residuals"));
  a(field("outliers", r.outliers).doc("indices into the measurements, ascending"));
  a(field("warnings", r.warnings));
  std::vector<std::string> names;
  for (int i = 0; i < kLegParameterCount; ++i) names.emplace_back(legParameterName(i));
  a(field("parameters", names).items(kLegParameterCount).doc("the order of determined and of correlation's rows"));
  a(field("determined", r.determined).doc("whether the measurements determine each parameter"));
  a(field("correlation", r.correlation).finiteOrNull().doc("null in rows and columns of undetermined parameters"));
  std::vector<int> outlier_lines;
  for (int i : r.outliers) outlier_lines.push_back(lines.at(static_cast<std::size_t>(i)));
  a(field("outlier_lines", outlier_lines).doc("the outliers' lines of the measurement file"));
  a(field("noise_sigma", r.noise_sigma_m).finiteOrNull().unit("m").doc("per-axis noise estimated from the inliers"));
  a(field("outlier_threshold", r.outlier_threshold_m).unit("m"));
  a(field("measurements", r.measurements));
  a(field("inliers", r.inliers()));
  a(field("iterations", r.iterations).doc("Ceres iterations"));
  a(field("converged", r.converged));
  a(field("termination", r.termination).doc("Ceres' termination"));
}

template <typename Archive>
void describeSimulated(Archive& a, const SimulatedMeasurements& sim, const MeasurementSimParams& params,
                       const std::string& file) {
  a(field("file", file).doc("the measurement file written"));
  a(field("count", sim.measurements.size()));
  a(field("noise", params.noise_m).unit("m").doc("per-axis Gaussian noise"));
  a(field("seed", params.seed));
  a(field("outliers", sim.outliers).doc("rows given a gross error, ascending"));
}

template <typename Archive>
void describeScenarioSet(Archive& a, const std::vector<Scenario>& worlds, const std::vector<std::string>& files,
                         std::uint64_t seed) {
  struct World {
    const Scenario* scenario = nullptr;
    const std::string* file = nullptr;
  };
  std::vector<World> list;
  for (std::size_t i = 0; i < worlds.size(); ++i) list.push_back({&worlds[i], &files.at(i)});
  a(field("count", worlds.size()));
  a(field("seed", seed));
  a(outputs::list("worlds", list, [](auto& w, const World& world) {
    static const Scenario none;
    static const std::string no_file;
    const Scenario& sc = world.scenario != nullptr ? *world.scenario : none;
    w(field("file", world.file != nullptr ? *world.file : no_file));
    w(field("obstacles", sc.obstacles.size()));
    w(field("across_line", obstaclesAcrossLine(sc)).doc("obstacles across the start-goal line"));
    w(field("start", sc.start_W).unit("m"));
    w(field("goal", sc.goal_W).unit("m"));
  }));
}

template <typename Archive>
void describeStats(Archive& a, const WorldSetStats& st) {
  const SuccessInterval ci = wilsonInterval95(st.successes, st.worlds);
  const bool any = st.worlds > 0;
  a(field("worlds", st.worlds));
  a(field("successes", st.successes));
  a(field("success_rate", st.successRate()).nullUnless(any).doc("null without worlds"));
  a(field("success_ci95", std::array<double, 2>{ci.lo, ci.hi})
        .nullUnless(any)
        .in(0, 1)
        .doc("Wilson 95 % interval [lo, hi] of the success rate; null without worlds"));
  a(field("failures", st.failures).doc("plans that failed, by reason"));
  a(field("mean_clearance", st.mean_clearance_m).finiteOrNull().unit("m"));
  a(field("worst_clearance", st.worst_clearance_m).finiteOrNull().unit("m"));
  a(field("length_ratio", st.mean_length_ratio).finiteOrNull().doc("path length over the straight line, mean over successes"));
  a(field("worst_length_ratio", st.worst_length_ratio).finiteOrNull());
  a(field("objective", st.objective).doc("what the tuner minimises"));
}

template <typename Archive>
void describePlannerTuning(Archive& a, const PlannerTuningResult& r, const PlannerTuningParams& p) {
  const auto stats = [](const WorldSetStats& st) { return [&st](auto& o) { describeStats(o, st); }; };
  a(object("params", [&](auto& g) {
    g(field("eta", r.tuned.eta));
    g(field("zeta", r.tuned.zeta));
    g(field("q_star", r.tuned.q_star_m).unit("m"));
    g(field("inflation", r.tuned.inflation_m)
          .finiteOrNull()
          .unit("m")
          .doc("Tuned planner.navigation.inflation for worlds of method navigation; null otherwise"));
    g(field("walk_clearance", r.tuned.walk_clearance_m)
          .finiteOrNull()
          .unit("m")
          .doc("Tuned planner.escape.walk_clearance for worlds of method escape; null otherwise"));
  }));
  a(object("before", stats(r.before)).doc("the tuning worlds with the scenarios' gains"));
  a(object("after", stats(r.after)).doc("the tuning worlds with the tuned gains"));
  a(object("holdout", [&](auto& h) {
    h(object("before", stats(r.holdout_before)));
    h(object("after", stats(r.holdout_after)));
  }).doc("the held-out worlds"));
  a(field("evaluations", r.evaluations));
  a(outputs::embedded("planner", "planner.schema.json#/properties/planner",
                      [&] { return plannerSectionJson(r.planner); })
        .doc("the tuned planner section, as the planner file holds it"));
  a(field("min_clearance", p.min_clearance_m).unit("m"));
  a(field("worst_success_clearance", r.worst_success_clearance_m)
        .finiteOrNull()
        .unit("m")
        .doc("Smallest clearance of a successful tuning plan with the tuned gains; null without one"));
  a(object("perturbation", [&](auto& q) {
     q(field("size", p.perturbation_m).nonNegative().unit("m"));
     q(field("copies", r.perturbed_after.worlds - r.after.worlds).nonNegative());
     q(object("before", stats(r.perturbed_before)));
     q(object("after", stats(r.perturbed_after)));
   }).doc("The objective's plans: the tuning worlds and their perturbed copies"));
  a(field("algorithm", p.algorithm.name()));
  a(field("stages", r.stages).items(1, 2).doc("NLopt stages and how they ended"));
  a(object("worlds", [&](auto& w) {
    w(field("training", r.training));
    w(field("holdout", r.holdout));
  }).doc("world names"));
  a(field("warnings", r.warnings));
}

template <typename Archive>
void describeGainEvaluation(Archive& a, const GainEvaluation& ev) {
  a(field("K", ev.K).finiteOrNull().unit("1/s"));
  a(field("worst_settle_time", ev.worst_settle_time_s).finiteOrNull().unit("s").doc("null when some direction does not settle"));
  a(field("peak_joint_speed", ev.peak_joint_speed_rad_s).unit("rad/s"));
  a(field("feasible", ev.feasible).doc("peak within the limit"));
  a(outputs::list("directions", ev.directions, [](auto& d, const DirectionOutcome& o) {
    d(field("beta", o.beta_rad).unit("rad"));
    d(field("converged", o.converged));
    d(field("settle_time", o.settle_time_s).finiteOrNull().unit("s"));
    d(field("peak_joint_speed", o.peak_joint_speed_rad_s).unit("rad/s"));
  }).items(1, ControllerTuningParams::kMaxDirections).doc("one per step direction (--directions)"));
}

template <typename Archive>
void describeControllerTuning(Archive& a, const ControllerTuningResult& r, const ControllerTuningParams& p) {
  describeGainEvaluation(a, r.after);
  a(field("form", p.form));
  a(field("max_joint_speed", p.max_joint_speed_rad_s).unit("rad/s"));
  a(field("evaluations", r.evaluations));
  a(field("algorithm", p.algorithm.name()));
  a(field("stages", r.stages));
  a(object("before", [&](auto& b) { describeGainEvaluation(b, r.before); }).doc("the leg file's K"));
  a(field("warnings", r.warnings));
}

}  // namespace

json calibrationJson(const CalibrationResult& r, const std::vector<int>& lines) {
  return io::outputJson([&](auto& a) { describeCalibration(a, r, lines); });
}

json simulatedMeasurementsJson(const SimulatedMeasurements& sim, const MeasurementSimParams& params,
                               const std::string& file) {
  return io::outputJson([&](auto& a) { describeSimulated(a, sim, params, file); });
}

json scenarioSetJson(const std::vector<Scenario>& worlds, const std::vector<std::string>& files,
                     std::uint64_t seed) {
  return io::outputJson([&](auto& a) { describeScenarioSet(a, worlds, files, seed); });
}

json worldSetStatsJson(const WorldSetStats& st) {
  return io::outputJson([&](auto& a) { describeStats(a, st); });
}

json plannerSectionJson(const io::PlannerConfig& c) {
  return io::fieldsJson(c)[kPlannerSection];
}

json plannerTuningJson(const PlannerTuningResult& r, const PlannerTuningParams& p) {
  return io::outputJson([&](auto& a) { describePlannerTuning(a, r, p); });
}

json gainEvaluationJson(const GainEvaluation& ev) {
  return io::outputJson([&](auto& a) { describeGainEvaluation(a, ev); });
}

json controllerTuningJson(const ControllerTuningResult& r, const ControllerTuningParams& p) {
  return io::outputJson([&](auto& a) { describeControllerTuning(a, r, p); });
}

std::vector<io::OutputFormat> outputFormats() {
  using io::OutputSchema;
  return {
      {"calibrate-leg", "quadtrack calibrate leg --json",
       "Link lengths and joint offsets fitted to foot measurements (docs/commands/tune.md); null where "
       "a parameter is undetermined.",
       [] {
         const CalibrationResult r;
         const std::vector<int> lines;
         return OutputSchema::described([&](OutputSchema& a) { describeCalibration(a, r, lines); });
       }},
      {"simulate-measurements", "quadtrack simulate measurements --json",
       "A synthetic measurement file written from a known leg (docs/commands/tune.md).",
       [] {
         const SimulatedMeasurements sim;
         const MeasurementSimParams params;
         const std::string file;
         return OutputSchema::described([&](OutputSchema& a) { describeSimulated(a, sim, params, file); });
       }},
      {"scenarios-generate", "quadtrack scenarios generate --json",
       "A set of generated worlds (docs/commands/tune.md).",
       [] {
         const std::vector<Scenario> worlds;
         const std::vector<std::string> files;
         return OutputSchema::described([&](OutputSchema& a) { describeScenarioSet(a, worlds, files, 0); });
       }},
      {"tune-planner", "quadtrack tune planner --json",
       "eta, zeta and Q* tuned over worlds, before and after, on the tuning and held-out worlds "
       "(docs/commands/tune.md).",
       [] {
         const PlannerTuningResult r;
         const PlannerTuningParams p;
         return OutputSchema::described([&](OutputSchema& a) { describePlannerTuning(a, r, p); });
       }},
      {"tune-controller", "quadtrack tune controller --json",
       "The controller gain K tuned for the worst settle time within a joint-speed limit "
       "(docs/commands/tune.md).",
       [] {
         const ControllerTuningResult r;
         const ControllerTuningParams p;
         return OutputSchema::described([&](OutputSchema& a) { describeControllerTuning(a, r, p); });
       }},
  };
}

}  // namespace quadtrack::tune
