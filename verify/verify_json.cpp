#include "quadtrack/verify/verify_json.hpp"

#include <cmath>
#include <optional>
#include <sstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/csv_writer.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::verify {

namespace {

using nlohmann::json;
using outputs::field;
using outputs::object;

std::string legName(const RobotParams& robot, int leg) {
  return robot.legs[static_cast<std::size_t>(leg)].name;
}

template <typename Archive>
void describeState(Archive& a, const LyapunovState& s) {
  a(field("q", s.q_rad).unit("rad"));
  a(field("target", s.p_d_H).unit("m").doc("p_d, hip frame"));
  a(field("target_velocity", s.pdot_d_H).unit("m/s").doc("the target's velocity over the step"));
  a(field("e", s.e_H).unit("m").doc("p_d - FK(q)"));
  a(field("V_before", s.V_before));
  a(field("V_after", s.V_after));
  a(field("ratio", s.ratio).finiteOrNull().doc("V_after / V_before"));
  a(field("q_next", s.q_next_rad).unit("rad"));
  a(field("e_next", s.e_next_H).unit("m").doc("p_d + dt pdot_d - FK(q_next)"));
  a(field("vdot_continuous", s.vdot).doc("the continuous law's dV/dt at the state (no clamp)"));
  a(field("sigma_min", s.sigma_min_m).unit("m/rad").doc("sigma_min(J(q))"));
  a(field("damping", s.lambda_m).unit("m/rad").doc("damping at q"));
  a(field("clamped", s.clamped).doc("the step clamped a joint"));
  a(field("speed_limited", s.speed_limited).doc("the command at q was scaled to the speed limit"));
  a(field("cause", s.cause));
  a(field("found_by", s.found_by));
}

template <typename Archive>
void describeEnvelope(Archive& a, const ReachEnvelope& envelope, const std::vector<ReachEnvelope>& per_leg,
                      const RobotParams& robot, const ReachParams& params) {
  const bool several = robot.legs.size() > 1;
  a(outputs::list("envelope", envelope.directions, [&](auto& e, const DirectionReach& d) {
    e(field("beta", d.beta_rad).unit("rad"));
    e(field("r_max", d.r_max_m).finiteOrNull().unit("m").doc("null when the solve failed"));
    e(field("status", d.solve.status).doc("Ipopt's"));
    e(field("iterations", d.solve.iterations));
    e(field("warm_start", d.warm_started));
    e(field("leg", outputs::nameAt(robot.legs, d.leg)).when(several).doc("a robot's: the leg that limits this direction"));
  }));
  a(field("min_r_max", envelope.min_r_max_m).finiteOrNull().unit("m").doc("over the solved directions"));
  a(field("argmin_beta", envelope.argmin_beta_rad).finiteOrNull().unit("rad"));
  const double per_direction =
      envelope.directions.empty()
          ? 0.0
          : static_cast<double>(envelope.iterations) /
                static_cast<double>(envelope.directions.size() * robot.legs.size());
  a(object("solver", [&](auto& o) {
    o(field("name", std::string("ipopt")).choices({"ipopt"}));
    o(field("iterations", envelope.iterations).doc("all directions and legs"));
    o(field("failures", envelope.failures).doc("directions without a usable solve"));
    o(field("iterations_per_direction", per_direction));
    o(field("warm_start", params.warm_start));
    o(field("segment_samples", params.segment_samples));
  }));
  a(field("sigma_min", params.sigma_min_m).unit("m/rad"));
  struct Leg {
    const RobotLeg* leg = nullptr;
    const ReachEnvelope* envelope = nullptr;
  };
  std::vector<Leg> legs;
  for (std::size_t i = 0; i < robot.legs.size() && i < per_leg.size(); ++i) legs.push_back({&robot.legs[i], &per_leg[i]});
  a(outputs::list("legs", legs, [](auto& o, const Leg& l) {
     static const RobotLeg none_leg;
     static const ReachEnvelope none_envelope;
     const RobotLeg& leg = l.leg != nullptr ? *l.leg : none_leg;
     const ReachEnvelope& e = l.envelope != nullptr ? *l.envelope : none_envelope;
     o(field("name", leg.name));
     o(field("hip_position", leg.p_BH_m).unit("m").doc("body frame"));
     o(field("hip_yaw", leg.yaw_rad).unit("rad"));
     o(field("foot_home_body", hipToBody(leg, footPosition(leg.leg, leg.leg.home_rad))).unit("m"));
     o(field("min_r_max", e.min_r_max_m).finiteOrNull().unit("m"));
     o(field("argmin_beta", e.argmin_beta_rad).finiteOrNull().unit("rad"));
     o(field("failures", e.failures));
   }).when(several).items(2, static_cast<long long>(kMaxHips)).doc("a robot's legs, each with its own envelope"));
}

template <typename Archive>
void describeNearest(Archive& a, const NearestPoint& p) {
  a(field("reachable", p.reachable));
  a(field("q", p.q_rad).when(p.reachable).unit("rad").doc("only when reachable"));
  a(field("q_nearest", p.q_rad).unit("rad"));
  a(field("nearest", p.nearest_H).unit("m").doc("FK(q), hip frame"));
  a(field("distance", p.distance_m).unit("m"));
  a(field("sigma_min", p.sigma_min_m).unit("m/rad").doc("sigma_min(J(q))"));
  a(object("solver", [&](auto& o) {
    o(field("name", std::string("ipopt")).choices({"ipopt"}));
    o(field("starts", p.starts));
    o(field("failures", p.failures));
    o(field("iterations", p.iterations));
  }));
}

template <typename Archive>
void describeStepCheck(Archive& a, const StepCheckResult& check, const std::vector<int>& lines,
                       const RobotParams& robot, double min_r_max_m) {
  a(field("steps", check.steps.size()));
  a(field("violations", check.violations));
  a(field("failures", check.failures).doc("steps whose r_max could not be computed"));
  a(outputs::maybe("worst", check.worst, [&](auto& w, int index) {
     // (The schema is made from a report without steps.)
     const std::size_t worst = static_cast<std::size_t>(index);
     const StepCheck s = worst < check.steps.size() ? check.steps[worst] : StepCheck{};
     w(field("index", index));
     w(field("line", worst < lines.size() ? lines[worst] : 0).doc("of the steps file"));
     w(field("r", s.r_m).unit("m"));
     w(field("beta", s.beta_rad).unit("rad"));
     w(field("r_max", s.r_max_m).finiteOrNull().unit("m"));
     w(field("margin", s.margin_m).finiteOrNull().unit("m"));
     w(field("violation", s.violation));
     w(field("status", s.status));
     w(field("leg", outputs::nameAt(robot.legs, s.leg)));
   }).doc("the step with the smallest margin (a failure first); null without steps"));
  a(object("solver", [&](auto& o) {
    o(field("name", std::string("ipopt")).choices({"ipopt"}));
    o(field("iterations", check.iterations));
  }));
  a(field("min_r_max", min_r_max_m).finiteOrNull().unit("m").doc("of the envelope"));
}

template <typename Archive>
void describeLyapunov(Archive& a, const LyapunovReport& r, const std::optional<MaxDtResult>& max_dt,
                      const ControllerParams& params, const LyapunovRegion& region) {
  const auto state = [](auto& o, const LyapunovState& s) { describeState(o, s); };
  const std::optional<LyapunovState> counterexample = r.holds ? std::nullopt : r.worst;
  a(field("verdict", std::string(r.holds ? "holds" : "violated")).choices({"holds", "violated"}));
  a(field("worst_decrease_ratio", r.worst_ratio).finiteOrNull().doc("largest V_after / V_before found"));
  a(outputs::maybe("counterexample", counterexample, state).doc("null when it holds"));
  a(object("checked", [&](auto& c) {
    c(field("samples", r.samples));
    c(field("starts", r.starts));
  }));
  a(field("max_dt", max_dt ? max_dt->max_dt_s : std::nullopt).unit("s").doc("null: not searched, or violated at every dt tried"));
  a(outputs::maybe("worst_state", r.worst, state));
  a(object("sampling", [&](auto& o) {
    o(field("worst_ratio", r.sampling_worst_ratio));
    o(field("violations", r.sampling_violations));
    o(field("violations_by_cause", r.violations_by_cause));
    o(field("excluded", r.excluded).doc("sampled states left out (exclude_clamped)"));
    o(field("continuous_worst_rate", r.continuous_worst_rate).finiteOrNull());
  }));
  a(object("optimisation", [&](auto& o) {
    o(field("method", std::string("nlopt_cobyla")).choices({"nlopt_cobyla"}));
    o(field("worst_ratio", r.optimisation_worst_ratio));
    o(field("failures", r.optimisation_failures));
    o(field("probes", r.probes));
    o(field("probe_worst_ratio", r.probe_worst_ratio));
  }));
  a(object("region", [&](auto& o) {
    o(field("radius", region.radius_m).unit("m"));
    o(field("sigma_min", region.sigma_min_m).unit("m/rad"));
    o(field("exclude_clamped", region.exclude_clamped));
    o(field("target_speed", region.target_speed_m_s).nonNegative().unit("m/s"));
    o(field("error_min", region.error_min_m.value_or(0.0)).nonNegative().unit("m"));
  }));
  a(object("controller", [&](auto& o) {
    o(field("dt", params.dt_s).unit("s"));
    o(field("integrator", params.integrator));
    o(field("max_joint_speed", params.max_joint_speed_rad_s).finiteOrNull().unit("rad/s"));
  }));
  a(outputs::maybe("max_dt_search", max_dt, [&](auto& m, const MaxDtResult& d) {
     m(field("runs", d.runs));
     m(field("violated_dt", d.violated_dt_s).finiteOrNull().unit("s"));
     m(outputs::maybe("violation", d.violation, state));
     m(field("note", d.note));
   }).doc("--find-max-dt only"));
}

template <typename Archive>
void describeDescent(Archive& a, const DescentReport& r, const Scenario& scenario) {
  a(field("status", r.plan.status));
  a(field("iterations", r.plan.iterations));
  a(field("decreasing", r.violations == 0));
  a(field("violations", r.violations).doc("steps with U(p_i+1) >= U(p_i)"));
  a(outputs::maybe("first_violation", r.first_violation, [&](auto& f, int iteration) {
     f(field("iteration", iteration));
     f(field("U_before", r.first_U_before));
     f(field("U_after", r.first_U_after).finiteOrNull().doc("null in an obstacle"));
   }));
  a(field("max_increase", r.max_increase).finiteOrNull().doc("largest U(p_i+1) - U(p_i)"));
  a(field("alpha", scenario.planner.alpha));
  a(field("max_step", scenario.planner.max_step_m).unit("m"));
  a(field("alpha_max", r.alpha_max).finiteOrNull().doc("null: every iterate descends whatever alpha"));
  a(field("alpha_max_iteration", r.alpha_max_iteration));
  a(field("alpha_max_unshortened", r.alpha_max_unshortened).finiteOrNull());
  a(field("alpha_max_unshortened_iteration", r.alpha_max_unshortened_iteration));
}
}  // namespace

