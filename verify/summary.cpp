#include "quadtrack/verify/summary.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/bounds.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/verify/verify_json.hpp"

namespace quadtrack::verify {

namespace {

// The report's line for a mirror-symmetric proof (docs/verification.md, "Mirror symmetry").
constexpr const char* kMirrorProof =
    "every box has theta3 >= 0 and e_y >= 0; the other states by the reflections "
    "(q2, q3, e_z) -> -(q2, q3, e_z) and (q1, e_y) -> -(q1, e_y)";

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << std::setprecision(6) << '[' << v(0) << ", " << v(1) << ", " << v(2) << ']';
  return s.str();
}

std::string percent(double fraction) { return formatSignificant(100.0 * fraction) + " %"; }

std::string secondsOrNone(const std::optional<double>& s) {
  return s ? formatNumber(*s) + " s" : "none";
}

}  // namespace

// --- verify lyapunov ---------------------------------------------------------

std::string LyapunovSummary::briefReport() const {
  std::ostringstream s;
  s << "verify lyapunov: " << (report.holds ? "holds" : "VIOLATED") << " at dt = "
    << controller.dt_s << " s (" << integratorName(controller.integrator)
    << "): worst V(e_k+1)/V(e_k) = " << report.worst_ratio << " over " << report.samples
    << " samples and " << report.starts << " optimisation starts";
  if (report.excluded > 0) s << " (" << report.excluded << " clamped samples left out)";
  if (region.target_speed_m_s > 0.0 || region.error_min_m.value_or(0.0) > 0.0)
    s << "; target speed <= " << formatNumber(region.target_speed_m_s) << " m/s, "
      << formatNumber(region.error_min_m.value_or(0.0)) << " m <= |e| <= " << formatNumber(region.radius_m) << " m";
  return s.str();
}

std::string LyapunovSummary::fullReport() const {
  std::ostringstream s;
  s << briefReport() << "\n  sampling: " << report.sampling_violations << " violations (";
  for (const auto& cause : kDecreaseCauseNames)
    s << (cause.value != kDecreaseCauseNames.front().value ? ", " : "") << cause.name << " "
      << report.violations_by_cause[cause.value];
  s << "); continuous law: worst dV/dt / V = " << report.continuous_worst_rate << " 1/s\n";
  if (!report.holds && report.worst) {
    const LyapunovState& c = *report.worst;
    s << "  counterexample (" << fields::nameOf(c.found_by) << ", cause " << causeName(c.cause)
      << "): q = " << vec(c.q_rad) << ", target " << vec(c.p_d_H);
    if (region.target_speed_m_s > 0.0) s << " moving at " << vec(c.pdot_d_H) << " m/s";
    s << ", e = " << vec(c.e_H);
    if (region.target_speed_m_s > 0.0) s << " (|e| = " << c.e_H.norm() << " m)";
    s << ", V " << c.V_before << " -> " << c.V_after << "\n";
  }
  if (max_dt)
    s << "  max dt: " << secondsOrNone(max_dt->max_dt_s) << " (" << max_dt->note << ", "
      << max_dt->runs << " runs)\n";
  return s.str();
}

nlohmann::json LyapunovSummary::toJson() const {
  return lyapunovJson(report, max_dt, controller, region);
}

LyapunovSummary falsifyLyapunov(const io::LegConfig& config, const LyapunovRegion& region,
                                const LyapunovSearch& search, bool find_max_dt) {
  LyapunovSummary s;
  s.controller = config.controller;
  validate(region);
  s.region = resolveRegion(config.leg, config.controller, region);  // error_min as checked
  s.report = verifyLyapunov(config.leg, config.controller, s.region, search);
  if (find_max_dt) s.max_dt = findMaxDt(config.leg, config.controller, region, search);
  return s;
}

// --- verify lyapunov --certify -------------------------------------------------

std::string CertifySummary::briefReport() const {
  return "verify lyapunov --certify: " + std::string(verdictName(report.verdict)) + " at dt = " +
         formatNumber(controller.dt_s) + " s (" + integratorName(controller.integrator) + ")";
}

namespace {
// "bound 3, damping 0, ...": each reason by its name, in its table's order.
template <typename E>
std::string byReason(const fields::EnumCounts<E>& counts) {
  std::string out;
  for (const auto& entry : enumNames(E{}))
    out += (out.empty() ? "" : ", ") + std::string(entry.name) + " " +
           std::to_string(counts[entry.value]);
  return out;
}
}  // namespace

