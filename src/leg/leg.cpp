#include "quadtrack/leg/leg.hpp"

#include <algorithm>
#include <limits>
#include <string>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

namespace {

std::string indexed(const std::string& key, int i) { return std::string(key) + "[" + std::to_string(i) + "]"; }

constexpr double kTwoPi = 2.0 * M_PI;

// The representative of `angle` modulo 2 pi inside [lo, hi] closest to `hint`;
// when none lies inside, the one closest to the interval.
double intoLimits(double angle, double lo, double hi, double hint) {
  const double base = std::remainder(angle - hint, kTwoPi) + hint;  // nearest the hint
  double best = base;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int k = -3; k <= 3; ++k) {
    const double candidate = base + k * kTwoPi;
    const double outside = std::max({0.0, lo - candidate, candidate - hi});
    const double cost = outside * 1e6 + std::abs(candidate - hint);
    if (cost < best_cost) {
      best_cost = cost;
      best = candidate;
    }
  }
  // A solution on a limit must not fall outside it by round-off.
  constexpr double kLimitSlack_rad = 1e-12;
  if (best < lo && best > lo - kLimitSlack_rad) best = lo;
  if (best > hi && best < hi + kLimitSlack_rad) best = hi;
  return best;
}

}  // namespace

void validate(const LegParams& leg) {
  fields::validate(leg, kLegSection);
  for (int i = 0; i < 3; ++i) {
    if (leg.home_rad(i) < leg.q_min_rad(i) || leg.home_rad(i) > leg.q_max_rad(i)) {
      const std::string home = fields::join(kLegSection, fields::keyOf(&LegParams::home_rad));
      const std::string limits = fields::join(kLegSection, fields::keyOf(&LegParams::q_min_rad));
      throw ParamError(indexed(home, i),
                       "a joint angle within " + indexed(limits, i) + " = [" +
                           formatNumber(leg.q_min_rad(i)) + ", " +
                           formatNumber(leg.q_max_rad(i)) + "]",
                       formatNumber(leg.home_rad(i)));
    }
  }
}

Eigen::Vector3d footPosition(const LegParams& leg, const Eigen::Vector3d& q_rad) {
  return footPositionDh<double>(leg.a_m, q_rad + leg.theta_offset_rad);
}

LegKinematics legKinematics(const LegParams& leg, const Eigen::Vector3d& q_rad) {
  const Eigen::Vector3d theta = q_rad + leg.theta_offset_rad;
  const double a1 = leg.a_m(0), a2 = leg.a_m(1), a3 = leg.a_m(2);
  const double c1 = std::cos(theta(0)), s1 = std::sin(theta(0));
  const double c2 = std::cos(theta(1)), s2 = std::sin(theta(1));
  const double c3 = std::cos(theta(2)), s3 = std::sin(theta(2));
  const double c23 = c2 * c3 - s2 * s3;
  const double s23 = s2 * c3 + c2 * s3;

  // Planar (joints 2, 3) position and Jacobian: u = horizontal reach beyond a1, w = z.
  const double u = a2 * c2 + a3 * c23;
  const double w = -(a2 * s2 + a3 * s23);
  const double reach = a1 + u;
  const double du_d2 = -(a2 * s2 + a3 * s23), du_d3 = -a3 * s23;
  const double dw_d2 = -(a2 * c2 + a3 * c23), dw_d3 = -a3 * c23;

  LegKinematics k;
  k.p_HF << c1 * reach, s1 * reach, w;
  // Eq. (10).
  k.J_HF_q << -s1 * reach, c1 * du_d2, c1 * du_d3,
               c1 * reach, s1 * du_d2, s1 * du_d3,
               0.0,        dw_d2,      dw_d3;

  // Singular values of the 2x2 planar block [[du_d2, du_d3], [dw_d2, dw_d3]]:
  // s_max,min = (sqrt(F + 2|det|) +- sqrt(F - 2|det|)) / 2 with F the squared
  // Frobenius norm.
  const double frob2 = du_d2 * du_d2 + du_d3 * du_d3 + dw_d2 * dw_d2 + dw_d3 * dw_d3;
  const double det = std::abs(du_d2 * dw_d3 - du_d3 * dw_d2);
  const double sum = std::sqrt(frob2 + 2.0 * det);
  const double diff = std::sqrt(std::max(0.0, frob2 - 2.0 * det));
  const double p_max = 0.5 * (sum + diff), p_min = 0.5 * (sum - diff);
  const double r = std::abs(reach);
  // Sort three values descending.
  if (r >= p_max) {
    k.singular_values << r, p_max, p_min;
  } else if (r >= p_min) {
    k.singular_values << p_max, r, p_min;
  } else {
    k.singular_values << p_max, p_min, r;
  }
  return k;
}

