// The support margin with the feet in contact, and a walk replayed under MuJoCo.
#include <doctest/doctest.h>

#include <cmath>

#include "physics/physics_fixtures.hpp"
#include "quadtrack/physics/physics_walk.hpp"

using namespace quadtrack;
using namespace quadtrack::physics;

TEST_CASE("contact margin: distance to the nearest edge inside, negative outside and for segments") {
  const std::vector<Eigen::Vector2d> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}};
  CHECK(contactMargin(square, {0.5, 0.5}) == doctest::Approx(0.5));
  CHECK(contactMargin(square, {0.9, 0.5}) == doctest::Approx(0.1));
  CHECK(contactMargin(square, {1.5, 0.5}) == doctest::Approx(-0.5));
  CHECK(contactMargin(square, {2.0, 2.0}) == doctest::Approx(-std::sqrt(2.0)));
  const std::vector<Eigen::Vector2d> segment = {{0, 0}, {1, 0}};
  CHECK(contactMargin(segment, {0.5, 0.2}) == doctest::Approx(-0.2));
  CHECK(contactMargin(segment, {0.5, 0.0}) == doctest::Approx(0.0));
  CHECK(std::isinf(contactMargin({}, {0, 0})));
  const std::vector<Eigen::Vector2d> triangle = {{0, 0}, {2, 0}, {0, 2}};
  CHECK(contactMargin(triangle, {0.5, 0.5}) == doctest::Approx(0.5));
  CHECK(contactMargin(triangle, {1.5, 1.5}) == doctest::Approx(-std::sqrt(2.0) / 2));
}
