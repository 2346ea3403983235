#include "quadtrack/verify/verify_json.hpp"

#include <cmath>
#include <sstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/csv_writer.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::verify {

namespace {

using io::finiteOrNull;
using io::jsonArray;
using nlohmann::json;

json directionJson(const DirectionReach& d, const RobotParams& robot) {
  json j;
  j["beta"] = d.beta_rad;
  j["r_max"] = finiteOrNull(d.r_max_m);
  j["status"] = d.solve.status;
  j["iterations"] = d.solve.iterations;
  j["warm_start"] = d.warm_started;
  if (robot.legs.size() > 1) j["leg"] = robot.legs[static_cast<std::size_t>(d.leg)].name;
  return j;
}

json stateJson(const LyapunovState& s) {
  json j;
  j["q"] = jsonArray(s.q_rad);
  j["target"] = jsonArray(s.p_d_H);
  j["target_velocity"] = jsonArray(s.pdot_d_H);
  j["e"] = jsonArray(s.e_H);
  j["V_before"] = s.V_before;
  j["V_after"] = s.V_after;
  j["ratio"] = finiteOrNull(s.ratio);
  j["q_next"] = jsonArray(s.q_next_rad);
  j["e_next"] = jsonArray(s.e_next_H);
  j["vdot_continuous"] = s.vdot;
  j["sigma_min"] = s.sigma_min_m;
  j["damping"] = s.lambda_m;
  j["clamped"] = s.clamped;
  j["speed_limited"] = s.speed_limited;
  j["cause"] = causeName(s.cause);
  j["found_by"] = fields::nameOf(s.found_by);
  return j;
}

std::string legName(const RobotParams& robot, int leg) {
  return robot.legs[static_cast<std::size_t>(leg)].name;
}

}  // namespace

json envelopeJson(const ReachEnvelope& envelope, const std::vector<ReachEnvelope>& per_leg,
                  const RobotParams& robot, const ReachParams& params) {
  json j;
  json entries = json::array();
  for (const DirectionReach& d : envelope.directions) entries.push_back(directionJson(d, robot));
  j["envelope"] = entries;
  j["min_r_max"] = finiteOrNull(envelope.min_r_max_m);
  j["argmin_beta"] = finiteOrNull(envelope.argmin_beta_rad);
  json solver;
  solver["name"] = "ipopt";
  solver["iterations"] = envelope.iterations;
  solver["failures"] = envelope.failures;
  solver["iterations_per_direction"] =
      envelope.directions.empty()
          ? 0.0
          : static_cast<double>(envelope.iterations) /
                static_cast<double>(envelope.directions.size() * robot.legs.size());
  solver["warm_start"] = params.warm_start;
  solver["segment_samples"] = params.segment_samples;
  j["solver"] = solver;
  j["sigma_min"] = params.sigma_min_m;
  if (robot.legs.size() > 1) {
    json legs = json::array();
    for (std::size_t i = 0; i < robot.legs.size(); ++i) {
      const RobotLeg& leg = robot.legs[i];
      json l;
      l["name"] = leg.name;
      l["hip_position"] = jsonArray(leg.p_BH_m);
      l["hip_yaw"] = leg.yaw_rad;
      l["foot_home_body"] = jsonArray(hipToBody(leg, footPosition(leg.leg, leg.leg.home_rad)));
      l["min_r_max"] = finiteOrNull(per_leg[i].min_r_max_m);
      l["argmin_beta"] = finiteOrNull(per_leg[i].argmin_beta_rad);
      l["failures"] = per_leg[i].failures;
      legs.push_back(l);
    }
    j["legs"] = legs;
  }
  return j;
}

json nearestJson(const NearestPoint& p) {
  json j;
  j["reachable"] = p.reachable;
  if (p.reachable) j["q"] = jsonArray(p.q_rad);
  j["q_nearest"] = jsonArray(p.q_rad);
  j["nearest"] = jsonArray(p.nearest_H);
  j["distance"] = p.distance_m;
  j["sigma_min"] = p.sigma_min_m;
  j["solver"] = {{"name", "ipopt"},
                 {"starts", p.starts},
                 {"failures", p.failures},
                 {"iterations", p.iterations}};
  return j;
}

json stepCheckJson(const StepCheckResult& check, const std::vector<int>& lines,
                   const RobotParams& robot) {
  json j;
  j["steps"] = check.steps.size();
  j["violations"] = check.violations;
  j["failures"] = check.failures;
  if (check.worst >= 0) {
    const StepCheck& s = check.steps[static_cast<std::size_t>(check.worst)];
    json w;
    w["index"] = check.worst;
    w["line"] = lines[static_cast<std::size_t>(check.worst)];
    w["r"] = s.r_m;
    w["beta"] = s.beta_rad;
    w["r_max"] = finiteOrNull(s.r_max_m);
    w["margin"] = finiteOrNull(s.margin_m);
    w["violation"] = s.violation;
    w["status"] = s.status;
    w["leg"] = legName(robot, s.leg);
    j["worst"] = w;
  } else {
    j["worst"] = nullptr;
  }
  j["solver"] = {{"name", "ipopt"}, {"iterations", check.iterations}};
  return j;
}

