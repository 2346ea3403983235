#pragma once
// Attractive + FIRAS repulsive potential over the floor, eqs. (2)-(7).
// Frame: W = floor (world) frame of the arena, metres.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/fields.hpp"

namespace quadtrack {

/// A circular obstacle on the floor. A radius of 0 is the paper's point obstacle.
struct CircleObstacle {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // [m]
  double radius_m = 0.0;                               // [m], >= 0
  /// Constant velocity [m/s]: the centre at time t is center_W + t velocity.
  /// The field and planner see the obstacle at t = 0; only the closed loop
  /// (walk --closed-loop, docs/commands/physics.md) follows it.
  Eigen::Vector2d velocity_W_m_s = Eigen::Vector2d::Zero();

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    a(field("center", &CircleObstacle::center_W).unit("m").expect(kCoordinateText)
          .in(-kMaxCoordinate_m, kMaxCoordinate_m).doc("centre on the floor"));
    a(field("radius", &CircleObstacle::radius_m).unit("m").expect(kLengthText)
          .in(0.0, kMaxLength_m).doc("radius (0: the paper's point obstacle)"));
    a(field("velocity", &CircleObstacle::velocity_W_m_s).unit("m/s").optional()
          .doc("constant floor velocity (walk --camera --closed-loop); default at rest"));
  }
};

/// The repulsive potential of one obstacle at boundary distance d <= Q*.
enum class Repulsion {
  /// Eq. (3), Khatib's FIRAS: eta/2 (1/d - 1/Q*)^2 (the paper).
  kFiras,
  /// Ge and Cui (2000): the FIRAS term times rho_goal^n, rho_goal = |p - goal|,
  /// so the repulsion vanishes at the goal and a goal near an obstacle stays
  /// the global minimum ("goals non-reachable with obstacles nearby").
  kGeCui,
};

inline constexpr std::array<fields::EnumName<Repulsion>, 2> kRepulsionNames{{
    {Repulsion::kFiras, "firas"}, {Repulsion::kGeCui, "ge_cui"}}};
constexpr const auto& enumNames(Repulsion) { return kRepulsionNames; }

/// The YAML spelling: "firas", "ge_cui".
const char* repulsionName(Repulsion repulsion);

/// Bounds of Ge and Cui's exponent n (they discuss 0 < n < 1, n = 1, n > 1;
/// beyond a few the factor rho_goal^n swamps the gains).
constexpr double kGeCuiMinN = 0.1;
constexpr double kGeCuiMaxN = 5.0;

/// Gains of the potential, Table I defaults.
struct FieldParams {
  double eta = 0.1;            // repulsive gain of eq. (3)
  double zeta = 1.0;           // attractive gain, eq. (6) (the paper calls it "repulsive", a typo)
  double q_star_m = 1.5;       // Q*: obstacles farther than this are ignored, eq. (3) [m]
  double d_goal_star_m = 10.0; // d*_goal: quadratic/conic switch of eq. (6) [m]
  Repulsion repulsion = Repulsion::kFiras;
  double ge_cui_n = 2.0;       // Ge-Cui exponent n, in [kGeCuiMinN, kGeCuiMaxN] (kGeCui only)

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    a(field("eta", &FieldParams::eta).positive().doc("repulsive gain, eq. (3)"));
    a(field("zeta", &FieldParams::zeta).positive().doc("attractive gain, eq. (6)"));
    a(field("q_star", &FieldParams::q_star_m).unit("m").positive()
          .doc("obstacle range Q*: farther obstacles are ignored, eq. (3)"));
    a(field("d_goal_star", &FieldParams::d_goal_star_m).unit("m").positive()
          .doc("quadratic/conic switch d*_goal, eq. (6)"));
    a(field("repulsion", &FieldParams::repulsion).optional()
          .doc("repulsive potential: firas (eq. 3, the paper) or ge_cui (Ge and Cui 2000)"));
    a(field("ge_cui_n", &FieldParams::ge_cui_n).in(kGeCuiMinN, kGeCuiMaxN).noun("an exponent")
          .optional().doc("Ge-Cui exponent n (repulsion ge_cui)"));
  }
};

/// The YAML section that holds FieldParams and PlannerParams side by side (a
/// scenario's `planner:`, the planner file's only key): the prefix of their keys.
inline constexpr const char kPlannerSection[] = "planner";
/// The scenario keys that the core's own checks name (Scenario::Describe lists them).
inline constexpr const char kStartKey[] = "start";
inline constexpr const char kGoalKey[] = "goal";
inline constexpr const char kObstaclesKey[] = "obstacles";

/// Closer than this to an obstacle boundary counts as touching it: FIRAS grows
/// as 1/d^4 in its Hessian, which would overflow to inf near d = 1e-77 m, and no
/// robot is placed to a nanometre.
constexpr double kContactDistance_m = 1e-9;

/// Throws ParamError (keys "planner.eta", ...) unless every gain is finite and > 0
/// and ge_cui_n lies in [kGeCuiMinN, kGeCuiMaxN].
void validate(const FieldParams& params);

/// U, its gradient and Hessian at one point.
struct FieldSample {
  /// False when p lies inside, on or within kContactDistance_m of the boundary
  /// of an obstacle: there U is +infinity by eq. (3) (or beyond doubles);
  /// value, gradient and Hessian are then left at zero and `obstacle` names
  /// the obstacle. Callers must check this flag.
  bool valid = true;
  std::optional<int> obstacle;  // index of the containing obstacle when !valid; none when valid
  double value = 0.0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();  // dU/dp_W
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();   // d2U/dp_W2
};

/// The potential U(p) = U_att(p) + sum_i U_rep_i(p) of eqs. (2)-(7) for one goal
/// and a set of circular obstacles. Distances d_i are to the obstacle boundary:
/// d_i = |p - c_i| - R_i, grad d_i = (p - c_i)/|p - c_i|.
class PotentialField {
 public:
  /// Throws ParamError for invalid gains, non-finite goal or obstacle data, or a negative radius.
  PotentialField(const FieldParams& params, const Eigen::Vector2d& goal_W,
                 std::vector<CircleObstacle> obstacles);

  const FieldParams& params() const { return params_; }
  const Eigen::Vector2d& goal() const { return goal_W_; }
  const std::vector<CircleObstacle>& obstacles() const { return obstacles_; }

  /// Value, gradient and Hessian (analytic). Never returns inf or NaN: see FieldSample::valid.
  FieldSample evaluate(const Eigen::Vector2d& p_W) const;

  /// Gradient only, without the Hessian (the planner's inner loop). Also gives
  /// the clearance (as clearance()) when `clearance` is not null, from the same
  /// distances. Returns false when p is inside an obstacle: `gradient` is then
  /// untouched and `clearance` is <= 0.
  bool gradient(const Eigen::Vector2d& p_W, Eigen::Vector2d* gradient,
                double* clearance = nullptr) const;

  /// Smallest distance from p to an obstacle boundary [m]: negative inside an
  /// obstacle, +infinity when there are no obstacles.
  double clearance(const Eigen::Vector2d& p_W) const;

  /// Index of the obstacle containing p (boundary and kContactDistance_m
  /// included, as FieldSample::valid); none when p is outside every one.
  std::optional<int> obstacleContaining(const Eigen::Vector2d& p_W) const;

 private:
  FieldParams params_;
  Eigen::Vector2d goal_W_;
  std::vector<CircleObstacle> obstacles_;
};

}  // namespace quadtrack
