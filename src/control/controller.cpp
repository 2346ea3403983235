#include "quadtrack/control/controller.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack {

namespace {
// A step of 1e6 samples already holds 160 MB of trajectory (and its CSV half a
// gigabyte); more is a typo in dt, not a simulation anyone wants.
constexpr double kMaxSamples = 1e6;
}  // namespace

const char* integratorName(Integrator integrator) { return fields::nameOf(integrator); }

std::string spdDefect(const Eigen::Matrix3d& K) {
  if (!K.allFinite()) return "a matrix with NaN or inf entries";
  const double scale = std::max(1.0, K.cwiseAbs().maxCoeff());
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (std::abs(K(i, j) - K(j, i)) > 1e-9 * scale) {
        return "a non-symmetric matrix (K[" + std::to_string(i) + "][" + std::to_string(j) +
               "] = " + formatNumber(K(i, j)) + ", K[" + std::to_string(j) + "][" +
               std::to_string(i) + "] = " + formatNumber(K(j, i)) + ")";
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(K, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 0.0))
    return "a matrix with smallest eigenvalue " + formatNumber(eig.eigenvalues()(0));
  return "";
}

void validate(const ControllerParams& params) {
  using P = ControllerParams;
  const auto key = [](const char* name) { return fields::join(kControllerSection, name); };
  const std::string defect = spdDefect(params.K);
  if (!defect.empty())
    throw ParamError(key(fields::keyOf(&P::K)),
                     "a symmetric positive definite gain (3 positive numbers or a 3x3 matrix)",
                     defect);
  fields::validate(params, kControllerSection);
  if (params.duration_s < params.dt_s) {
    throw ParamError(key(fields::keyOf(&P::duration_s)),
                     "a duration >= " + key(fields::keyOf(&P::dt_s)) + " = " +
                         formatNumber(params.dt_s),
                     formatNumber(params.duration_s));
  }
  if (params.duration_s / params.dt_s > kMaxSamples) {
    throw ParamError(key(fields::keyOf(&P::dt_s)), "at most 1e6 samples per step (duration / dt)",
                     formatNumber(params.duration_s / params.dt_s) + " samples");
  }
}