std::string CertifySummary::fullReport() const {
  const CertifyReport& r = report;
  std::ostringstream s;
  s << briefReport() << "\n  claim: " << claimStatement(controller, region) << "\n  boxes: "
    << r.proved << " proved, " << r.excluded << " outside the region (" << byReason(r.excluded_by_reason)
    << "), " << r.undecided << " undecided; " << r.total << " enclosed\n";
  if (r.proved > 0)
    s << "  worst proved bound: V(e_k+1) / V(e_k) <= " << formatNumber(r.worst_proved_bound)
      << "; proved " << percent(r.proved_volume_fraction) << " of the region's volume\n";
  if (r.counterexample) {
    const LyapunovState& x = r.counterexample->state;
    s << "  counterexample: q = " << vec(x.q_rad) << ", e = " << vec(x.e_H);
    if (region.target_speed_m_s > 0.0) s << ", target velocity " << vec(x.pdot_d_H) << " m/s";
    s << ", V "
      << x.V_before << " -> " << x.V_after << " (ratio " << formatNumber(x.ratio)
      << " in double precision, ";
    if (std::isnan(r.counterexample->ratio_lower_bound))
      s << r.counterexample->enclosure_note << ")\n";
    else
      s << ">= " << formatNumber(r.counterexample->ratio_lower_bound) << " enclosed)\n";
  }
  if (r.verdict == Verdict::kUnknown)
    s << "  undecided: " << byReason(r.undecided_by_reason) << "\n";
  if (r.rotation_symmetry)
    s << "  proof: every box holds the first joint at one reading; the other readings by the "
         "rotation about its axis\n";
  if (r.mirror_symmetry) s << "  proof: " << kMirrorProof << "\n";
  if (max_dt)
    s << "  max dt: certified " << secondsOrNone(max_dt->certified_max_dt_s) << " ("
      << max_dt->note << ", " << max_dt->runs << " runs); falsifier "
      << secondsOrNone(max_dt->falsified_max_dt_s) << "\n";
  s << "  time: " << formatSignificant(r.time_s) << " s ("
    << formatSignificant(r.time_s > 0.0 ? static_cast<double>(r.total) / r.time_s : 0.0) << " boxes/s)\n";
  return s.str();
}

nlohmann::json CertifySummary::toJson() const {
  return certifyJson(report, controller, region, max_dt);
}

CertifyRegion certifyRegion(const LyapunovRegion& region, double margin) {
  CertifyRegion c;
  static_cast<StateRegion&>(c) = region;
  c.margin = margin;
  return c;
}

CertifySummary certify(const io::LegConfig& config, const LyapunovRegion& region, double margin,
                       CertifySearch search, const LyapunovSearch& falsifier, bool find_max_dt) {
  CertifySummary s;
  s.controller = config.controller;
  const CertifyRegion stated = certifyRegion(region, margin);
  validate(stated);
  s.region = resolveRegion(config.leg, config.controller, stated);  // error_min as proved
  search.jobs = falsifier.jobs;
  s.report = certifyLyapunov(config.leg, config.controller, s.region, search);
  // Each dt has its own second-order error_min when it is not stated.
  if (find_max_dt)
    s.max_dt = findMaxCertifiedDt(config.leg, config.controller, stated, search, falsifier);
  return s;
}

// --- verify check-certificate ------------------------------------------------

std::string CertificateCheckSummary::fullReport() const {
  ControllerParams at = controller;
  at.dt_s = check.dt_s;
  return "verify check-certificate: valid: " + std::to_string(check.proved) +
         " boxes proved and " + std::to_string(check.excluded) +
         " outside the region re-checked, worst bound " + formatNumber(check.worst_bound) +
         "\n  claim: " + claimStatement(at, check.region) + "\n" +
         (check.rotation_symmetry ? "  proof: every box holds the first joint at one reading; the other "
                                    "readings by the rotation about its axis\n"
                                  : "") +
         (check.mirror_symmetry ? std::string("  proof: ") + kMirrorProof + "\n" : "");
}

nlohmann::json CertificateCheckSummary::toJson() const {
  return certificateCheckJson(check, controller);
}

CertificateCheckSummary checkCertificateFile(const io::LegConfig& config, const std::string& path,
                                             const CertificateCheckSettings& settings) {
  // A regular file of at most 64 MiB, as every input (a FIFO would block,
  // /dev/zero never end): docs/commands/outputs.md.
  const std::string text = io::readInputFile(path, "a certificate file");
  CertificateCheckSummary s;
  s.controller = config.controller;
  try {
    s.check = checkCertificate(config.leg, config.controller, text, settings);
  } catch (const CertificateError& e) {
    throw io::InputError(path + (e.line() > 0 ? ":" + std::to_string(e.line()) : ""),
                         std::string("not a valid certificate: ") + e.what());
  }
  return s;
}

// --- verify descent ------------------------------------------------------------