Eigen::Matrix3d footJacobian(const LegParams& leg, const Eigen::Vector3d& q_rad) {
  return legKinematics(leg, q_rad).J_HF_q;
}

bool withinLimits(const LegParams& leg, const Eigen::Vector3d& q_rad) {
  return (q_rad.array() >= leg.q_min_rad.array()).all() &&
         (q_rad.array() <= leg.q_max_rad.array()).all();
}

bool reachableWithinLimits(const LegParams& leg, const Eigen::Vector3d& p_HF) {
  const std::vector<IkSolution> solutions = inverseKinematics(leg, p_HF);
  return !solutions.empty() && solutions.front().within_limits;  // within limits come first
}

std::vector<IkSolution> inverseKinematics(const LegParams& leg, const Eigen::Vector3d& p_HF,
                                          const Eigen::Vector3d* q_hint) {
  std::vector<IkSolution> solutions;
  if (!p_HF.allFinite()) return solutions;
  const Eigen::Vector3d hint = q_hint != nullptr ? *q_hint : leg.home_rad;
  const double a1 = leg.a_m(0), a2 = leg.a_m(1), a3 = leg.a_m(2);
  const double horizontal = std::hypot(p_HF.x(), p_HF.y());
  // On the first axis theta1 is free: keep the hint's (true) angle.
  const bool on_axis = horizontal < 1e-12;
  const double theta1_base =
      on_axis ? hint(0) + leg.theta_offset_rad(0) : std::atan2(p_HF.y(), p_HF.x());

  for (int flip = 0; flip < 2; ++flip) {
    const double theta1 = theta1_base + (flip ? M_PI : 0.0);
    const double u = (flip ? -horizontal : horizontal) - a1;  // planar reach beyond a1
    const double w = p_HF.z();
    const double c3 = (u * u + w * w - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
    if (c3 > 1.0 + 1e-12 || c3 < -1.0 - 1e-12) continue;
    const double c3c = std::clamp(c3, -1.0, 1.0);
    const double s3_abs = std::sqrt(std::max(0.0, 1.0 - c3c * c3c));
    for (int sign = 0; sign < 2; ++sign) {
      if (sign == 1 && s3_abs == 0.0) continue;  // the two branches coincide
      const double s3 = sign == 0 ? -s3_abs : s3_abs;
      const double theta3 = std::atan2(s3, c3c);
      // u = a2 c2 + a3 c23, -w = a2 s2 + a3 s23.
      const double theta2 = std::atan2(-w, u) - std::atan2(a3 * s3, a2 + a3 * c3c);
      IkSolution sol;
      const Eigen::Vector3d theta(theta1, theta2, theta3);
      for (int i = 0; i < 3; ++i) {
        sol.q_rad(i) = intoLimits(theta(i) - leg.theta_offset_rad(i), leg.q_min_rad(i),
                                  leg.q_max_rad(i), hint(i));
      }
      sol.within_limits = withinLimits(leg, sol.q_rad);
      sol.theta3_negative = s3 < 0.0;
      sol.reach_flipped = flip == 1;
      solutions.push_back(sol);
    }
  }
  std::stable_sort(solutions.begin(), solutions.end(),
                   [&hint](const IkSolution& lhs, const IkSolution& rhs) {
                     if (lhs.within_limits != rhs.within_limits) return lhs.within_limits;
                     return (lhs.q_rad - hint).squaredNorm() < (rhs.q_rad - hint).squaredNorm();
                   });
  return solutions;
}

std::vector<DhRow> dhTable(const LegParams& leg) {
  return {DhRow{0.0, leg.a_m(0), -M_PI / 2}, DhRow{0.0, leg.a_m(1), 0.0},
          DhRow{0.0, leg.a_m(2), 0.0}};
}

Eigen::Matrix4d dhChainTransform(const std::vector<DhRow>& rows, const Eigen::VectorXd& theta_rad) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double ct = std::cos(theta_rad(static_cast<Eigen::Index>(i)));
    const double st = std::sin(theta_rad(static_cast<Eigen::Index>(i)));
    const double ca = std::cos(rows[i].alpha_rad), sa = std::sin(rows[i].alpha_rad);
    Eigen::Matrix4d A;
    A << ct, -st * ca, st * sa, rows[i].a_m * ct,
         st, ct * ca, -ct * sa, rows[i].a_m * st,
         0.0, sa, ca, rows[i].d_m,
         0.0, 0.0, 0.0, 1.0;
    T = T * A;
  }
  return T;
}

}  // namespace quadtrack
