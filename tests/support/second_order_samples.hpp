#pragma once
// Sampled points for the tests of the second-order forms of the damped law
// (the search's iv::Quad, the checker's SecondAff; docs/verification.md): boxes
// of x, y, z and the exact values (long double) of ten expressions of them at
// points of each box, for each test to compare with its own forms.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace quadtrack::testing {

struct SecondOrderBox {
  double x_lo, x_hi, y_lo, y_hi, z_lo, z_hi;
};

/// The ten expressions, in this order: x y, x / y, sin(x y) z, cos(x - y),
/// sinc x, x^2 - 2 y, sqrt y, max(0, x - y / 10), x / 3 + y, (x + z)(y - z).
inline std::array<long double, 10> secondOrderExact(long double X, long double Y, long double Z) {
  return {X * Y,         X / Y,        std::sin(X * Y) * Z,          std::cos(X - Y), X == 0 ? 1.0L : std::sin(X) / X,
          X * X - 2 * Y, std::sqrt(Y), std::max(0.0L, X - 0.1L * Y), X / 3 + Y,       (X + Z) * (Y - Z)};
}

/// 200 boxes (x in [-3, 3] up to 0.5 wide, or 1e-6 every other box; y in
/// [0.5, 2.5] up to 0.3; z in [0, 1] up to 0.1) and 10 points in each:
/// prepare(box) returns compare, called as compare(X, Y, Z, exact) at each
/// point. Returns the number of points.
template <class Prepare>
int sampleSecondOrderBoxes(std::uint64_t seed, const Prepare& prepare) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int points = 0;
  for (int b = 0; b < 200; ++b) {
    SecondOrderBox box{};
    box.x_lo = 6.0 * unit(rng) - 3.0;
    box.y_lo = 0.5 + 2.0 * unit(rng);
    box.z_lo = unit(rng);
    box.x_hi = box.x_lo + (b % 2 == 0 ? 0.5 : 1e-6) * unit(rng);
    box.y_hi = box.y_lo + 0.3 * unit(rng);
    box.z_hi = box.z_lo + 0.1 * unit(rng);
    const auto compare = prepare(box);
    for (int p = 0; p < 10; ++p) {
      const long double X = box.x_lo + (box.x_hi - box.x_lo) * unit(rng);
      const long double Y = box.y_lo + (box.y_hi - box.y_lo) * unit(rng);
      const long double Z = box.z_lo + (box.z_hi - box.z_lo) * unit(rng);
      compare(X, Y, Z, secondOrderExact(X, Y, Z));
      ++points;
    }
  }
  return points;
}

}  // namespace quadtrack::testing