std::string DescentSummary::fullReport() const {
  const DescentReport& r = report;
  std::ostringstream s;
  s << "verify descent: " << r.plan.iterations << " iterations (" << statusName(r.plan.status)
    << "), U "
    << (r.violations == 0 ? "decreased at every step"
                          : "did NOT decrease at " + std::to_string(r.violations) +
                                " steps (first at iteration " + std::to_string(r.first_violation.value()) +
                                ")")
    << "\n  alpha = " << scenario.planner.alpha
    << "; every iterate still descends for alpha up to "
    << (std::isfinite(r.alpha_max) ? formatSignificant(r.alpha_max)
                                   : std::string("any value (steps shortened to max_step)"))
    << "; without the max_step shortening up to " << r.alpha_max_unshortened << "\n";
  return s.str();
}

nlohmann::json DescentSummary::toJson() const { return descentJson(report, scenario); }

DescentSummary checkDescent(const Scenario& scenario) {
  DescentSummary s;
  s.scenario = scenario;
  s.report = verifyDescent(scenario);
  return s;
}

// --- reach -------------------------------------------------------------------

std::string ReachSummary::fullReport() const {
  std::ostringstream s;
  if (nearest) {
    const NearestPoint& n = *nearest;
    s << "reach: point " << vec(*point_H) << " is " << (n.reachable ? "reachable" : "NOT reachable")
      << "; nearest reachable " << vec(n.nearest_H) << " at " << n.distance_m
      << " m, q = " << vec(n.q_rad) << " (Ipopt, " << n.starts << " starts)\n";
    return s.str();
  }
  s << "reach: " << envelope.directions.size() << " directions"
    << (is_robot ? " (minimum over " + std::to_string(robot.legs.size()) + " legs)" : "")
    << ", min r_max " << envelope.min_r_max_m << " m at beta = " << envelope.argmin_beta_rad
    << " rad; Ipopt " << envelope.iterations << " iterations, " << envelope.failures
    << " failed directions\n";
  for (const DirectionReach& d : envelope.directions)
    if (!d.solve.usable) s << "  beta = " << d.beta_rad << " rad: " << d.solve.status << "\n";
  if (checked) {
    s << "check: " << checked->steps.size() << " steps, " << checked->violations << " beyond r_max";
    if (checked->worst) {
      const auto worst = static_cast<std::size_t>(*checked->worst);
      const StepCheck& w = checked->steps[worst];
      s << "; worst: step " << *checked->worst << " (line " << step_lines[worst] << ") r = " << w.r_m
        << " m, beta = " << w.beta_rad << " rad, r_max = " << w.r_max_m << " m, margin "
        << w.margin_m << " m";
    }
    s << "\n";
  }
  return s.str();
}

nlohmann::json ReachSummary::toJson() const {
  if (nearest) return nearestJson(*nearest);
  if (!checked) return envelopeJson(envelope, per_leg, robot, params);
  return stepCheckJson(*checked, step_lines, robot, envelope.min_r_max_m);
}

std::vector<Eigen::Vector2d> loadStepsCsv(const std::string& path, std::vector<int>* lines) {
  const io::NumericCsv csv = io::readNumericCsv(path, {"r", "beta", "x", "y"});
  std::vector<Eigen::Vector2d> r_beta;
  lines->clear();
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const double r = csv.rows[i][0];
    if (r < 0.0 || r > kMaxLength_m)
      throw io::InputError(path, csv.columns[0], "a step length in [0, 1000] m", formatNumber(r),
                           csv.lines[i]);
    r_beta.emplace_back(r, csv.rows[i][1]);
    lines->push_back(csv.lines[i]);
  }
  return r_beta;
}

ReachSummary nearestPointSummary(const RobotParams& robot, const Eigen::Vector3d& p_H,
                                 const ReachParams& params) {
  ReachSummary s;
  s.robot = robot;
  s.params = params;
  s.point_H = p_H;
  s.nearest = nearestReachable(robot.legs[0].leg, p_H, params.sigma_min_m);
  return s;
}

ReachSummary envelopeSummary(const RobotParams& robot, bool is_robot, const ReachParams& params,
                             const std::string& steps_csv) {
  ReachSummary s;
  s.robot = robot;
  s.is_robot = is_robot;
  s.params = params;
  s.envelope = reachEnvelope(robot, params, &s.per_leg);
  if (!steps_csv.empty())
    s.checked = checkSteps(robot, params, loadStepsCsv(steps_csv, &s.step_lines));
  return s;
}

void writeReachFiles(const std::string& dir, const ReachSummary& summary) {
  if (!summary.nearest) {
    io::writeFileAtomic(io::joinPath(dir, "reach.csv"), envelopeCsv(summary.envelope, summary.robot));
    if (summary.checked)
      io::writeFileAtomic(io::joinPath(dir, "check.csv"),
                          stepCheckCsv(*summary.checked, summary.step_lines, summary.robot));
  }
  io::writeFileAtomic(io::joinPath(dir, "reach.json"), summary.toJson().dump(2) + "\n");
}

}  // namespace quadtrack::verify
