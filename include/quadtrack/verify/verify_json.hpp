#pragma once
// The JSON and CSV formats of quadtrack::verify's results (the `reach` and
// `verify` commands print them; docs/formats.md). Built on io's helpers.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/io/output_json.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/verify/certify.hpp"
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

/// {"steps", "violations", "failures", "worst": {...} | null, "solver",
/// "min_r_max"}; `lines` are the steps' CSV lines, `min_r_max_m` the envelope's.
nlohmann::json stepCheckJson(const StepCheckResult& check, const std::vector<int>& lines,
                             const RobotParams& robot, double min_r_max_m);

/// {"verdict", "worst_decrease_ratio", "counterexample", "checked", "max_dt",
///  "worst_state", "sampling", "optimisation", "region", "controller", "max_dt_search"}.
nlohmann::json lyapunovJson(const LyapunovReport& report, const std::optional<MaxDtResult>& max_dt,
                            const ControllerParams& params, const LyapunovRegion& region);

/// {"status", "iterations", "decreasing", "violations", "first_violation",
///  "max_increase", "alpha", "max_step", "alpha_max", ...}.
nlohmann::json descentJson(const DescentReport& report, const Scenario& scenario);

/// The outputs described here (quadtrack/common/output_fields.hpp): reach,
/// reach-point, reach-check, verify-lyapunov, verify-descent, verify-certify,
/// verify-check-certificate.
std::vector<io::OutputFormat> outputFormats();

/// reach.csv: beta,r_max,leg,iterations,warm_start,status (r_max empty where a solve failed).
std::string envelopeCsv(const ReachEnvelope& envelope, const RobotParams& robot);
/// check.csv: step,line,r,beta,r_max,margin,violation,leg,status.
std::string stepCheckCsv(const StepCheckResult& check, const std::vector<int>& lines,
                         const RobotParams& robot);

/// `verify lyapunov --certify --json`: {"verdict", "claim": {...}, "boxes":
/// {"proved", "undecided", "total", "excluded", "undecided_boxes"},
/// "proved_volume_fraction", "worst_proved_bound" (null when nothing was
/// proved), "counterexample": {...} | null, "certified_max_dt": s | null,
/// "falsified_max_dt": s | null, "time": s}.
nlohmann::json certifyJson(const CertifyReport& report, const ControllerParams& controller,
                           const CertifyRegion& region, const std::optional<CertifiedMaxDt>& max_dt);

/// The claim as a sentence (the human output and the JSON's claim.statement).
std::string claimStatement(const ControllerParams& controller, const CertifyRegion& region);

/// `verify check-certificate --json`: {"valid": true, "leaves", "proved",
/// "excluded", "worst_bound", "claim": {...}}.
nlohmann::json certificateCheckJson(const CertificateCheck& check,
                                    const ControllerParams& controller);

}  // namespace quadtrack::verify