json envelopeJson(const ReachEnvelope& envelope, const std::vector<ReachEnvelope>& per_leg,
                  const RobotParams& robot, const ReachParams& params) {
  return io::outputJson([&](auto& a) { describeEnvelope(a, envelope, per_leg, robot, params); });
}

json nearestJson(const NearestPoint& p) {
  return io::outputJson([&](auto& a) { describeNearest(a, p); });
}

json stepCheckJson(const StepCheckResult& check, const std::vector<int>& lines, const RobotParams& robot,
                   double min_r_max_m) {
  return io::outputJson([&](auto& a) { describeStepCheck(a, check, lines, robot, min_r_max_m); });
}

json lyapunovJson(const LyapunovReport& r, const std::optional<MaxDtResult>& max_dt,
                  const ControllerParams& params, const LyapunovRegion& region) {
  return io::outputJson([&](auto& a) { describeLyapunov(a, r, max_dt, params, region); });
}

json descentJson(const DescentReport& r, const Scenario& scenario) {
  return io::outputJson([&](auto& a) { describeDescent(a, r, scenario); });
}

namespace {

std::vector<io::OutputFormat> reachFormats() {
  using io::OutputSchema;
  return {
      {"reach", "quadtrack reach --json / reach.json",
       "The crab-step reach envelope r_max(beta) of a leg or robot (docs/commands/verify.md).",
       [] {
         const ReachEnvelope envelope;
         const std::vector<ReachEnvelope> per_leg;
         const RobotParams robot;
         const ReachParams params;
         return OutputSchema::described(
             [&](OutputSchema& a) { describeEnvelope(a, envelope, per_leg, robot, params); });
       }},
      {"reach-point", "quadtrack reach --point --json",
       "The nearest reachable point to a foot position (docs/commands/verify.md); q only when reachable.",
       [] {
         const NearestPoint p;
         return OutputSchema::described([&](OutputSchema& a) { describeNearest(a, p); });
       }},
      {"reach-check", "quadtrack reach --check --json",
       "Every crab step of a steps.csv against r_max at its direction (docs/commands/verify.md).",
       [] {
         const StepCheckResult check;
         const std::vector<int> lines;
         const RobotParams robot;
         return OutputSchema::described([&](OutputSchema& a) { describeStepCheck(a, check, lines, robot, 0.0); });
       }},
      {"verify-lyapunov", "quadtrack verify lyapunov --json",
       "One-step Lyapunov decrease of the implemented controller over a region of states "
       "(docs/commands/verify.md, docs/verification.md).",
       [] {
         const LyapunovReport r;
         const std::optional<MaxDtResult> max_dt;
         const ControllerParams params;
         const LyapunovRegion region;
         return OutputSchema::described([&](OutputSchema& a) { describeLyapunov(a, r, max_dt, params, region); });
       }},
      {"verify-descent", "quadtrack verify descent --json",
       "Descent of U along the planner's iterates and the largest step gain that keeps it "
       "(docs/commands/verify.md).",
       [] {
         const DescentReport r;
         const Scenario scenario;
         return OutputSchema::described([&](OutputSchema& a) { describeDescent(a, r, scenario); });
       }},
  };
}

}  // namespace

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

