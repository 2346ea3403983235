// The robot file's `physics` section.
#include <doctest/doctest.h>

#include "quadtrack/io/input_error.hpp"
#include "quadtrack/physics/physics_config.hpp"

using namespace quadtrack;
using namespace quadtrack::physics;

TEST_CASE("the physics section is read, absent keys keep their defaults") {
  const PhysicsParams p = parsePhysicsParams(
      "hips: []\nphysics: {kp: 12.5, friction: 0.8, link_masses: [0.1, 0.2, 0.3]}\n", "r.yaml");
  CHECK(p.kp_N_m_rad == 12.5);
  CHECK(p.friction == 0.8);
  CHECK(p.link_mass_kg == Eigen::Vector3d(0.1, 0.2, 0.3));
  CHECK(p.kv_N_m_s_rad == PhysicsParams{}.kv_N_m_s_rad);
  CHECK(parsePhysicsParams("hips: []\n", "r.yaml").timestep_s == PhysicsParams{}.timestep_s);
}

TEST_CASE("actuator gains <= 0, unknown keys and too long steps are bad input naming file and key") {
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {kp: 0}\n", "r.yaml"),
                       doctest::Contains("physics.kp"), io::InputError);
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {kv: -2}\n", "r.yaml"),
                       doctest::Contains("physics.kv"), io::InputError);
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {kd: 2}\n", "r.yaml"), doctest::Contains("kd"),
                       io::InputError);
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {timestep: 0.5}\n", "r.yaml"),
                       doctest::Contains("physics.timestep"), io::InputError);
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {kp: 0}\n", "r.yaml"), doctest::Contains("r.yaml"),
                       io::InputError);
}

TEST_CASE("physics.max_torque is the servos' now: bad input naming the key, and noslip_iterations is an integer in [0, 100]") {
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {max_torque: 2.0}\n", "r.yaml"),
                       doctest::Contains("servos.max_torque"), io::InputError);
  CHECK(parsePhysicsParams("physics: {noslip_iterations: 0}\n", "r.yaml").noslip_iterations == 0);
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {noslip_iterations: 101}\n", "r.yaml"),
                       doctest::Contains("physics.noslip_iterations"), io::InputError);
  CHECK_THROWS_WITH_AS(parsePhysicsParams("physics: {link_radius: 0.01}\n", "r.yaml"),
                       doctest::Contains("physics.link_radius"), io::InputError);
}
