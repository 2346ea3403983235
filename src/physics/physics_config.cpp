#include "quadtrack/physics/physics_config.hpp"

#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::physics {
namespace {

PhysicsParams readPhysics(const io::YamlNode& root) {
  PhysicsParams p;
  const std::optional<io::YamlNode> section = root.optionalChild("physics");
  if (!section) return p;
  const io::YamlNode& s = *section;
  if (auto moved = s.optionalChild("max_torque"))
    moved->fail("no max_torque here: the servos' limit is the top-level servos.max_torque (one "
                "number for the walk and MuJoCo)",
                "physics.max_torque");
  s.requireMap({"link_masses", "link_radius", "foot_radius", "foot_mass", "friction", "kp", "kv",
                "armature", "timestep", "noslip_iterations"});
  if (auto n = s.optionalChild("link_masses")) {
    n->requireSequence(3);
    for (std::size_t k = 0; k < 3; ++k) p.link_mass_kg(static_cast<Eigen::Index>(k)) = n->at(k).asPositiveDouble();
  }
  auto positive = [&s](const char* key, double& value) {
    if (auto n = s.optionalChild(key)) value = n->asPositiveDouble();
  };
  positive("link_radius", p.link_radius_m);
  positive("foot_radius", p.foot_radius_m);
  positive("foot_mass", p.foot_mass_kg);
  positive("friction", p.friction);
  positive("kp", p.kp_N_m_rad);
  positive("kv", p.kv_N_m_s_rad);
  positive("armature", p.armature_kg_m2);
  positive("timestep", p.timestep_s);
  if (auto n = s.optionalChild("noslip_iterations")) {
    const long v = n->asInteger();
    if (v < 0 || v > kMaxNoslipIterations)
      n->fail("an integer in [0, " + std::to_string(kMaxNoslipIterations) + "]");
    p.noslip_iterations = static_cast<int>(v);
  }
  try {
    validate(p);
  } catch (const ParamError& e) {
    io::rethrowWithLine(root, e);
  }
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
