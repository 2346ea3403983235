#pragma once
// JSON, CSV and figures of `quadtrack reach` and `quadtrack verify` (README
// "Verification"); part of the command line, not of quadtrack::verify.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/verify/descent.hpp"
#include "quadtrack/verify/lyapunov.hpp"
#include "quadtrack/verify/reach.hpp"

namespace quadtrack::verify {

/// {"envelope": [{"beta", "r_max", "status", "iterations", "warm_start"
/// [, "leg"]}], "min_r_max", "argmin_beta", "solver": {...}, "sigma_min"
/// [, "legs": [...]]}; "leg"/"legs" only for a robot of several legs.
nlohmann::json envelopeJson(const ReachEnvelope& envelope,
                            const std::vector<ReachEnvelope>& per_leg, const RobotParams& robot,
                            const ReachParams& params);

/// {"reachable", "q" (when reachable), "q_nearest", "nearest", "distance", "sigma_min", "solver"}.
nlohmann::json nearestJson(const NearestPoint& point);

/// {"steps", "violations", "failures", "worst": {...} | null, "solver"}; `lines`
/// are the steps' CSV lines.
nlohmann::json stepCheckJson(const StepCheckResult& check, const std::vector<int>& lines,
                             const RobotParams& robot);

/// {"verdict", "worst_decrease_ratio", "counterexample", "checked", "max_dt",
///  "worst_state", "sampling", "optimisation", "region", "controller", "max_dt_search"}.
nlohmann::json lyapunovJson(const LyapunovReport& report, const std::optional<MaxDtResult>& max_dt,
                            const ControllerParams& params, const LyapunovRegion& region);

/// {"status", "iterations", "decreasing", "violations", "first_violation",
///  "max_increase", "alpha", "max_step", "alpha_max", ...}.
nlohmann::json descentJson(const DescentReport& report, const Scenario& scenario);

/// reach.csv: beta,r_max,leg,iterations,warm_start,status (r_max empty where a solve failed).
std::string envelopeCsv(const ReachEnvelope& envelope, const RobotParams& robot);
/// check.csv: step,line,r,beta,r_max,margin,violation,leg,status.
std::string stepCheckCsv(const StepCheckResult& check, const std::vector<int>& lines,
                         const RobotParams& robot);

/// reach_envelope.png in `out_dir`: a polar plot of r_max(beta) (each leg's and
/// their minimum for a robot) with the checked steps (if any) over it; the
/// script and data go to out_dir/plot/; the report names files under
/// `display_dir` (the folder out_dir becomes).
app::FigureReport drawEnvelope(const std::string& out_dir, const ReachEnvelope& envelope,
                               const std::vector<ReachEnvelope>& per_leg, const RobotParams& robot,
                               const StepCheckResult* check, const std::string& display_dir);

/// The figure's file name.
const char* envelopeFigureName();

}  // namespace quadtrack::verify