json lyapunovJson(const LyapunovReport& r, const std::optional<MaxDtResult>& max_dt,
                  const ControllerParams& params, const LyapunovRegion& region) {
  json j;
  j["verdict"] = r.holds ? "holds" : "violated";
  j["worst_decrease_ratio"] = finiteOrNull(r.worst_ratio);
  j["counterexample"] = (!r.holds && r.worst) ? stateJson(*r.worst) : json(nullptr);
  j["checked"] = {{"samples", r.samples}, {"starts", r.starts}};
  j["max_dt"] = (max_dt && max_dt->max_dt_s) ? json(*max_dt->max_dt_s) : json(nullptr);
  j["worst_state"] = r.worst ? stateJson(*r.worst) : json(nullptr);
  json by_cause;
  for (const auto& cause : kDecreaseCauseNames) by_cause[cause.name] = r.violations_by_cause[cause.value];
  j["sampling"] = {{"worst_ratio", r.sampling_worst_ratio},
                   {"violations", r.sampling_violations},
                   {"violations_by_cause", by_cause},
                   {"excluded", r.excluded},
                   {"continuous_worst_rate", finiteOrNull(r.continuous_worst_rate)}};
  j["optimisation"] = {{"method", "nlopt_cobyla"},
                       {"worst_ratio", r.optimisation_worst_ratio},
                       {"failures", r.optimisation_failures},
                       {"probes", r.probes},
                       {"probe_worst_ratio", r.probe_worst_ratio}};
  j["region"] = {{"radius", region.radius_m},
                 {"sigma_min", region.sigma_min_m},
                 {"exclude_clamped", region.exclude_clamped},
                 {"target_speed", region.target_speed_m_s},
                 {"error_min", region.error_min_m.value_or(0.0)}};
  j["controller"] = {{"dt", params.dt_s},
                     {"integrator", integratorName(params.integrator)},
                     {"max_joint_speed", finiteOrNull(params.max_joint_speed_rad_s)}};
  if (max_dt) {
    json m;
    m["runs"] = max_dt->runs;
    m["violated_dt"] = finiteOrNull(max_dt->violated_dt_s);
    m["violation"] = max_dt->violation ? stateJson(*max_dt->violation) : json(nullptr);
    m["note"] = max_dt->note;
    j["max_dt_search"] = m;
  } else {
    j["max_dt_search"] = nullptr;
  }
  return j;
}

json descentJson(const DescentReport& r, const Scenario& scenario) {
  json j;
  j["status"] = statusName(r.plan.status);
  j["iterations"] = r.plan.iterations;
  j["decreasing"] = r.violations == 0;
  j["violations"] = r.violations;
  if (r.first_violation >= 0) {
    j["first_violation"] = {{"iteration", r.first_violation},
                            {"U_before", r.first_U_before},
                            {"U_after", finiteOrNull(r.first_U_after)}};
  } else {
    j["first_violation"] = nullptr;
  }
  j["max_increase"] = finiteOrNull(r.max_increase);
  j["alpha"] = scenario.planner.alpha;
  j["max_step"] = scenario.planner.max_step_m;
  const auto index = [](int i) { return i >= 0 ? json(i) : json(nullptr); };
  j["alpha_max"] = finiteOrNull(r.alpha_max);
  j["alpha_max_iteration"] =
      std::isfinite(r.alpha_max) ? index(r.alpha_max_iteration) : json(nullptr);
  j["alpha_max_unshortened"] = finiteOrNull(r.alpha_max_unshortened);
  j["alpha_max_unshortened_iteration"] = std::isfinite(r.alpha_max_unshortened)
                                             ? index(r.alpha_max_unshortened_iteration)
                                             : json(nullptr);
  return j;
}

std::string envelopeCsv(const ReachEnvelope& envelope, const RobotParams& robot) {
  io::CsvWriter csv({"beta", "r_max", "leg", "iterations", "warm_start", "status"});
  for (const DirectionReach& d : envelope.directions) {
    csv.exact(d.beta_rad);
    if (d.solve.usable)
      csv.exact(d.r_max_m);
    else
      csv.none();  // the solve failed: no r_max
    csv.text(legName(robot, d.leg)).integer(d.solve.iterations).integer(d.warm_started ? 1 : 0);
    csv.text(d.solve.status).endRow();
  }
  return csv.take();
}

std::string stepCheckCsv(const StepCheckResult& check, const std::vector<int>& lines,
                         const RobotParams& robot) {
  io::CsvWriter csv({"step", "line", "r", "beta", "r_max", "margin", "violation", "leg", "status"});
  for (std::size_t i = 0; i < check.steps.size(); ++i) {
    const StepCheck& s = check.steps[i];
    csv.integer(static_cast<long long>(i)).integer(lines[i]).exact(s.r_m).exact(s.beta_rad);
    if (std::isfinite(s.r_max_m))
      csv.exact(s.r_max_m).exact(s.margin_m);
    else
      csv.none().none();  // the solve failed: no r_max, no margin
    csv.integer(s.violation ? 1 : 0).text(legName(robot, s.leg)).text(s.status).endRow();
  }
  return csv.take();
}

