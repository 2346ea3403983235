#pragma once
// The leg-calibration residual as a Ceres functor (STYLE.md §5). Ceres itself
// stays out of this header: Create() returns a ceres::CostFunction built in
// leg_calibration.cpp.

#include <Eigen/Core>

#include "quadtrack/leg/leg.hpp"

namespace ceres {
class CostFunction;
}

namespace quadtrack::tune {

/// The fitted leg parameters, one block: [a1, a2, a3, delta1, delta2, delta3]
/// (link lengths of eq. (9) [m], joint zero offsets [rad]; DH angle = reading + delta).
constexpr int kLegParameterCount = 6;

/// r = p_measured - FK(a, q + delta) [m] for one measurement: eq. (9) through
/// the core's footPositionDh<T>, so calibration and controller share one FK.
struct FootResidual {
  FootResidual(const Eigen::Vector3d& q_rad, const Eigen::Vector3d& p_HF_m)
      : q_rad_(q_rad), p_HF_m_(p_HF_m) {}

  template <typename T>
  bool operator()(const T* leg, T* residual) const {
    const Eigen::Matrix<T, 3, 1> a(leg[0], leg[1], leg[2]);
    const Eigen::Matrix<T, 3, 1> theta(T(q_rad_(0)) + leg[3], T(q_rad_(1)) + leg[4],
                                       T(q_rad_(2)) + leg[5]);
    const Eigen::Matrix<T, 3, 1> p = footPositionDh<T>(a, theta);
    for (int i = 0; i < 3; ++i) residual[i] = T(p_HF_m_(i)) - p(i);
    return true;
  }

  /// Automatic (dual-number) derivatives: 3 residuals, one block of 6.
  static ceres::CostFunction* Create(const Eigen::Vector3d& q_rad, const Eigen::Vector3d& p_HF_m);
  /// Central numeric differences of the same functor (the benchmark's peer).
  static ceres::CostFunction* CreateNumeric(const Eigen::Vector3d& q_rad,
                                            const Eigen::Vector3d& p_HF_m);

 private:
  Eigen::Vector3d q_rad_;   // joint readings
  Eigen::Vector3d p_HF_m_;  // measured foot position in the hip frame
};

}  // namespace quadtrack::tune
