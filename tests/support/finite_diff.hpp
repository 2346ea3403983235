#pragma once
// The one finite-difference helper of the tests (STYLE.md §6): central
// differences with step ~ sqrt(eps) scaled to the argument.

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace quadtrack::test {

/// Step of the central difference for an argument of magnitude |x|.
inline double fdStep(double x) {
  return std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(x));
}

/// Jacobian d f / d x (f: R^N -> R^M) by central differences.
template <int M, int N, typename F>
Eigen::Matrix<double, M, N> centralJacobian(const F& f, const Eigen::Matrix<double, N, 1>& x) {
  Eigen::Matrix<double, M, N> J;
  for (int j = 0; j < N; ++j) {
    const double h = fdStep(x(j));
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Gradient of a scalar function by central differences.
template <int N, typename F>
Eigen::Matrix<double, N, 1> centralGradient(const F& f, const Eigen::Matrix<double, N, 1>& x) {
  const auto wrapped = [&f](const Eigen::Matrix<double, N, 1>& v) {
    return Eigen::Matrix<double, 1, 1>(f(v));
  };
  return centralJacobian<1, N>(wrapped, x).transpose();
}

}  // namespace quadtrack::test
