// quadtrack.tune: leg calibration and gain tuning, with the CLI's checkpoints
// and a progress callback.

#include "python/src/common.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/tune/checkpoint.hpp"
#include "quadtrack/tune/controller_tuning.hpp"
#include "quadtrack/tune/leg_calibration.hpp"
#include "quadtrack/tune/measurements.hpp"
#include "quadtrack/tune/optimizer.hpp"
#include "quadtrack/tune/planner_tuning.hpp"
#include "quadtrack/tune/tune_json.hpp"
#include "quadtrack/tune/scenario_generator.hpp"

namespace quadtrack::python {

namespace {

struct PlannerTuningData {
  tune::PlannerTuningResult result;
  tune::PlannerTuningParams params;
};

struct ControllerTuningData {
  tune::ControllerTuningResult result;
  tune::ControllerTuningParams params;
};

struct ScenarioSetData {
  std::vector<Scenario> worlds;
  std::vector<std::string> files;
  std::uint64_t seed = 1;
};

struct LegCalibrationData {
  tune::CalibrationResult result;
  std::vector<int> lines;
  ControllerParams controller;
};

// The progress callback's argument.
py::dict progressDict(const tune::OptimizationProgress& p) {
  py::dict d;
  d["evaluations"] = p.evaluations;
  d["max_evaluations"] = p.max_evaluations;
  d["replayed"] = p.replayed;
  d["best_objective"] = p.have_best ? py::cast(p.best.objective) : py::none();
  d["best_feasible"] = p.best_feasible;
  d["elapsed"] = p.elapsed_s;
  d["remaining"] = p.remaining_s;
  return d;
}

// A tuning job as the CLI runs it (runTuningJob): its checkpoint opened for
// `job`, removed again when the job is refused before its first evaluation;
// the progress callback called with the GIL; the whole interruptible.
template <typename Run>
auto runJob(const std::string& checkpoint, const std::string& job, const py::object& progress,
            const Run& run) {
  std::unique_ptr<tune::EvaluationJournal> journal;
  bool created = false;
  if (!checkpoint.empty()) {
    io::requireWritableFile(checkpoint);
    journal = tune::openJournal(checkpoint, job, &created);
  }
  tune::ProgressCallback callback;
  if (!progress.is_none()) {
    PyCallback f(progress);
    callback = [f](const tune::OptimizationProgress& p) {
      py::gil_scoped_acquire gil;
      f(progressDict(p));
    };
  }
  try {
    return interruptible([&] { return run(journal.get(), callback); });
  } catch (...) {
    tune::discardUnusedJournal(&journal, created);
    throw;
  }
}

tune::GainRange rangeOf(const char* key, const std::optional<std::pair<double, double>>& given,
                        tune::GainRange fallback) {
  (void)key;
  return given ? tune::GainRange{given->first, given->second} : fallback;
}

// The settings' keys (their descriptions') that differ from the keyword arguments.
const KeyMap kPlannerKeys = {{"max_evaluations", "max_evals"}};

const KeyMap kControllerKeys = {
    {"k_min", "gain_bounds"}, {"k_max", "gain_bounds"}, {"max_evaluations", "max_evals"}};

}  // namespace

void bindTune(py::module_& m) {
  bindResult<PlannerTuningData>(m, "PlannerTuning",
                                "What `quadtrack tune planner --json` prints, as attributes, plus "
                                "`planner` (the tuned PlannerParams).")
      .def_property_readonly("planner",
                             [](const Result<PlannerTuningData>& r) { return r.value.result.planner; })
      .def_property_readonly(
          "replayed", [](const Result<PlannerTuningData>& r) { return r.value.result.replayed; },
          "Evaluations taken from the checkpoint (the CLI says it on stderr).");
  m.def(
      "tune_planner",
      [](const std::vector<std::string>& scenarios, double min_clearance, int max_evals,
         std::optional<std::string> algorithm, std::uint64_t seed, int jobs, double holdout,
         double perturbation, int perturbed_copies, std::optional<std::pair<double, double>> eta,
         std::optional<std::pair<double, double>> zeta,
         std::optional<std::pair<double, double>> q_star, const std::string& checkpoint,
         const py::object& progress) {
        Result<PlannerTuningData> r;
        tune::PlannerTuningParams& p = r.value.params;
        p.min_clearance_m = min_clearance;
        p.max_evaluations = max_evals;
        p.seed = seed;
        p.jobs = jobs;
        p.holdout_fraction = holdout;
        p.perturbation_m = perturbation;
        p.perturbed_copies = perturbed_copies;
        p.eta = rangeOf("eta", eta, p.eta);
        p.zeta = rangeOf("zeta", zeta, p.zeta);
        p.q_star_m = rangeOf("q_star", q_star, p.q_star_m);
        withKeys(kPlannerKeys, [&] {
          if (algorithm) p.algorithm = tune::parseOptimizerSpec(*algorithm, tune::ProblemKind::kBounds);
          tune::validate(p);
          const std::vector<tune::TuningWorld> worlds = tune::loadTuningWorlds(scenarios);
          r.value.result = runJob(checkpoint, tune::plannerTuningJob(worlds, p), progress,
                                  [&](tune::EvaluationJournal* journal, const tune::ProgressCallback& cb) {
                                    return tune::tunePlanner(worlds, p, journal, cb);
                                  });
        });
        r.json = [](const PlannerTuningData& d) { return tune::plannerTuningJson(d.result, d.params); };
        return r;
      },
      py::arg("scenarios"), py::kw_only(), py::arg("min_clearance"), py::arg("max_evals") = 200,
      py::arg("algorithm") = py::none(), py::arg("seed") = 1, py::arg("jobs") = 1,
      py::arg("holdout") = 0.25, py::arg("perturbation") = 0.3, py::arg("perturbed_copies") = 4,
      py::arg("eta") = py::none(), py::arg("zeta") = py::none(), py::arg("q_star") = py::none(),
      py::arg("checkpoint") = "", py::arg("progress") = py::none(),
      "Tunes eta, zeta and Q* over scenario files or folders (`quadtrack tune planner`). "
      "progress(dict) is called after every evaluation; checkpoint=PATH journals them so that "
      "an interrupted job (Ctrl-C, a kill) started again resumes where it stopped.");

  bindResult<ControllerTuningData>(m, "ControllerTuning",
                                   "What `quadtrack tune controller --json` prints.")
      .def_property_readonly(
          "replayed", [](const Result<ControllerTuningData>& r) { return r.value.result.replayed; },
          "Evaluations taken from the checkpoint.");
  m.def(
      "tune_controller",
      [](const io::LegConfig& leg, double max_joint_speed, int directions, double r_m,
         const std::string& form, std::pair<double, double> gain_bounds, int max_evals,
         std::optional<std::string> algorithm, std::uint64_t seed, int jobs,
         const std::string& checkpoint, const py::object& progress) {
        Result<ControllerTuningData> r;
        tune::ControllerTuningParams& p = r.value.params;
        p.max_joint_speed_rad_s = max_joint_speed;
        p.directions = directions;
        p.step_r_m = r_m;
        p.k_min = gain_bounds.first;
        p.k_max = gain_bounds.second;
        p.max_evaluations = max_evals;
        p.seed = seed;
        p.jobs = jobs;
        withKeys(kControllerKeys, [&] {
          p.form = tune::gainFormFromName(form);
          if (algorithm)
            p.algorithm = tune::parseOptimizerSpec(*algorithm, tune::ProblemKind::kConstrained);
          tune::validate(p);
          r.value.result = runJob(checkpoint, tune::controllerTuningJob(leg, p), progress,
                                  [&](tune::EvaluationJournal* journal, const tune::ProgressCallback& cb) {
                                    return tune::tuneController(leg, p, journal, cb);
                                  });
        });
        r.json = [](const ControllerTuningData& d) {
          return tune::controllerTuningJson(d.result, d.params);
        };
        return r;
      },
      py::arg("leg"), py::kw_only(), py::arg("max_joint_speed"), py::arg("directions") = 8,
      py::arg("r") = 0.02, py::arg("form") = "diagonal", py::arg("gain_bounds") = std::make_pair(0.1, 1000.0),
      py::arg("max_evals") = 300, py::arg("algorithm") = py::none(), py::arg("seed") = 1,
      py::arg("jobs") = 1, py::arg("checkpoint") = "", py::arg("progress") = py::none(),
      "Tunes K for the worst settle time under a joint-speed limit (`quadtrack tune controller`).");

  bindResult<ScenarioSetData>(m, "ScenarioSet",
                              "What `quadtrack scenarios generate --json` prints, plus `scenarios` "
                              "(the worlds as Scenario objects) and `files`.")
      .def_property_readonly("scenarios", [](const Result<ScenarioSetData>& r) { return r.value.worlds; })
      .def_property_readonly("files", [](const Result<ScenarioSetData>& r) { return r.value.files; });
  m.def(
      "generate_scenarios",
      [](int count, const std::string& out, std::uint64_t seed, std::pair<int, int> obstacles,
         double clearance) {
        Result<ScenarioSetData> r;
        tune::ScenarioGenParams gen;
        gen.count = count;
        gen.seed = seed;
        gen.min_obstacles = obstacles.first;
        gen.max_obstacles = obstacles.second;
        gen.clearance_m = clearance;
        r.value.seed = seed;
        withKeys({{"min_obstacles", "obstacles"}, {"max_obstacles", "obstacles"}},
                 [&] {
                   tune::validate(gen);
                   tune::requireScenarioSetFolder(out);
                   r.value.worlds = interruptible([&] { return tune::generateScenarios(gen); });
                 });
        r.value.files = tune::writeScenarioSet(out, r.value.worlds);
        r.json = [](const ScenarioSetData& d) { return tune::scenarioSetJson(d.worlds, d.files, d.seed); };
        return r;
      },
      py::arg("count"), py::kw_only(), py::arg("out"), py::arg("seed") = 1,
      py::arg("obstacles") = std::make_pair(3, 8), py::arg("clearance") = 0.25,
      "Random solvable 10 m x 10 m worlds written to out/world_NNNN.yaml (`quadtrack scenarios "
      "generate`).");

  bindResult<LegCalibrationData>(m, "LegCalibration",
                                 "What `quadtrack calibrate leg --json` prints, plus `leg` (the "
                                 "calibrated Leg, the starting leg's controller kept).")
      .def_property_readonly("leg", [](const Result<LegCalibrationData>& r) {
        return io::LegConfig{r.value.result.leg, r.value.controller};
      });
  m.def(
      "calibrate_leg",
      [](const std::string& measurements, const io::LegConfig& init, const std::string& loss,
         double loss_scale, double outlier_threshold) {
        tune::CalibrationOptions options;
        Result<LegCalibrationData> r;
        r.value.controller = init.controller;
        withKeys({},  // the settings' keys are the keyword arguments
                 [&] {
                   options.loss = tune::lossFromName(loss);
                   options.loss_scale_m = loss_scale;
                   options.outlier_threshold_m = outlier_threshold;
                   tune::validate(options);
                 });
        const std::vector<tune::LegMeasurement> data =
            tune::loadMeasurementsCsv(measurements, &r.value.lines);
        r.value.result = io::withFile(measurements, [&] {
          py::gil_scoped_release release;
          return tune::calibrateLeg(data, init.leg, options);
        });
        r.json = [](const LegCalibrationData& d) { return tune::calibrationJson(d.result, d.lines); };
        return r;
      },
      py::arg("measurements"), py::arg("init"), py::kw_only(),
      py::arg("loss") = tune::lossName(tune::CalibrationOptions{}.loss),
      py::arg("loss_scale") = tune::CalibrationOptions{}.loss_scale_m,
      py::arg("outlier_threshold") = 0.0,
      "Fits a1..a3 and the joint offsets to a measurements CSV with Ceres (`quadtrack calibrate "
      "leg`).");
}

}  // namespace quadtrack::python
