#include "quadtrack/paper/paper.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

namespace quadtrack::paper {

namespace {
constexpr double kCm = 0.01;
constexpr double kCmPerM = 100.0;  // dividing keeps the tables' decimals (2.829 cm -> 0.02829 m)
// Table III prints three decimals in cm: agreement means within 1.5 of the last digit.
constexpr double kTableTolerance_m = 1.5e-3 * kCm;

std::vector<double> toStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

bool close(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double tol) {
  return (a - b).cwiseAbs().maxCoeff() <= tol;
}
}  // namespace

Scenario scenario() {
  Scenario s;
  s.start_W = Eigen::Vector2d(0.0, 0.0);
  s.goal_W = Eigen::Vector2d(8.0, 8.0);
  s.obstacles = {CircleObstacle{Eigen::Vector2d(1.0, 3.0), 0.25},
                 CircleObstacle{Eigen::Vector2d(5.0, 7.0), 0.25},
                 CircleObstacle{Eigen::Vector2d(4.0, 3.8), 0.25}};
  s.field = FieldParams{};  // Table I: eta 0.1, zeta 1, Q* 1.5 m, d*_goal 10 m
  s.planner = PlannerParams{};
  s.step_r_m = kStepR_m;
  return s;
}

LegParams leg() {
  LegParams l;
  l.a_m = Eigen::Vector3d(2.0, 6.0, 10.0) / kCmPerM;
  l.home_rad = Eigen::Vector3d(0.0, M_PI / 4, -3.0 * M_PI / 4);
  return l;
}

ControllerParams controller() { return ControllerParams{}; }

std::vector<PaperCheck> checkPaper(const Scenario& world, const LegParams& leg_used,
                                   const ControllerParams& params, const TrackResult& step) {
  std::vector<PaperCheck> checks;
  const LegParams table_leg = leg();

  // Table III, initial foot position, against eq. (9) at Table III's angles.
  const Eigen::Vector3d p_e0_table = Eigen::Vector3d(3.121, 0.0, -2.829) / kCmPerM;
  const Eigen::Vector3d p_e0 = footPosition(table_leg, table_leg.home_rad);
  checks.push_back({"table3.p_e0",
                    "Table III (x_e0, y_e0, z_e0) vs eq. (9) at Table III's (theta1, theta2, "
                    "theta3) = (0, pi/4, -3pi/4) with Table II's links",
                    toStd(p_e0_table), toStd(p_e0), "m", close(p_e0_table, p_e0, kTableTolerance_m),
                    "eq. (9) gives x = a1 + a2 cos(pi/4) = 6.243 cm and z = a3 - a2 sin(pi/4) = "
                    "5.757 cm; the table's values do not follow from its own angles"});

  // Table III, desired point, against eq. (11) from eq. (9)'s p_e0.
  const Eigen::Vector3d p_d_table = Eigen::Vector3d(4.535, 1.414, -2.829) / kCmPerM;
  const Eigen::Vector3d p_d = crabStepTarget(p_e0, kStepR_m, kStepBeta_rad);
  checks.push_back({"table3.p_d", "Table III (x_d, y_d, z_d) vs eq. (11) from eq. (9)'s p_e0",
                    toStd(p_d_table), toStd(p_d), "m", close(p_d_table, p_d, kTableTolerance_m),
                    "computed with p_e0 from eq. (9); the table's p_d equals eq. (11) applied to "
                    "the table's own (wrong) p_e0"});
  const Eigen::Vector3d p_d_from_table = crabStepTarget(p_e0_table, kStepR_m, kStepBeta_rad);
  checks.push_back({"table3.p_d_from_table_p_e0",
                    "Table III (x_d, y_d, z_d) vs eq. (11) applied to Table III's p_e0",
                    toStd(p_d_table), toStd(p_d_from_table), "m",
                    close(p_d_table, p_d_from_table, kTableTolerance_m),
                    "the table is consistent with eq. (11) given its own p_e0"});

  // Table III, initial error, against eq. (12).
  const Eigen::Vector3d e_table = Eigen::Vector3d(1.414, 1.414, 0.0) / kCmPerM;
  const Eigen::Vector3d e0 = p_d - p_e0;
  checks.push_back({"table3.e", "Table III (e_x, e_y, e_z) vs eq. (12) e = p_d - p_e",
                    toStd(e_table), toStd(e0), "m", close(e_table, e0, kTableTolerance_m),
                    "e_0 = p_r of eq. (11) whatever p_e0 is"});

  // Eq. (17) against eqs. (14)-(16): Vdot at t = 0 of the simulated step.
  const TrackSample& s0 = step.samples.front();
  const Eigen::Matrix3d J = footJacobian(leg_used, s0.q_rad);
  const Eigen::Vector3d edot = Eigen::Vector3d::Zero() - J * s0.qdot_rad_s;  // eq. (13), pdot_d = 0
  const double vdot = s0.e_H.dot(params.K * edot);                           // eq. (15)
  const double vdot_eq17 = -s0.e_H.dot(params.K * s0.e_H);
  const double vdot_derived = -s0.e_H.dot(params.K * params.K * s0.e_H);
  checks.push_back(
      {"eq17.vdot",
       "eq. (17) Vdot = -e'Ke vs Vdot = e'K edot (eq. 15) under the control law (eq. 16) at t = 0",
       {vdot_eq17}, {vdot}, "m^2/s^2 (V in m^2/s for K in 1/s)",
       std::abs(vdot - vdot_eq17) <= 1e-9 * std::abs(vdot_derived),
       "with edot = -K e, eq. (15) gives Vdot = -e'K K e = " + std::to_string(vdot_derived) +
           "; eq. (17) drops a K (still negative, so the conclusion stands)"});

  // Eq. (8)'s loop condition: 'while |grad U| < epsilon' never starts at the start point.
  const PotentialField field = makeField(world);
  Eigen::Vector2d grad;
  const bool outside = field.gradient(world.start_W, &grad);
  const double grad0 = outside ? grad.norm() : 0.0;
  checks.push_back({"eq8.loop_condition",
                    "eq. (8) 'while |grad U(p_i)| < epsilon' at p_0 = start: |grad U(p_0)| vs "
                    "epsilon",
                    {world.planner.epsilon}, {grad0}, "(units of U)/m",
                    grad0 < world.planner.epsilon,
                    "as printed the loop body never runs (|grad U(p_0)| > epsilon), and if it "
                    "ran it would stop only away from critical points; quadtrack descends while "
                    "|grad U| > epsilon"});

  // Eq. (18) offers J+ = (J'J)^-1 J' "in the case of singular J". At a pose
  // where J is singular (the stretched leg, theta3 = 0), does (J'J)^-1 exist?
  const Eigen::Vector3d q_singular(0.0, 0.0, 0.0);
  const Eigen::Matrix3d J_singular = footJacobian(table_leg, q_singular);
  const double sigma_min = Eigen::JacobiSVD<Eigen::Matrix3d>(J_singular).singularValues()(2);
  const Eigen::FullPivLU<Eigen::Matrix3d> JtJ(J_singular.transpose() * J_singular);
  const bool jtj_invertible = JtJ.isInvertible();
  checks.push_back({"eq18.pseudo_inverse",
                    "eq. (18) J+ = (J'J)^-1 J' for singular J, at the stretched pose q = 0: "
                    "smallest singular value of J and the rank of J'J",
                    {}, {sigma_min, static_cast<double>(JtJ.rank())}, "m/rad, rank",
                    jtj_invertible,
                    jtj_invertible
                        ? "J'J is invertible at this pose, so eq. (18) is defined there"
                        : "J'J has rank " + std::to_string(JtJ.rank()) +
                              " < 3 where J is singular: (J'J)^-1 does not exist exactly where "
                              "eq. (18) is meant to help; quadtrack uses damped least squares "
                              "J'(JJ' + lambda^2 I)^-1 switched on by sigma_min"});

  // Fig. 10: the error converges within 2 s.
  checks.push_back({"fig10.settle_time",
                    "Fig. 10 'after 2 seconds the error converges to zero' vs the simulated "
                    "settle time (|e| below 1 % of |e_0| for good)",
                    {2.0}, {step.settle_time_s}, "s",
                    step.converged && step.settle_time_s <= 2.0,
                    step.converged ? "settles within the paper's 2 s"
                                   : "the simulated step does not settle within its duration"});
  return checks;
}

}  // namespace quadtrack::paper