template <typename Archive>
void describeClaim(Archive& a, const ControllerParams& controller, const CertifyRegion& region) {
  a(field("statement", claimStatement(controller, region)).doc("the claim in words"));
  a(field("dt", controller.dt_s).positive().unit("s"));
  a(field("integrator", controller.integrator));
  a(field("K", controller.K).unit("1/s"));
  a(field("radius", region.radius_m).positive().unit("m"));
  a(field("sigma_min", region.sigma_min_m).nonNegative().unit("m/rad"));
  a(field("margin", region.margin).nonNegative().below(1));
  a(field("exclude_clamped", region.exclude_clamped));
  a(field("target_speed", region.target_speed_m_s).nonNegative().unit("m/s"));
  a(field("error_min", region.error_min_m.value_or(0.0)).nonNegative().unit("m"));
}

template <typename Archive>
void describeCertify(Archive& a, const CertifyReport& r, const ControllerParams& controller,
                     const CertifyRegion& region, const std::optional<CertifiedMaxDt>& max_dt) {
  using Three = std::array<double, 3>;
  using Two = std::array<double, 2>;
  a(field("verdict", r.verdict));
  a(object("claim", [&](auto& c) { describeClaim(c, controller, region); }));
  a(object("boxes", [&](auto& b) {
    b(field("proved", r.proved).nonNegative());
    b(field("undecided", r.undecided).nonNegative());
    b(field("total", r.total).nonNegative().doc("boxes enclosed"));
    b(field("excluded", r.excluded).nonNegative());
    b(outputs::list("undecided_boxes", r.undecided_boxes, [](auto& u, const UndecidedBox& box) {
       u(field("q_lo", Three{box.lo[0], box.lo[1], box.lo[2]}).unit("rad"));
       u(field("q_hi", Three{box.hi[0], box.hi[1], box.hi[2]}).unit("rad"));
       u(field("face", box.face).in(0, 5).doc("error direction e / |e|_inf on face (axis face/2, sign + for even)"));
       u(field("c_lo", Two{box.lo[3], box.lo[4]}));
       u(field("c_hi", Two{box.hi[3], box.hi[4]}));
       u(field("e_inf", Two{box.lo[5], box.hi[5]}).unit("m"));
       u(field("u_lo", Three{box.lo[6], box.lo[7], box.lo[8]}).doc("v / target_speed"));
       u(field("u_hi", Three{box.hi[6], box.hi[7], box.hi[8]}));
       u(field("reason", box.reason));
     }).items(0, static_cast<long long>(CertifyReport::kMaxListed)).doc("the first undecided leaves"));
  }));
  a(field("proved_volume_fraction", r.proved_volume_fraction).in(0, 1));
  a(field("worst_proved_bound", r.worst_proved_bound)
        .nullUnless(r.proved > 0)
        .doc("max over proved leaves of the bound on V_after/V_before; null without one"));
  a(outputs::maybe("counterexample", r.counterexample, [](auto& c, const Counterexample& x) {
    describeState(c, x.state);
    c(field("ratio_lower_bound", x.ratio_lower_bound).finiteOrNull().doc("the enclosure's lower bound of V_after / V_before"));
    c(field("note", x.enclosure_note).when(!x.enclosure_note.empty()).doc("why the enclosure has no bound"));
  }));
  a(field("certified_max_dt", max_dt ? max_dt->certified_max_dt_s : std::nullopt).unit("s"));
  a(field("falsified_max_dt", max_dt ? max_dt->falsified_max_dt_s : std::nullopt).unit("s"));
  a(field("time", r.time_s).nonNegative().unit("s"));
  a(field("rotation_symmetry", r.rotation_symmetry)
        .when(r.rotation_symmetry)
        .only(true)
        .doc("present when --rotation-symmetry proved the claim at one first-joint reading "
             "(docs/verification.md, Rotational symmetry)"));
  a(field("mirror_symmetry", r.mirror_symmetry)
        .when(r.mirror_symmetry)
        .only(true)
        .doc("present when --mirror-symmetry proved the claim on theta3 >= 0 and e_y >= 0 "
             "(docs/verification.md, Mirror symmetry)"));
}

