// quadtrack export mjcf, and walk --physics / --closed-loop (the physics
// component, src/physics/, and the closed loop, src/loop/).

#include <ostream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/physics/physics_config.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/walk_physics.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "src/cli/cli.hpp"

namespace quadtrack::cli {

namespace {

using nlohmann::json;

// The robot file's robot and physics section, or the default robot.
struct PhysicsInputs {
  RobotParams robot;
  physics::PhysicsParams physics;
  std::string source;
};

PhysicsInputs loadPhysicsInputs(const std::string& path) {
  PhysicsInputs in;
  if (path.empty()) {
    in.robot = defaultRobot().robot;
    in.source = "built-in: default robot (Tables II/III leg, X layout)";
    return in;
  }
  in.robot = io::loadRobotConfig(path);
  try {
    validateStance(in.robot);
  } catch (const ParamError& e) {
    throw io::InputError(path, e.key(), e.expected(), e.found());
  }
  in.physics = physics::loadPhysicsParams(path);
  in.source = path;
  return in;
}

}  // namespace

void registerPhysicsCommands(Registry& registry) {
  CLI::App* group = commandGroup(registry.app, "export", "Write a description in another tool's format");
  CLI::App* mjcf = group->add_subcommand(
      "mjcf", "The robot as a MuJoCo model (MJCF XML) on a floor plane, for MuJoCo's own viewer");
  struct Opts {
    std::string robot, out = "robot.xml";
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  mjcf->add_option("--robot", o->robot, "Robot YAML with an optional physics section (default: the default robot)");
  mjcf->add_option("--out", o->out, "MJCF file to write")->capture_default_str();
  mjcf->add_flag("--json", o->json, "Print the model's summary as JSON");
  mjcf->callback([&registry, o] {
    registry.select([o](Streams& s) {
      const PhysicsInputs in = loadPhysicsInputs(o->robot);
      const physics::PhysicsRobot robot = physics::physicsRobot(in.robot, in.physics);
      // Loaded by MuJoCo before it is written: a file that MuJoCo refuses is never left behind.
      const physics::Simulation sim(robot);
      io::writeFileAtomic(o->out, sim.mjcf());
      const double mass = physics::totalMass(robot);
      if (o->json) {
        s.out << json{{"file", o->out},
                      {"robot", in.source},
                      {"legs", robot.legs.size()},
                      {"hinge_joints", 3 * robot.legs.size()},
                      {"actuators", sim.actuatorCount()},
                      {"total_mass", mass},
                      {"standing_height", robot.body.standing_height_m},
                      {"timestep", robot.physics.timestep_s}}
                     .dump(2)
              << "\n";
      } else {
        s.out << "quadtrack export mjcf: " << o->out << " (robot " << in.source << "): "
              << robot.legs.size() << " legs, " << 3 * robot.legs.size() << " limited hinge joints, "
              << sim.actuatorCount() << " servos (position kp " << formatNumber(robot.physics.kp_N_m_rad)
              << " N m/rad, velocity kv " << formatNumber(robot.physics.kv_N_m_s_rad)
              << " N m s/rad), total mass " << formatNumber(mass) << " kg\n";
      }
      return kExitOk;
    });
  });
}

}  // namespace quadtrack::cli
