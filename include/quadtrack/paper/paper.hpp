#pragma once
// The paper's scenario (section V) and its tables, and checks of those tables
// against the paper's own equations. Values are converted to SI here, once.

#include <string>
#include <vector>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/plan/scenario.hpp"

namespace quadtrack::paper {

/// Section V.A: 10 m x 10 m arena, start (0, 0), goal (8, 8), Table I gains.
/// Obstacles: the two positions the text gives, (1, 3) and (5, 7), and a third
/// at (4, 3.8) of our choosing. Fig. 6 shows three obstacles but the text gives
/// two positions; both lie 1.41 m off the straight start-goal line, just inside
/// Q* = 1.5 m, and bend the path by millimetres. The third sits 0.14 m off that
/// line (not on it, so the side of the detour does not hinge on rounding) and
/// makes the planner visibly go around. Radius 0.25 m each; the paper gives none.
Scenario scenario();

/// Tables II and III: a = (2, 6, 10) cm, home (0, pi/4, -3pi/4).
LegParams leg();

/// The controller for Fig. 10. The paper gives no K; K = 5 I settles the 2 cm
/// step well inside the 2 s of Fig. 10 (1 % at ln(100)/5 = 0.92 s).
ControllerParams controller();

constexpr double kStepBeta_rad = M_PI / 4;  // Table II
constexpr double kStepR_m = 0.02;           // Table II, 2 cm

/// One comparison of a number printed in the paper against what its equations give.
struct PaperCheck {
  std::string id;         // stable identifier, e.g. "table3.p_e0"
  std::string what;       // human description naming table and equation
  std::vector<double> paper;     // the printed value, SI
  std::vector<double> computed;  // from the equations, SI
  std::string unit;
  bool agrees = false;    // within the table's printed precision
  std::string note;       // explanation
};

/// Table III and the text of section V against eqs. (8), (9), (11), (12), (14)-(18).
/// `step` is the simulated Fig. 10 step with `params` (used for V-dot and the
/// settle time); `scenario` is the planned world (for the eq. (8) loop check).
std::vector<PaperCheck> checkPaper(const Scenario& scenario, const LegParams& leg,
                                   const ControllerParams& params, const TrackResult& step);

}  // namespace quadtrack::paper