template <typename Archive>
void describeCertificateCheck(Archive& a, const CertificateCheck& check, const ControllerParams& controller) {
  ControllerParams at = controller;
  at.dt_s = check.dt_s;
  a(field("valid", true).only(true).doc("an invalid certificate is bad input (exit 2)"));
  a(field("leaves", check.leaves).atLeast(1));
  a(field("proved", check.proved).atLeast(1));
  a(field("excluded", check.excluded).nonNegative());
  a(field("worst_bound", check.worst_bound));
  a(object("claim", [&](auto& c) { describeClaim(c, at, check.region); }));
  a(field("rotation_symmetry", check.rotation_symmetry)
        .when(check.rotation_symmetry)
        .only(true)
        .doc("present when the certificate's boxes hold the first joint at one reading "
             "(docs/verification.md, Rotational symmetry)"));
  a(field("mirror_symmetry", check.mirror_symmetry)
        .when(check.mirror_symmetry)
        .only(true)
        .doc("present when the certificate's boxes cover theta3 >= 0 and e_y >= 0 only "
             "(docs/verification.md, Mirror symmetry)"));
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
  return io::outputJson([&](auto& a) { describeCertify(a, r, controller, region, max_dt); });
}

json certificateCheckJson(const CertificateCheck& check, const ControllerParams& controller) {
  return io::outputJson([&](auto& a) { describeCertificateCheck(a, check, controller); });
}

