#pragma once
// Backstepping foot-position controller, section IV.B:
//   e = p_d - p_e (eq. 12), qdot = J^+ (pdot_d + K e) (eqs. 16/18),
//   V = 1/2 e^T K e (eq. 14).
// With J invertible and pdot_d tracked exactly, edot = -K e, so
// Vdot = -e^T K K e, not the -e^T K e the paper prints as eq. (17).

#include <Eigen/Core>
#include <array>
#include <functional>
#include <limits>
#include <vector>

#include "quadtrack/gait/crab_steps.hpp"  // crabStepTarget, eq. (11)
#include "quadtrack/leg/leg.hpp"

namespace quadtrack {

enum class Integrator { kRk4, kEuler };
inline constexpr std::array<fields::EnumName<Integrator>, 2> kIntegratorNames{{
    {Integrator::kRk4, "rk4"}, {Integrator::kEuler, "euler"}}};
constexpr const auto& enumNames(Integrator) { return kIntegratorNames; }
const char* integratorName(Integrator integrator);

/// Damped least squares near singularities: J^+ = J^T (J J^T + lambda^2 I)^-1
/// with lambda^2 = (1 - (sigma_min/sigma_threshold)^2) lambda_max^2 when
/// sigma_min < sigma_threshold, else 0 (the plain inverse of eq. 16).
struct DampingParams {
  double sigma_threshold_m = 0.005;  // switch-on smallest singular value of J [m/rad]
  double lambda_max_m = 0.005;       // damping at sigma_min = 0 [m/rad]

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    a(field("sigma_threshold", &DampingParams::sigma_threshold_m).unit("m/rad").positive()
          .optional().doc("damping switches on below this smallest singular value of J"));
    a(field("lambda_max", &DampingParams::lambda_max_m).unit("m/rad").positive().optional()
          .doc("damping at sigma_min = 0"));
  }
};

struct ControllerParams {
  Eigen::Matrix3d K = 5.0 * Eigen::Matrix3d::Identity();  // SPD gain [1/s]
  double dt_s = 1e-3;          // integration step [s]
  double duration_s = 3.0;     // simulated time of one step [s]
  Integrator integrator = Integrator::kRk4;
  /// Largest |qdot_i| [rad/s]; the whole qdot is scaled down uniformly (keeping
  /// its direction, so V still decreases) when exceeded. +inf = no limit.
  double max_joint_speed_rad_s = std::numeric_limits<double>::infinity();
  DampingParams damping;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using P = ControllerParams;
    a(field("K", &P::K).unit("1/s")
          .doc("gain: 3 numbers (its diagonal) or a 3x3 symmetric positive definite matrix"));
    a(field("dt", &P::dt_s).unit("s").positive()
          .doc("integration step (a walking robot's: in [0.0001, 1])"));
    a(field("duration", &P::duration_s).unit("s").positive()
          .doc("simulated time of one step (>= dt, at most 1e6 steps; the leg file only)"));
    a(field("integrator", &P::integrator).optional().doc("rk4 or euler"));
    a(field("max_joint_speed", &P::max_joint_speed_rad_s).unit("rad/s")
          .interval(0.0, std::numeric_limits<double>::infinity(), true, false)
          .expect("a number > 0 [rad/s]").optional()
          .doc("largest |qdot_i|: qdot is scaled down as a whole (default: no limit)"));
    a(field("damping", &P::damping).optional()
          .doc("damped least squares near singular poses"));
  }
};

/// The YAML section of the controller (leg and robot files): its keys' prefix.
inline constexpr const char kControllerSection[] = "controller";

/// Throws ParamError (keys "controller.K", "controller.dt", ...) unless K is
/// symmetric positive definite and the rest finite and positive, duration >= dt.
void validate(const ControllerParams& params);

/// Why K is not SPD, or an empty string when it is (symmetric to 1e-9 relative,
/// smallest eigenvalue > 0).
std::string spdDefect(const Eigen::Matrix3d& K);