namespace {

json claimJson(const ControllerParams& controller, const CertifyRegion& region) {
  json K = json::array();
  for (int i = 0; i < 3; ++i) K.push_back(jsonArray(Eigen::Vector3d(controller.K.row(i).transpose())));
  json j;
  j["statement"] = claimStatement(controller, region);
  j["dt"] = controller.dt_s;
  j["integrator"] = integratorName(controller.integrator);
  j["K"] = K;
  j["radius"] = region.radius_m;
  j["sigma_min"] = region.sigma_min_m;
  j["margin"] = region.margin;
  j["exclude_clamped"] = region.exclude_clamped;
  j["target_speed"] = region.target_speed_m_s;
  j["error_min"] = region.error_min_m.value_or(0.0);
  return j;
}

}  // namespace

std::string claimStatement(const ControllerParams& controller, const CertifyRegion& region) {
  std::ostringstream s;
  const double error_min = region.error_min_m.value_or(0.0);
  const bool moving = region.target_speed_m_s > 0.0;
  s << "for every q within the joint limits with sigma_min(J(q)) >= " << formatNumber(region.sigma_min_m)
    << " m/rad and every e with "
    << (error_min > 0.0 ? formatNumber(error_min) + " m <=" : std::string("0 <")) << " |e| <= "
    << formatNumber(region.radius_m) << " m (target FK(q) + e, "
    << (moving ? "moving at a constant velocity v, |v| <= " + formatNumber(region.target_speed_m_s) +
                     " m/s, during the step"
               : std::string("held fixed"))
    << "), one " << integratorName(controller.integrator)
    << " step of dt = " << formatNumber(controller.dt_s) << " s of the implemented controller "
    << (region.exclude_clamped ? "that stays within the joint limits " : "(joints clamped) ")
    << "gives V(e_k+1) <= " << formatNumber(1.0 - region.margin) << " V(e_k)"
    << (moving ? ", e_k+1 = FK(q) + e + dt v - FK(q_k+1)" : "");
  return s.str();
}

json certifyJson(const CertifyReport& r, const ControllerParams& controller,
                 const CertifyRegion& region, const std::optional<CertifiedMaxDt>& max_dt) {
  json j;
  j["verdict"] = verdictName(r.verdict);
  j["claim"] = claimJson(controller, region);
  json undecided = json::array();
  for (const UndecidedBox& b : r.undecided_boxes) {
    json box;
    box["q_lo"] = json::array({b.lo[0], b.lo[1], b.lo[2]});
    box["q_hi"] = json::array({b.hi[0], b.hi[1], b.hi[2]});
    box["face"] = b.face;
    box["c_lo"] = json::array({b.lo[3], b.lo[4]});
    box["c_hi"] = json::array({b.hi[3], b.hi[4]});
    box["e_inf"] = json::array({b.lo[5], b.hi[5]});
    box["u_lo"] = json::array({b.lo[6], b.lo[7], b.lo[8]});
    box["u_hi"] = json::array({b.hi[6], b.hi[7], b.hi[8]});
    box["reason"] = fields::nameOf(b.reason);
    undecided.push_back(box);
  }
  j["boxes"] = {{"proved", r.proved},
                {"undecided", r.undecided},
                {"total", r.total},
                {"excluded", r.excluded},
                {"undecided_boxes", undecided}};
  j["proved_volume_fraction"] = r.proved_volume_fraction;
  j["worst_proved_bound"] = r.proved > 0 ? json(r.worst_proved_bound) : json(nullptr);
  if (r.counterexample) {
    json c = stateJson(r.counterexample->state);
    c["ratio_lower_bound"] = finiteOrNull(r.counterexample->ratio_lower_bound);
    if (!r.counterexample->enclosure_note.empty()) c["note"] = r.counterexample->enclosure_note;
    j["counterexample"] = c;
  } else {
    j["counterexample"] = nullptr;
  }
  j["certified_max_dt"] = max_dt && max_dt->certified_max_dt_s ? json(*max_dt->certified_max_dt_s) : json(nullptr);
  j["falsified_max_dt"] = max_dt && max_dt->falsified_max_dt_s ? json(*max_dt->falsified_max_dt_s) : json(nullptr);
  j["time"] = r.time_s;
  if (r.rotation_symmetry) j["rotation_symmetry"] = true;  // only when used: the first format's keys else
  return j;
}

json certificateCheckJson(const CertificateCheck& check, const ControllerParams& controller) {
  ControllerParams at = controller;
  at.dt_s = check.dt_s;
  json j = {{"valid", true},
            {"leaves", check.leaves},
            {"proved", check.proved},
            {"excluded", check.excluded},
            {"worst_bound", check.worst_bound},
            {"claim", claimJson(at, check.region)}};
  if (check.rotation_symmetry) j["rotation_symmetry"] = true;  // only when the certificate says so
  return j;
}

}  // namespace quadtrack::verify