namespace {

std::vector<io::OutputFormat> certifyFormats() {
  using io::OutputSchema;
  return {
      {"verify-certify", "quadtrack verify lyapunov --certify --json",
       "The certified (or refuted, or undecided) Lyapunov decrease of one controller step over a "
       "region of states (docs/verification.md, docs/commands/verify.md).",
       [] {
         const CertifyReport r;
         const ControllerParams controller;
         const CertifyRegion region;
         const std::optional<CertifiedMaxDt> max_dt;
         return OutputSchema::described([&](OutputSchema& a) { describeCertify(a, r, controller, region, max_dt); });
       }},
      {"verify-check-certificate", "quadtrack verify check-certificate --json",
       "A Lyapunov certificate re-checked with an independent enclosure (docs/commands/verify.md). An "
       "invalid certificate is bad input (exit 2), not a JSON result.",
       [] {
         const CertificateCheck check;
         const ControllerParams controller;
         return OutputSchema::described([&](OutputSchema& a) { describeCertificateCheck(a, check, controller); });
       }},
  };
}

}  // namespace

std::vector<io::OutputFormat> outputFormats() {
  std::vector<io::OutputFormat> out = reachFormats();
  for (io::OutputFormat& f : certifyFormats()) out.push_back(std::move(f));
  return out;
}

}  // namespace quadtrack::verify
