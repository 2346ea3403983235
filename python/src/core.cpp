// The core at the module's top: scenarios, planner settings, legs, robots;
// plan, crab steps, the leg's kinematics and controller, track and walk.

#include <cmath>

#include "python/src/common.hpp"
#include "quadtrack/app/walk_job.hpp"
#include "quadtrack/control/controller.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/walk/default_robot.hpp"

namespace quadtrack::python {

namespace {

// The crab steps are cut on first use (steps, crab_steps, to_dict): plan()
// itself costs what the C++ plan() costs.
struct PlanData {
  PlanResult plan;
  double step_r_m = 0.0;
  mutable std::optional<std::vector<CrabStep>> steps;
  const std::vector<CrabStep>& crabSteps() const {
    if (!steps) steps = discretizePath(plan.path_W, step_r_m);
    return *steps;
  }
};

struct TrackData {
  TrackResult track;
  bool reachable = false;
};

// A read-only NumPy view of `rows` x `cols` doubles owned by `owner`.
py::array view(const double* data, py::ssize_t rows, py::ssize_t cols, py::ssize_t row_stride,
               const py::handle& owner) {
  py::array a(py::dtype::of<double>(), {rows, cols},
              {row_stride, static_cast<py::ssize_t>(sizeof(double))}, data, owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

// steps.csv's columns: r, beta, x, y (the body after the step).
py::array stepsArray(const std::vector<CrabStep>& steps) {
  py::array_t<double> a({static_cast<py::ssize_t>(steps.size()), py::ssize_t{4}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const auto k = static_cast<py::ssize_t>(i);
    w(k, 0) = steps[i].r_m;
    w(k, 1) = steps[i].beta_rad;
    w(k, 2) = steps[i].end_W.x();
    w(k, 3) = steps[i].end_W.y();
  }
  return std::move(a);
}

std::vector<Eigen::Vector2d> pathOf(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw ParamError("path", "an N x 2 array of floor points [m]",
                     "an array of shape " + shapeText(a));
  std::vector<Eigen::Vector2d> path(static_cast<std::size_t>(a.shape(0)));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) path[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1)};
  return path;
}

// Track samples as columns: t (N,), and (N, 3) arrays.
template <typename Get>
py::array sampleColumn(const TrackResult& t, const Get& get) {
  py::array_t<double> a({static_cast<py::ssize_t>(t.samples.size()), py::ssize_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const Eigen::Vector3d v = get(t.samples[i]);
    for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = v(k);
  }
  return std::move(a);
}

// The scenario's potential field, built once for repeated plans of the same
// world: makeField validates every obstacle (building its key's text), which is
// a few percent of a paper plan's 17 us. Keyed by the field's whole content,
// so a different world never sees another's field.
bool sameField(const Scenario& a, const Scenario& b) {
  const FieldParams &f = a.field, &g = b.field;
  if (f.eta != g.eta || f.zeta != g.zeta || f.q_star_m != g.q_star_m ||
      f.d_goal_star_m != g.d_goal_star_m || f.repulsion != g.repulsion || f.ge_cui_n != g.ge_cui_n ||
      a.goal_W != b.goal_W || a.obstacles.size() != b.obstacles.size())
    return false;
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    const CircleObstacle &o = a.obstacles[i], &q = b.obstacles[i];
    if (o.center_W != q.center_W || o.radius_m != q.radius_m || o.velocity_W_m_s != q.velocity_W_m_s)
      return false;
  }
  return true;
}

const PotentialField& fieldOf(const Scenario& s) {
  struct Cached {
    Scenario scenario;
    PotentialField field;
  };
  thread_local std::optional<Cached> cache;
  if (!cache || !sameField(cache->scenario, s)) {
    cache.reset();
    cache.emplace(Cached{s, makeField(s)});
  }
  return cache->field;
}

const char* const kScenarioDoc =
    "A world to plan in (the scenario YAML): start, goal, obstacles, field and planner settings, "
    "crab step length. Scenario(**keys) takes the YAML's keys "
    "(start=[0, 0], goal=[8, 8], obstacles=[{'center': [1, 3], 'radius': 0.25}], "
    "planner={...}, steps={'r': 0.02}) and checks them as the file reader does; a key left out "
    "takes its default (Scenario().to_yaml() shows them all).";

void bindScenario(py::module_& m) {
  py::class_<Scenario>(m, "Scenario", kScenarioDoc)
      .def(py::init([](const py::kwargs& kw) {
             return io::parseScenarioOver(Scenario{}, yamlOfKwargs(kw), "Scenario(keyword arguments)");
           }),
           "Scenario(**keys): the scenario YAML's keys as keyword arguments; those left out take "
           "their defaults.")
      .def_static("from_yaml", &io::loadScenario, py::arg("path"), "Reads a scenario YAML file.")
      .def_static("from_text", &io::parseScenario, py::arg("text"), py::arg("source") = "<text>",
                  "Parses scenario YAML text; `source` names it in messages.")
      .def_static("paper", &paper::scenario, "The paper's world (section V, Table I).")
      .def("to_yaml", [](const Scenario& s) { return io::toYaml(s); },
           "The YAML text that from_text reads back to the same values.")
      .def_property_readonly("start", [](const Scenario& s) { return s.start_W; }, "[m]")
      .def_property_readonly("goal", [](const Scenario& s) { return s.goal_W; }, "[m]")
      .def_property_readonly(
          "obstacles",
          [](const Scenario& s) {
            py::array_t<double> a({static_cast<py::ssize_t>(s.obstacles.size()), py::ssize_t{3}});
            auto w = a.mutable_unchecked<2>();
            for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
              const auto k = static_cast<py::ssize_t>(i);
              w(k, 0) = s.obstacles[i].center_W.x();
              w(k, 1) = s.obstacles[i].center_W.y();
              w(k, 2) = s.obstacles[i].radius_m;
            }
            return a;
          },
          "N x 3: centre x, y and radius [m]")
      .def_property_readonly("step_r", [](const Scenario& s) { return s.step_r_m; },
                             "crab step length r [m]")
      .def_property_readonly(
          "planner", [](const Scenario& s) { return io::PlannerConfig{s.field, s.planner}; },
          "The field and planner settings (a PlannerConfig).")
      .def(
          "with_planner",
          [](Scenario s, const io::PlannerConfig& c) {
            s.field = c.field;
            s.planner = c.planner;
            validate(s);
            return s;
          },
          py::arg("planner"),
          "A copy whose gains and descent settings are `planner`'s (as `plan --planner`).")
      .def("__repr__", [](const Scenario& s) { return "Scenario(\n" + io::toYaml(s) + ")"; });

  py::class_<io::PlannerConfig>(
      m, "PlannerParams",
      "The planner section (field gains and descent settings), as `tune planner --out` writes "
      "it. PlannerParams(**keys) takes the section's keys (eta=0.1, zeta=1.0, q_star=1.5, "
      "alpha=0.01, method='gradient', ...); a key left out takes its default, as shown.")
      .def(py::init([](const py::kwargs& kw) {
             py::dict file;
             file[kPlannerSection] = kw;
             return io::parsePlannerConfigOver(io::PlannerConfig{}, yamlOfKwargs(py::kwargs(file)),
                                               "PlannerParams(keyword arguments)");
           }))
      .def_static("from_yaml", &io::loadPlannerConfig, py::arg("path"))
      .def("to_yaml", [](const io::PlannerConfig& c) { return io::toYaml(c); })
      .def_property_readonly("eta", [](const io::PlannerConfig& c) { return c.field.eta; })
      .def_property_readonly("zeta", [](const io::PlannerConfig& c) { return c.field.zeta; })
      .def_property_readonly("q_star", [](const io::PlannerConfig& c) { return c.field.q_star_m; })
      .def_property_readonly("d_goal_star",
                             [](const io::PlannerConfig& c) { return c.field.d_goal_star_m; })
      .def_property_readonly("alpha", [](const io::PlannerConfig& c) { return c.planner.alpha; })
      .def_property_readonly("epsilon",
                             [](const io::PlannerConfig& c) { return c.planner.epsilon; })
      .def_property_readonly("max_iterations",
                             [](const io::PlannerConfig& c) { return c.planner.max_iterations; })
      .def_property_readonly("goal_tolerance",
                             [](const io::PlannerConfig& c) { return c.planner.goal_tolerance_m; })
      .def_property_readonly("max_step",
                             [](const io::PlannerConfig& c) { return c.planner.max_step_m; })
      .def_property_readonly(
          "method", [](const io::PlannerConfig& c) { return std::string(methodName(c.planner.method)); })
      .def("__repr__", [](const io::PlannerConfig& c) { return "PlannerParams(\n" + io::toYaml(c) + ")"; });
}

void bindPlan(py::module_& m) {
  bindResult<PlanData>(
      m, "PlanResult",
      "What `quadtrack plan --json` prints, as attributes (status, iterations, path_length, "
      "min_clearance, final_position, steps, ...), plus `path` (N x 2 iterates [m], a view of the "
      "planner's buffer) and `crab_steps` (K x 4: r, beta, x, y after the step, as steps.csv).")
      .def_property_readonly(
          "path",
          [](const py::object& self) {
            const auto& r = self.cast<Result<PlanData>&>();
            const auto& p = r.value.plan.path_W;
            return view(p.empty() ? nullptr : p.front().data(), static_cast<py::ssize_t>(p.size()),
                        2, sizeof(Eigen::Vector2d), self);
          },
          "N x 2 float64: the iterates p_0 (start) ... p_n [m]; no copy")
      .def_property_readonly(
          "crab_steps",
          [](const Result<PlanData>& r) { return stepsArray(r.value.crabSteps()); },
          "K x 4: r [m], beta [rad], x, y [m] of the body after each step");

  m.def(
      "plan",
      [](const Scenario& s) {
        Result<PlanData> r;
        {
          py::gil_scoped_release release;
          r.value.plan = plan(fieldOf(s), s.planner, s.start_W);
        }
        r.value.step_r_m = s.step_r_m;
        r.json = [](const PlanData& d) { return io::planJson(d.plan, d.crabSteps().size()); };
        return r;
      },
      py::arg("scenario"),
      "Gradient descent on the scenario's potential field, eq. (8), and its crab steps "
      "(`quadtrack plan`).");

  m.def(
      "crab_steps",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& path, double r_m) {
        requirePositive("r", r_m);
        return stepsArray(discretizePath(pathOf(path), r_m));
      },
      py::arg("path"), py::arg("r"),
      "Cuts an N x 2 path into crab steps of length r (IV.A): K x 4 (r, beta, x, y after the "
      "step).");
}

const char* const kLegDoc =
    "A leg and its controller (the leg YAML: `leg` and `controller` sections). "
    "Leg(leg={'a': [...], 'joint_limits': [...], 'home': [...]}, controller={'K': [5, 5, 5], "
    "...}) takes the YAML's sections; a key left out takes its default (the paper's leg, "
    "Leg().to_yaml()).";

void bindLeg(py::module_& m) {
  using io::LegConfig;
  py::class_<LegConfig>(m, "Leg", kLegDoc)
      .def(py::init([](const py::kwargs& kw) {
        return io::parseLegConfigOver(io::LegConfig{}, yamlOfKwargs(kw), "Leg(keyword arguments)");
      }))
      .def_static("from_yaml", &io::loadLegConfig, py::arg("path"))
      .def_static("from_text", &io::parseLegConfig, py::arg("text"), py::arg("source") = "<text>")
      .def_static("paper", [] { return LegConfig{paper::leg(), paper::controller()}; },
                  "The paper's leg (Tables II/III) with K = 5 I.")
      .def("to_yaml", [](const LegConfig& c) { return io::toYaml(c); })
      .def_property_readonly("a", [](const LegConfig& c) { return c.leg.a_m; }, "link lengths [m]")
      .def_property_readonly("q_min", [](const LegConfig& c) { return c.leg.q_min_rad; })
      .def_property_readonly("q_max", [](const LegConfig& c) { return c.leg.q_max_rad; })
      .def_property_readonly("home", [](const LegConfig& c) { return c.leg.home_rad; })
      .def_property_readonly("theta_offset", [](const LegConfig& c) { return c.leg.theta_offset_rad; })
      .def_property_readonly("K", [](const LegConfig& c) { return c.controller.K; }, "gain [1/s]")
      .def_property_readonly("dt", [](const LegConfig& c) { return c.controller.dt_s; }, "[s]")
      .def_property_readonly(
          "integrator",
          [](const LegConfig& c) { return std::string(integratorName(c.controller.integrator)); })
      .def(
          "with_controller",
          [](LegConfig c, std::optional<Eigen::Matrix3d> K, std::optional<double> dt) {
            if (K) c.controller.K = *K;
            if (dt) c.controller.dt_s = *dt;
            withKeys(controllerKeywords(), [&] { validate(c.controller); });
            return c;
          },
          py::kw_only(), py::arg("K") = py::none(), py::arg("dt") = py::none(),
          "A copy with another gain K (3 x 3 SPD) and/or integration step dt [s].")
      .def(
          "foot_position",
          [](const LegConfig& c, const Eigen::Vector3d& q) { return footPosition(c.leg, q); },
          py::arg("q"), "Eq. (9): the foot p_HF (3,) [m] for joint readings q (3,) [rad].")
      .def(
          "jacobian",
          [](const LegConfig& c, const Eigen::Vector3d& q) { return footJacobian(c.leg, q); },
          py::arg("q"), "Eq. (10): J = dp_HF/dq (3, 3) [m/rad].")
      .def(
          "singular_values",
          [](const LegConfig& c, const Eigen::Vector3d& q) {
            return legKinematics(c.leg, q).singular_values;
          },
          py::arg("q"), "Singular values of J, descending [m/rad].")
      .def(
          "ik",
          [](const LegConfig& c, const Eigen::Vector3d& p, std::optional<Eigen::Vector3d> hint) {
            py::list out;
            for (const IkSolution& s : inverseKinematics(c.leg, p, hint ? &*hint : nullptr)) {
              py::dict d;
              d["q"] = s.q_rad;
              d["within_limits"] = s.within_limits;
              d["theta3_negative"] = s.theta3_negative;
              d["reach_flipped"] = s.reach_flipped;
              out.append(d);
            }
            return out;
          },
          py::arg("p"), py::arg("hint") = py::none(),
          "Every analytic IK branch for a foot position (within limits first, then nearest the "
          "hint or home): dicts {q, within_limits, theta3_negative, reach_flipped}.")
      .def(
          "reachable",
          [](const LegConfig& c, const Eigen::Vector3d& p) { return reachableWithinLimits(c.leg, p); },
          py::arg("p"), "True when an IK branch reaches p within the joint limits.")
      .def(
          "control",
          [](const LegConfig& c, const Eigen::Vector3d& q, const Eigen::Vector3d& p_d,
             const Eigen::Vector3d& pdot_d) {
            const LegKinematics k = legKinematics(c.leg, q);
            const ControlCommand u = controlLaw(c.controller, k.J_HF_q, k.sigmaMin(), p_d - k.p_HF, pdot_d);
            py::dict d;
            d["qdot"] = u.qdot_rad_s;
            d["lambda"] = u.lambda_m;
            d["speed_limited"] = u.speed_limited;
            return d;
          },
          py::arg("q"), py::arg("p_d"), py::arg("pdot_d") = Eigen::Vector3d::Zero().eval(),
          "Eq. (18): qdot = J^+(pdot_d + K e) at q, damped and speed-limited as implemented: "
          "{qdot, lambda, speed_limited}.")
      .def(
          "step",
          [](const LegConfig& c, const Eigen::Vector3d& q, const Eigen::Vector3d& p_d) {
            bool clamped = false;
            const Eigen::Vector3d next =
                integrateStep(c.leg, c.controller, q, 0.0, fixedTarget(p_d), &clamped);
            return py::make_tuple(next, clamped);
          },
          py::arg("q"), py::arg("p_d"),
          "One controller step (the integrator and dt of the controller, joints clamped) towards "
          "a fixed target: (q_next, clamped).")
      .def(
          "lyapunov",
          [](const LegConfig& c, const Eigen::Vector3d& e) { return lyapunov(c.controller.K, e); },
          py::arg("e"), "V = 1/2 e^T K e, eq. (14).")
      .def(
          "track",
          [](const LegConfig& c, double r, double beta) {
            requirePositive("r", r);
            requireFinite("beta", beta);
            Result<TrackData> out;
            {
              py::gil_scoped_release release;
              out.value.track = simulateCrabStep(c.leg, c.controller, r, beta);
              out.value.reachable = reachableWithinLimits(c.leg, out.value.track.p_desired_H);
            }
            out.json = [](const TrackData& d) {
              nlohmann::json j = io::trackJson(d.track);
              j["target_reachable"] = d.reachable;
              return j;
            };
            return out;
          },
          py::arg("r") = paper::kStepR_m, py::arg("beta") = paper::kStepBeta_rad,
          "One crab step from home with the controller (`quadtrack track`).")
      .def("__repr__", [](const LegConfig& c) { return "Leg(\n" + io::toYaml(c) + ")"; });

  bindResult<TrackData>(m, "TrackResult",
                        "What `quadtrack track --json` prints, as attributes, plus the samples "
                        "as arrays: t (N,), q, qdot, p_e, p_d, e (N, 3), V (N,).")
      .def_property_readonly("t",
                             [](const Result<TrackData>& r) {
                               std::vector<double> t;
                               for (const TrackSample& s : r.value.track.samples) t.push_back(s.t_s);
                               return py::array(py::cast(t));
                             })
      .def_property_readonly("V",
                             [](const Result<TrackData>& r) {
                               std::vector<double> v;
                               for (const TrackSample& s : r.value.track.samples) v.push_back(s.V);
                               return py::array(py::cast(v));
                             })
      .def_property_readonly("q", [](const Result<TrackData>& r) {
        return sampleColumn(r.value.track, [](const TrackSample& s) { return s.q_rad; });
      })
      .def_property_readonly("qdot", [](const Result<TrackData>& r) {
        return sampleColumn(r.value.track, [](const TrackSample& s) { return s.qdot_rad_s; });
      })
      .def_property_readonly("p_e", [](const Result<TrackData>& r) {
        return sampleColumn(r.value.track, [](const TrackSample& s) { return s.p_e_H; });
      })
      .def_property_readonly("p_d", [](const Result<TrackData>& r) {
        return sampleColumn(r.value.track, [](const TrackSample& s) { return s.p_d_H; });
      })
      .def_property_readonly("e", [](const Result<TrackData>& r) {
        return sampleColumn(r.value.track, [](const TrackSample& s) { return s.e_H; });
      });
}

void bindWalk(py::module_& m) {
  py::class_<RobotDescription>(
      m, "Robot",
      "A walking robot (the robot YAML with body, hips, leg, gait and controller). "
      "Robot(**sections) takes the YAML's sections as keywords, checked by the file's reader.")
      .def(py::init([](bool allow_unstable, const py::kwargs& kw) {
             return io::parseWalkingRobot(yamlOfKwargs(kw), "Robot(keyword arguments)", allow_unstable);
           }),
           py::kw_only(), py::arg("allow_unstable") = false)
      .def_static(
          "from_text",
          [](const std::string& text, const std::string& source, bool allow_unstable) {
            return io::parseWalkingRobot(text, source, allow_unstable);
          },
          py::arg("text"), py::arg("source") = "<text>", py::arg("allow_unstable") = false)
      .def("to_yaml", [](const RobotDescription& r) { return io::toYaml(r); },
           "The robot file (body, hips, servos, gait, controller) that from_yaml reads back to this robot.")
      .def_static(
          "from_yaml",
          [](const std::string& path, bool allow_unstable) {
            return io::loadWalkingRobot(path, allow_unstable);
          },
          py::arg("path"), py::arg("allow_unstable") = false)
      .def_static("default", &defaultRobot, "The built-in robot (examples/config/robot.yaml).")
      .def_property_readonly("leg_names", [](const RobotDescription& r) {
        std::vector<std::string> names;
        for (const auto& h : r.robot.legs) names.push_back(h.name);
        return names;
      });

  bindResult<app::WalkOutcome>(
      m, "WalkResult",
      "What `quadtrack walk --json` prints (summary.json's \"walk\" object), as attributes, plus "
      "arrays of the recorded samples: t (N,), body (N, 3) [m], feet (N, 4, 3) foot positions in "
      "the world [m], joints (N, 4, 3) [rad].")
      .def_property_readonly("t",
                             [](const Result<app::WalkOutcome>& r) {
                               std::vector<double> t;
                               for (const WalkSample& s : r.value.walk.samples) t.push_back(s.t_s);
                               return py::array(py::cast(t));
                             })
      .def_property_readonly("body",
                             [](const Result<app::WalkOutcome>& r) {
                               const auto& s = r.value.walk.samples;
                               py::array_t<double> a({static_cast<py::ssize_t>(s.size()), py::ssize_t{3}});
                               auto w = a.mutable_unchecked<2>();
                               for (std::size_t i = 0; i < s.size(); ++i)
                                 for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = s[i].p_WB(k);
                               return a;
                             })
      .def_property_readonly("feet",
                             [](const Result<app::WalkOutcome>& r) {
                               const auto& s = r.value.walk.samples;
                               py::array_t<double> a({static_cast<py::ssize_t>(s.size()),
                                                      static_cast<py::ssize_t>(kWalkLegs), py::ssize_t{3}});
                               auto w = a.mutable_unchecked<3>();
                               for (std::size_t i = 0; i < s.size(); ++i)
                                 for (int l = 0; l < kWalkLegs; ++l)
                                   for (int k = 0; k < 3; ++k)
                                     w(static_cast<py::ssize_t>(i), l, k) = s[i].legs[static_cast<std::size_t>(l)].p_W(k);
                               return a;
                             })
      .def_property_readonly("joints", [](const Result<app::WalkOutcome>& r) {
        const auto& s = r.value.walk.samples;
        py::array_t<double> a({static_cast<py::ssize_t>(s.size()), static_cast<py::ssize_t>(kWalkLegs),
                               py::ssize_t{3}});
        auto w = a.mutable_unchecked<3>();
        for (std::size_t i = 0; i < s.size(); ++i)
          for (int l = 0; l < kWalkLegs; ++l)
            for (int k = 0; k < 3; ++k)
              w(static_cast<py::ssize_t>(i), l, k) = s[i].legs[static_cast<std::size_t>(l)].q_rad(k);
        return a;
      });

  m.def(
      "walk",
      [](std::optional<Scenario> scenario, std::optional<RobotDescription> robot, bool feed_forward,
         bool allow_unstable) {
        auto in = std::make_shared<app::WalkInputs>();
        if (scenario) in->scenario = *scenario;
        if (robot) in->robot = *robot;
        in->options.feed_forward = feed_forward;
        in->options.allow_unstable = allow_unstable;
        Result<app::WalkOutcome> r;
        r.value = interruptible([&] { return app::computeWalk(*in); });
        r.json = [in](const app::WalkOutcome& o) {
          return app::walkSummary(*in, o, nullptr, nullptr)["walk"];
        };
        return r;
      },
      py::arg("scenario") = py::none(), py::arg("robot") = py::none(), py::kw_only(),
      py::arg("feed_forward") = true, py::arg("allow_unstable") = false,
      "The whole robot walks the planned path (`quadtrack walk`, without its files).");
}

}  // namespace

void bindCore(py::module_& m) {
  bindScenario(m);
  bindPlan(m);
  bindLeg(m);
  bindWalk(m);
}

}  // namespace quadtrack::python
