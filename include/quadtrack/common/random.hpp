#pragma once
// Random vectors drawn in one order on every compiler.
//
// `Eigen::Vector3d(d(rng), d(rng), d(rng))` leaves the order of the three
// draws to the compiler (C++ does not sequence a call's arguments): gcc
// evaluates them right to left, clang left to right, so one seed gave other
// samples, other test scenes and other falsifier reports under each. Drawing
// through this function fixes the order to gcc's, the one every figure in the
// docs and the tests was computed with: the last coordinate first.
#include <Eigen/Core>

namespace quadtrack {

template <int N, class Distribution, class Generator>
Eigen::Matrix<double, N, 1> drawVector(Distribution& distribution, Generator& generator) {
  Eigen::Matrix<double, N, 1> v;
  for (int i = N - 1; i >= 0; --i) v(i) = distribution(generator);
  return v;
}

}  // namespace quadtrack
