// quadtrack.physics: the walk under MuJoCo, as `quadtrack walk --physics mujoco`
// runs it (docs/python.md): the kinematic walk, then its joint commands replayed
// on the rigid-body robot (docs/commands/physics.md).

#include <memory>
#include <optional>
#include <stdexcept>

#include "python/src/common.hpp"
#include "quadtrack/app/walk_job.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/physics/summary.hpp"

namespace quadtrack::python {

namespace {

// The kinematic walk and the same walk under MuJoCo.
struct PhysicsWalk {
  app::WalkOutcome outcome;
  physics::PhysicsWalkSummary physics;
};

}  // namespace

void bindPhysics(py::module_& m) {
  py::class_<physics::PhysicsParams>(
      m, "Params",
      "The robot file's physics section (link masses, foot radius, friction, servo gains, "
      "time step; docs/commands/physics.md); Params(**keys) takes the section's keys (kp=, kv=, "
      "friction=, timestep=, ...), those left out their defaults.")
      .def(py::init([](const py::kwargs& kw) {
        py::dict file;
        file[io::kPhysicsSection] = kw;
        return physics::parsePhysicsParams(yamlOfKwargs(py::kwargs(file)), "Params(keyword arguments)");
      }))
      .def_static("from_yaml", &physics::loadPhysicsParams, py::arg("path"),
                  "The physics section of a robot YAML (its defaults where the file has none).")
      .def_readonly("friction", &physics::PhysicsParams::friction)
      .def_readonly("kp", &physics::PhysicsParams::kp_N_m_rad, "servo position gain [N m/rad]")
      .def_readonly("kv", &physics::PhysicsParams::kv_N_m_s_rad, "servo velocity gain [N m s/rad]")
      .def_readonly("timestep", &physics::PhysicsParams::timestep_s, "MuJoCo step [s]");

  bindResult<PhysicsWalk>(
      m, "WalkResult",
      "What `quadtrack walk --physics mujoco --json` prints (summary.json's \"walk\" object, "
      "with its \"physics\" object), as attributes.");

  m.def(
      "walk",
      [](std::optional<Scenario> scenario, std::optional<RobotDescription> robot,
         std::optional<physics::PhysicsParams> params, bool feed_forward, bool allow_unstable) {
        auto in = std::make_shared<app::WalkInputs>();
        if (scenario) in->scenario = *scenario;
        if (robot) in->robot = *robot;
        in->options.feed_forward = feed_forward;
        in->options.allow_unstable = allow_unstable;
        const physics::PhysicsParams physics = params ? *params : physics::PhysicsParams{};
        Result<PhysicsWalk> r;
        r.value = interruptible([&] {
          PhysicsWalk w;
          w.outcome = app::computeWalk(*in);
          // A walk its legs or servos cannot follow is bad input, as for the CLI (exit 2).
          if (w.outcome.walk.beyond_reach)
            throw std::invalid_argument(app::beyondReachReport(*in, *w.outcome.walk.beyond_reach));
          if (w.outcome.walk.beyond_servos)
            throw std::invalid_argument(app::beyondServosReport(*in, *w.outcome.walk.beyond_servos));
          w.physics = physics::walkUnderPhysics(in->robot, w.outcome.walk.schedule, physics, in->options,
                                                in->scenario.goal_W);
          return w;
        });
        r.json = [in](const PhysicsWalk& w) {
          nlohmann::json j = app::walkSummary(*in, w.outcome, nullptr, nullptr)["walk"];
          j["physics"] = w.physics.toJson();
          return j;
        };
        return r;
      },
      py::arg("scenario") = py::none(), py::arg("robot") = py::none(), py::arg("params") = py::none(),
      py::kw_only(), py::arg("feed_forward") = true, py::arg("allow_unstable") = false,
      "The whole robot walks the planned path under MuJoCo (`quadtrack walk --physics mujoco`, "
      "without its files); params: the robot file's physics section (Params.from_yaml).");
}

}  // namespace quadtrack::python
