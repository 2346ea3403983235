#pragma once
// Three-joint DH leg, section III. Frame H: the hip (DH frame 0) of the leg,
// metres; joint angles in radians.
//
// Joint readings q are what the encoders report and what the controller
// commands; the DH angles of eq. (9) are theta = q + theta_offset (a calibrated
// zero offset, 0 for the paper's leg). Joint limits apply to readings.

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/fields.hpp"

namespace quadtrack {

struct LegParams {
  Eigen::Vector3d a_m = Eigen::Vector3d(0.02, 0.06, 0.10);  // link lengths a1..a3, Table II [m]
  Eigen::Vector3d q_min_rad = Eigen::Vector3d(-M_PI / 2, -M_PI / 2, -M_PI);  // [rad]
  Eigen::Vector3d q_max_rad = Eigen::Vector3d(M_PI / 2, M_PI / 2, M_PI);     // [rad]
  Eigen::Vector3d home_rad = Eigen::Vector3d(0.0, M_PI / 4, -3 * M_PI / 4);  // Table III [rad]
  Eigen::Vector3d theta_offset_rad = Eigen::Vector3d::Zero();  // theta = q + offset [rad]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = LegParams;
    a(field("a", &P::a_m).unit("m").interval(0.0, kMaxLength_m, true, false).noun("a length")
          .doc("link lengths a1, a2, a3 of eq. (9)"));
    a(fields::limits("joint_limits", &P::q_min_rad, &P::q_max_rad).unit("rad")
          .doc("[min, max] of each joint's reading, min < max"));
    a(field("home", &P::home_rad).unit("rad")
          .doc("joint readings where a step starts, within the limits"));
    a(field("theta_offset", &P::theta_offset_rad).unit("rad").optional()
          .doc("joint zero offsets: DH angle = reading + offset"));
  }
};

/// The YAML section of a leg (the leg file's, a robot file's shared or per-hip
/// `leg`): the prefix of LegParams' keys.
inline constexpr const char kLegSection[] = "leg";

/// Throws ParamError (keys "leg.a", "leg.joint_limits", "leg.home", ...) for
/// non-positive link lengths, non-finite values, limits with min >= max, or a
/// home outside the limits.
void validate(const LegParams& leg);

/// Eq. (9): foot position in the hip frame for DH angles theta, templated on the
/// scalar so Ceres' Jet and finite differences reuse it.
template <typename T>
Eigen::Matrix<T, 3, 1> footPositionDh(const Eigen::Matrix<T, 3, 1>& a,
                                      const Eigen::Matrix<T, 3, 1>& theta) {
  using std::cos;
  using std::sin;
  const T c1 = cos(theta(0)), s1 = sin(theta(0));
  const T theta23 = theta(1) + theta(2);
  const T reach = a(0) + a(2) * cos(theta23) + a(1) * cos(theta(1));
  return Eigen::Matrix<T, 3, 1>(c1 * reach, s1 * reach,
                                -a(2) * sin(theta23) - a(1) * sin(theta(1)));
}

/// Foot position p_HF [m] for joint readings q.
Eigen::Vector3d footPosition(const LegParams& leg, const Eigen::Vector3d& q_rad);

/// Analytic Jacobian J = dp_HF/dq of eq. (10) [m/rad].
Eigen::Matrix3d footJacobian(const LegParams& leg, const Eigen::Vector3d& q_rad);

/// Foot position, Jacobian and its singular values from one set of sines and
/// cosines (the controller's per-step work).
struct LegKinematics {
  Eigen::Vector3d p_HF = Eigen::Vector3d::Zero();     // [m]
  Eigen::Matrix3d J_HF_q = Eigen::Matrix3d::Zero();   // [m/rad]
  /// Singular values of J, descending [m/rad]. Closed form: the first column is
  /// orthogonal to the other two, so they are |reach| (the horizontal distance
  /// from the first axis) and the two singular values of the 2x2 planar
  /// Jacobian of joints 2-3.
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();

  double sigmaMin() const { return singular_values(2); }
};

LegKinematics legKinematics(const LegParams& leg, const Eigen::Vector3d& q_rad);

/// True when every reading is within [q_min, q_max].
bool withinLimits(const LegParams& leg, const Eigen::Vector3d& q_rad);

/// One inverse-kinematics branch.
struct IkSolution {
  Eigen::Vector3d q_rad = Eigen::Vector3d::Zero();  // joint readings
  bool within_limits = false;
  bool theta3_negative = false;  // sin(theta3) < 0: the knee bent as at the paper's home
  bool reach_flipped = false;  // theta1 turned by pi, the foot behind the first axis
};

/// All analytic IK branches for a foot position in the hip frame: theta1 from
/// atan2(y, x) or its flip by pi, theta3 = +-acos(...), theta2 from the planar
/// two-link solution; up to four. Each angle is taken modulo 2 pi as the
/// representative inside the joint limits closest to the hint (when one lies
/// inside). On the first
/// axis (x = y = 0) theta1 is free and taken from `q1_hint_rad`. Unreachable
/// targets (outside the annulus |a2 - a3| .. a2 + a3 in the leg plane) give an
/// empty vector. Solutions are ordered: within limits first, then closest to
/// `q_hint` (when given, else to home).
std::vector<IkSolution> inverseKinematics(const LegParams& leg, const Eigen::Vector3d& p_HF,
                                          const Eigen::Vector3d* q_hint = nullptr);

/// True when some IK branch reaches p_HF with every joint within its limits.
bool reachableWithinLimits(const LegParams& leg, const Eigen::Vector3d& p_HF);

/// Denavit-Hartenberg row (standard convention: Rz(theta) Tz(d) Tx(a) Rx(alpha)).
struct DhRow {
  double d_m = 0.0;
  double a_m = 0.0;
  double alpha_rad = 0.0;
};

/// The DH table that eq. (9) is the product of: (a1, alpha = -pi/2), (a2, 0), (a3, 0).
std::vector<DhRow> dhTable(const LegParams& leg);

/// Generic DH chain product: the pose of the last frame in frame 0 (4x4).
Eigen::Matrix4d dhChainTransform(const std::vector<DhRow>& rows, const Eigen::VectorXd& theta_rad);

}  // namespace quadtrack
