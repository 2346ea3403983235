#include "quadtrack/physics/physics_config.hpp"

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::physics {
namespace {

PhysicsParams readPhysics(const io::YamlNode& root) {
  PhysicsParams p;
  const std::optional<io::YamlNode> section = root.optionalChild(io::kPhysicsSection);
  if (!section) return p;
  const char* torque = fields::keyOf(&ServoParams::max_torque_N_m);
  const std::string servos = fields::join(fields::keyOf(&RobotParams::servos), torque);
  if (auto moved = section->optionalChild(torque))
    moved->fail("no " + std::string(torque) + " here: the servos' limit is the top-level " +
                    servos + " (one number for the walk and MuJoCo)",
                fields::join(io::kPhysicsSection, torque));
  io::readFields(*section, &p);
  io::withLines(root, [&] { validate(p); });
  return p;
}

}  // namespace

PhysicsParams loadPhysicsParams(const std::string& robot_path) {
  return readPhysics(io::YamlNode::loadFile(robot_path));
}

PhysicsParams parsePhysicsParams(const std::string& yaml_text, const std::string& source) {
  return readPhysics(io::YamlNode::parse(yaml_text, source));
}

}  // namespace quadtrack::physics