/// One evaluation of the control law.
struct ControlCommand {
  Eigen::Vector3d qdot_rad_s = Eigen::Vector3d::Zero();
  double lambda_m = 0.0;       // damping used (0: undamped)
  bool speed_limited = false;  // qdot was scaled to max_joint_speed
};

/// qdot = J^+(pdot_d + K e), damped by sigma_min as DampingParams describes,
/// then speed-limited.
ControlCommand controlLaw(const ControllerParams& params, const Eigen::Matrix3d& J_HF_q,
                          double sigma_min, const Eigen::Vector3d& e_H,
                          const Eigen::Vector3d& pdot_d_H);

/// Desired foot position and velocity at a time, in the hip frame.
struct FootTarget {
  Eigen::Vector3d p_d_H = Eigen::Vector3d::Zero();     // [m]
  Eigen::Vector3d pdot_d_H = Eigen::Vector3d::Zero();  // [m/s]
};
using FootTrajectory = std::function<FootTarget(double t_s)>;

/// A target held fixed during the step (pdot_d = 0), as in Fig. 10.
FootTrajectory fixedTarget(const Eigen::Vector3d& p_d_H);

/// V = 1/2 e^T K e, eq. (14).
double lyapunov(const Eigen::Matrix3d& K, const Eigen::Vector3d& e);

struct TrackSample {
  double t_s = 0.0;
  Eigen::Vector3d q_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d qdot_rad_s = Eigen::Vector3d::Zero();  // command at t (at q(t))
  Eigen::Vector3d p_e_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_d_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_H = Eigen::Vector3d::Zero();
  double V = 0.0;
  double sigma_min_m = 0.0;
  double lambda_m = 0.0;
  bool speed_limited = false;
  bool at_joint_limit = false;  // some joint was clamped to its limit reaching this sample
};

struct TrackResult {
  std::vector<TrackSample> samples;  // t = 0, dt, 2 dt, ..., duration (the last step shorter
                                     // when duration is not a whole number of dt)
  Eigen::Vector3d p_initial_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_desired_H = Eigen::Vector3d::Zero();  // target at the end
  /// First sample time after which |e| stays below 1 % of |e_0| (NaN if never).
  double settle_time_s = std::numeric_limits<double>::quiet_NaN();
  bool converged = false;       // settle_time_s is defined
  double final_error_m = 0.0;   // |e| at the last sample
  /// V(t_{k+1}) <= V(t_k) for every sample, ignoring errors below the round-off
  /// floor kMonotoneFloor_m.
  bool v_monotone = true;
  double max_joint_speed_rad_s = 0.0;  // max over samples of max_i |qdot_i|
  double min_sigma_m = 0.0;            // smallest sigma_min(J) met
  bool damping_used = false;
  bool speed_limit_hit = false;
  bool joint_limit_hit = false;

  static constexpr double kMonotoneFloor_m = 1e-12;
  static constexpr double kSettleFraction = 0.01;
};

/// One fixed step (RK4 or Euler, dt) of the closed loop from q at time t: the
/// discrete map e_k -> e_{k+1} that the controller as implemented is. Joints
/// are clamped to the leg's limits afterwards; `clamped` (if given) says
/// whether that happened. Does not validate (callers validate once).
Eigen::Vector3d integrateStep(const LegParams& leg, const ControllerParams& params,
                              const Eigen::Vector3d& q_rad, double t_s,
                              const FootTrajectory& target, bool* clamped = nullptr);

/// Simulates the closed loop q' = J^+(q) (pdot_d + K (p_d - p_e(q))) from q0 with
/// fixed-step RK4 or Euler. Joints are clamped to the leg's limits after each
/// step (at_joint_limit marks it); the paper's proof does not cover that case.
/// Throws ParamError for invalid leg or controller params.
TrackResult simulateStep(const LegParams& leg, const ControllerParams& params,
                         const Eigen::Vector3d& q0_rad, const FootTrajectory& target);

/// One crab step of one leg from its home, target fixed (the `track` job).
TrackResult simulateCrabStep(const LegParams& leg, const ControllerParams& params, double r_m,
                             double beta_rad);

}  // namespace quadtrack