ControlCommand controlLaw(const ControllerParams& params, const Eigen::Matrix3d& J_HF_q,
                          double sigma_min, const Eigen::Vector3d& e_H,
                          const Eigen::Vector3d& pdot_d_H) {
  const Eigen::Vector3d v = pdot_d_H + params.K * e_H;  // eq. (16)'s bracket
  ControlCommand cmd;
  const double threshold = params.damping.sigma_threshold_m;
  if (sigma_min >= threshold) {
    // Well conditioned: eq. (16) exactly; the cofactor inverse is cheapest for 3x3.
    cmd.qdot_rad_s = J_HF_q.inverse() * v;
  } else {
    const double ratio = sigma_min / threshold;
    const double lambda2 =
        (1.0 - ratio * ratio) * params.damping.lambda_max_m * params.damping.lambda_max_m;
    cmd.lambda_m = std::sqrt(lambda2);
    const Eigen::Matrix3d A = J_HF_q * J_HF_q.transpose() + lambda2 * Eigen::Matrix3d::Identity();
    const Eigen::LLT<Eigen::Matrix3d> llt(A);
    cmd.qdot_rad_s = J_HF_q.transpose() * llt.solve(v);
    if (llt.info() != Eigen::Success || !cmd.qdot_rad_s.allFinite()) {
      // lambda too small for a numerically singular J J^T (a tiny lambda_max at
      // a stretched or folded leg): the same damped inverse through the SVD,
      // sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T, which is finite
      // (and zero along a direction with sigma_i = 0).
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(J_HF_q, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const Eigen::Vector3d sigma = svd.singularValues();
      Eigen::Vector3d gain;
      for (int i = 0; i < 3; ++i) {
        const double den = sigma(i) * sigma(i) + lambda2;
        gain(i) = den > 0.0 ? sigma(i) / den : 0.0;
      }
      cmd.qdot_rad_s = svd.matrixV() * gain.asDiagonal() * svd.matrixU().transpose() * v;
    }
  }
  const double peak = cmd.qdot_rad_s.cwiseAbs().maxCoeff();
  if (peak > params.max_joint_speed_rad_s) {
    cmd.qdot_rad_s *= params.max_joint_speed_rad_s / peak;
    cmd.speed_limited = true;
  }
  return cmd;
}

FootTrajectory fixedTarget(const Eigen::Vector3d& p_d_H) {
  return [p_d_H](double) { return FootTarget{p_d_H, Eigen::Vector3d::Zero()}; };
}


double lyapunov(const Eigen::Matrix3d& K, const Eigen::Vector3d& e) {
  return 0.5 * e.dot(K * e);
}

namespace {

struct Evaluation {
  LegKinematics kin;
  FootTarget target;
  Eigen::Vector3d e;
  ControlCommand cmd;
};

Evaluation evaluate(const LegParams& leg, const ControllerParams& params,
                    const FootTrajectory& trajectory, const Eigen::Vector3d& q, double t) {
  Evaluation ev;
  ev.kin = legKinematics(leg, q);
  ev.target = trajectory(t);
  ev.e = ev.target.p_d_H - ev.kin.p_HF;  // eq. (12)
  ev.cmd = controlLaw(params, ev.kin.J_HF_q, ev.kin.sigmaMin(), ev.e, ev.target.pdot_d_H);
  return ev;
}

bool clampToLimits(const LegParams& leg, Eigen::Vector3d* q) {
  const Eigen::Vector3d clamped = q->cwiseMax(leg.q_min_rad).cwiseMin(leg.q_max_rad);
  const bool hit = clamped != *q;
  *q = clamped;
  return hit;
}

// One integrator step of length dt (params.dt_s except for a shorter last step).
Eigen::Vector3d advance(const LegParams& leg, const ControllerParams& params,
                        const FootTrajectory& target, const Eigen::Vector3d& q, double t,
                        const Eigen::Vector3d& qdot_at_q, double dt) {
  if (params.integrator == Integrator::kEuler) return q + dt * qdot_at_q;
  const Eigen::Vector3d& k1 = qdot_at_q;
  const Eigen::Vector3d k2 =
      evaluate(leg, params, target, q + 0.5 * dt * k1, t + 0.5 * dt).cmd.qdot_rad_s;
  const Eigen::Vector3d k3 =
      evaluate(leg, params, target, q + 0.5 * dt * k2, t + 0.5 * dt).cmd.qdot_rad_s;
  const Eigen::Vector3d k4 = evaluate(leg, params, target, q + dt * k3, t + dt).cmd.qdot_rad_s;
  return q + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace

Eigen::Vector3d integrateStep(const LegParams& leg, const ControllerParams& params,
                              const Eigen::Vector3d& q_rad, double t_s,
                              const FootTrajectory& target, bool* clamped) {
  const Eigen::Vector3d qdot = evaluate(leg, params, target, q_rad, t_s).cmd.qdot_rad_s;
  Eigen::Vector3d next = advance(leg, params, target, q_rad, t_s, qdot, params.dt_s);
  const bool hit = clampToLimits(leg, &next);
  if (clamped != nullptr) *clamped = hit;
  return next;
}

TrackResult simulateStep(const LegParams& leg, const ControllerParams& params,
                         const Eigen::Vector3d& q0_rad, const FootTrajectory& target) {
  validate(leg);
  validate(params);
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(q0_rad(i)) || q0_rad(i) < leg.q_min_rad(i) || q0_rad(i) > leg.q_max_rad(i))
      throw ParamError("initial joint angle q0[" + std::to_string(i) + "]",
                       "a finite angle within the joint limits", formatNumber(q0_rad(i)));
  }

  // t_k = k dt up to the duration; when the duration is not a whole number of
  // dt the last step is shorter, so that exactly `duration` is simulated.
  const double dt = params.dt_s;
  const double whole = std::round(params.duration_s / dt);
  const bool exact = std::abs(whole * dt - params.duration_s) <= 1e-9 * params.duration_s;
  const long steps = static_cast<long>(exact ? whole : std::ceil(params.duration_s / dt));
  const auto time_at = [&](long k) {
    return !exact && k == steps ? params.duration_s : static_cast<double>(k) * dt;
  };
  TrackResult result;
  result.samples.reserve(static_cast<std::size_t>(steps) + 1);
  result.min_sigma_m = std::numeric_limits<double>::infinity();

  Eigen::Vector3d q = q0_rad;
  bool clamped = false;
  for (long k = 0;; ++k) {
    const double t = time_at(k);
    const Evaluation ev = evaluate(leg, params, target, q, t);
    TrackSample s;
    s.t_s = t;
    s.q_rad = q;
    s.qdot_rad_s = ev.cmd.qdot_rad_s;
    s.p_e_H = ev.kin.p_HF;
    s.p_d_H = ev.target.p_d_H;
    s.e_H = ev.e;
    s.V = lyapunov(params.K, ev.e);
    s.sigma_min_m = ev.kin.sigmaMin();
    s.lambda_m = ev.cmd.lambda_m;
    s.speed_limited = ev.cmd.speed_limited;
    s.at_joint_limit = clamped;
    result.samples.push_back(s);
    if (k == steps) break;

    q = advance(leg, params, target, q, t, ev.cmd.qdot_rad_s,
                !exact && k + 1 == steps ? params.duration_s - t : dt);
    clamped = clampToLimits(leg, &q);
  }

  const std::vector<TrackSample>& samples = result.samples;
  result.p_initial_H = samples.front().p_e_H;
  result.p_desired_H = samples.back().p_d_H;
  result.final_error_m = samples.back().e_H.norm();
  const double e0 = samples.front().e_H.norm();
  const double threshold = TrackResult::kSettleFraction * e0;
  if (e0 == 0.0) {
    result.settle_time_s = 0.0;
  } else {
    // The last sample at or above the threshold; settling is at the next one.
    // The first sample always is (threshold < e0), so the search finds one.
    std::size_t last_above = 0;
    for (std::size_t k = samples.size(); k-- > 0;) {
      if (samples[k].e_H.norm() >= threshold) {
        last_above = k;
        break;
      }
    }
    if (last_above + 1 < samples.size()) result.settle_time_s = samples[last_above + 1].t_s;
  }
  result.converged = !std::isnan(result.settle_time_s);

  for (std::size_t k = 0; k < samples.size(); ++k) {
    const TrackSample& s = samples[k];
    result.max_joint_speed_rad_s =
        std::max(result.max_joint_speed_rad_s, s.qdot_rad_s.cwiseAbs().maxCoeff());
    result.min_sigma_m = std::min(result.min_sigma_m, s.sigma_min_m);
    result.damping_used = result.damping_used || s.lambda_m > 0.0;
    result.speed_limit_hit = result.speed_limit_hit || s.speed_limited;
    result.joint_limit_hit = result.joint_limit_hit || s.at_joint_limit;
    if (k > 0 && s.V > samples[k - 1].V && s.e_H.norm() > TrackResult::kMonotoneFloor_m)
      result.v_monotone = false;
  }
  return result;
}

TrackResult simulateCrabStep(const LegParams& leg, const ControllerParams& params, double r_m,
                             double beta_rad) {
  validate(leg);
  // Keyed by the arguments' own names: this is a C++ call, not a file (the
  // callers check their keys and flags first: run's --r, Python's r, tune
  // controller's r).
  requireNonNegative("r_m", r_m);
  requireFinite("beta_rad", beta_rad);
  const Eigen::Vector3d p_e0 = footPosition(leg, leg.home_rad);
  return simulateStep(leg, params, leg.home_rad, fixedTarget(crabStepTarget(p_e0, r_m, beta_rad)));
}

}  // namespace quadtrack
