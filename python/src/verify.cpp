// quadtrack.verify: the reach envelope, the Lyapunov-decrease falsifier, the
// interval certifier and its independent checker.

#include <fstream>
#include <sstream>

#include "python/src/common.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/verify/certify.hpp"
#include "quadtrack/verify/lyapunov.hpp"
#include "quadtrack/verify/reach.hpp"
#include "quadtrack/verify/verify_json.hpp"

namespace quadtrack::python {

namespace {

// The settings' keys (their descriptions') are the keyword arguments below.
const KeyMap kLyapunovKeys = {};

struct LyapunovData {
  verify::LyapunovReport report;
  std::optional<verify::MaxDtResult> max_dt;
  ControllerParams controller;
  verify::LyapunovRegion region;
};

struct CertifyData {
  verify::CertifyReport report;
  std::optional<verify::CertifiedMaxDt> max_dt;
  ControllerParams controller;
  verify::CertifyRegion region;
};

struct ReachData {
  verify::ReachEnvelope envelope;
  std::vector<verify::ReachEnvelope> per_leg;
  RobotParams robot;
  verify::ReachParams params;
};

struct CheckData {
  verify::CertificateCheck check;
  ControllerParams controller;
};

io::LegConfig atDt(io::LegConfig leg, std::optional<double> dt) {
  if (dt) {
    leg.controller.dt_s = *dt;
    // The dt field's domain checks it; the message names the keyword.
    withKeys(controllerKeywords(), [&] { fields::validate(leg.controller, kControllerSection); });
  }
  return leg;
}

py::dict stateDict(const verify::LyapunovState& s) {
  py::dict d;
  d["q"] = s.q_rad;
  d["p_d"] = s.p_d_H;
  d["e"] = s.e_H;
  d["q_next"] = s.q_next_rad;
  d["e_next"] = s.e_next_H;
  d["V_before"] = s.V_before;
  d["V_after"] = s.V_after;
  d["ratio"] = s.ratio;
  d["vdot"] = s.vdot;
  d["sigma_min"] = s.sigma_min_m;
  d["lambda"] = s.lambda_m;
  d["clamped"] = s.clamped;
  d["speed_limited"] = s.speed_limited;
  d["cause"] = verify::causeName(s.cause);
  return d;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::InputError(path, "cannot read the certificate file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

void bindVerify(py::module_& m) {
  bindResult<LyapunovData>(m, "LyapunovResult",
                           "What `quadtrack verify lyapunov --json` prints, as attributes "
                           "(verdict, worst_decrease_ratio, counterexample, ...).");
  m.def(
      "lyapunov",
      [](const io::LegConfig& leg, double radius, double sigma_min, bool exclude_clamped,
         double target_speed, std::optional<double> error_min, long samples, int starts,
         std::uint64_t seed, int jobs, std::optional<double> dt, bool find_max_dt) {
        const io::LegConfig config = atDt(leg, dt);
        Result<LyapunovData> r;
        r.value.controller = config.controller;
        r.value.region.radius_m = radius;
        r.value.region.sigma_min_m = sigma_min;
        r.value.region.exclude_clamped = exclude_clamped;
        r.value.region.target_speed_m_s = target_speed;
        r.value.region.error_min_m = error_min;
        verify::LyapunovSearch search;
        search.samples = samples;
        search.starts = starts;
        search.seed = seed;
        search.jobs = jobs;
        withKeys(kLyapunovKeys, [&] {
          // error_min as the search uses it, as the CLI's JSON reports it
          r.value.region = verify::resolveRegion(config.leg, config.controller, r.value.region);
          r.value.report = interruptible([&] {
            return verify::verifyLyapunov(config.leg, config.controller, r.value.region, search);
          });
          if (find_max_dt)
            r.value.max_dt = interruptible([&] {
              return verify::findMaxDt(config.leg, config.controller, r.value.region, search);
            });
        });
        r.json = [](const LyapunovData& d) {
          return verify::lyapunovJson(d.report, d.max_dt, d.controller, d.region);
        };
        return r;
      },
      py::arg("leg"), py::kw_only(), py::arg("radius") = 0.02, py::arg("sigma_min") = 0.0,
      py::arg("exclude_clamped") = false, py::arg("target_speed") = 0.0,
      py::arg("error_min") = py::none(), py::arg("samples") = 100000, py::arg("starts") = 32,
      py::arg("seed") = 1, py::arg("jobs") = 1, py::arg("dt") = py::none(),
      py::arg("find_max_dt") = false,
      "Searches for a state where one controller step does not decrease V = 1/2 e'Ke "
      "(`quadtrack verify lyapunov`): sampling and local maximisation. Releases the GIL; "
      "Ctrl-C stops it within a second (KeyboardInterrupt).");

  m.def(
      "evaluate_state",
      [](const io::LegConfig& leg, const Eigen::Vector3d& q, const Eigen::Vector3d& p_d) {
        return stateDict(verify::evaluateState(leg.leg, leg.controller, q, p_d));
      },
      py::arg("leg"), py::arg("q"), py::arg("p_d"),
      "The step from (q, p_d) as the verifier sees it: q_next, e, e_next, V_before, V_after, "
      "ratio, clamped, cause, ...");

  bindResult<CertifyData>(m, "CertifyResult",
                          "What `quadtrack verify lyapunov --certify --json` prints, as "
                          "attributes (verdict, claim, boxes, counterexample, ...).");
  m.def(
      "certify",
      [](const io::LegConfig& leg, double radius, double sigma_min, bool exclude_clamped,
         double margin, double target_speed, std::optional<double> error_min, long max_boxes,
         double time_limit, int jobs, std::optional<double> dt, const std::string& certificate,
         bool rotation_symmetry, bool mirror_symmetry) {
        const io::LegConfig config = atDt(leg, dt);
        Result<CertifyData> r;
        r.value.controller = config.controller;
        r.value.region.radius_m = radius;
        r.value.region.sigma_min_m = sigma_min;
        r.value.region.exclude_clamped = exclude_clamped;
        r.value.region.margin = margin;
        r.value.region.target_speed_m_s = target_speed;
        r.value.region.error_min_m = error_min;
        verify::CertifySearch search;
        search.max_boxes = max_boxes;
        search.time_limit_s = time_limit;
        search.jobs = jobs;
        search.rotation_symmetry = rotation_symmetry;
        search.mirror_symmetry = mirror_symmetry;
        search.keep_certificate = !certificate.empty();
        if (!certificate.empty()) io::requireWritableFile(certificate);
        withKeys(kLyapunovKeys, [&] {
          // error_min as proved, as the CLI's JSON reports it
          r.value.region = verify::resolveRegion(config.leg, config.controller, r.value.region);
          r.value.report = interruptible([&] {
            return verify::certifyLyapunov(config.leg, config.controller, r.value.region, search);
          });
        });
        if (!certificate.empty() && r.value.report.verdict == verify::Verdict::kCertified)
          io::writeFileAtomic(certificate, r.value.report.certificate);
        r.json = [](const CertifyData& d) {
          return verify::certifyJson(d.report, d.controller, d.region, d.max_dt);
        };
        return r;
      },
      py::arg("leg"), py::kw_only(), py::arg("radius") = 0.02, py::arg("sigma_min") = 0.0,
      py::arg("exclude_clamped") = false, py::arg("margin") = 0.0, py::arg("target_speed") = 0.0,
      py::arg("error_min") = py::none(), py::arg("max_boxes") = 20000000L, py::arg("time_limit") = 600.0, py::arg("jobs") = 1,
      py::arg("dt") = py::none(), py::arg("certificate") = "", py::arg("rotation_symmetry") = false,
      py::arg("mirror_symmetry") = false,
      "Proves the decrease by interval branch and bound (`verify lyapunov --certify`); with "
      "certificate=PATH writes the box tree when certified; rotation_symmetry=True proves it at "
      "one first-joint reading and carries it by the rotation (`--rotation-symmetry`); "
      "mirror_symmetry=True proves it on theta3 >= 0, e_y >= 0 and carries it by two "
      "reflections (`--mirror-symmetry`). Ctrl-C "
      "stops it (KeyboardInterrupt).");

  bindResult<CheckData>(m, "CertificateCheck",
                        "What `quadtrack verify check-certificate --json` prints.");
  m.def(
      "check_certificate",
      [](const io::LegConfig& leg, const std::string& path) {
        const std::string text = readFile(path);
        Result<CheckData> r;
        r.value.controller = leg.controller;
        try {
          r.value.check = interruptible(
              [&] { return verify::checkCertificate(leg.leg, leg.controller, text); });
        } catch (const verify::CertificateError& e) {
          throw io::InputError(path + (e.line() > 0 ? ":" + std::to_string(e.line()) : ""),
                               std::string("not a valid certificate: ") + e.what());
        }
        r.json = [](const CheckData& d) {
          return verify::certificateCheckJson(d.check, d.controller);
        };
        return r;
      },
      py::arg("leg"), py::arg("certificate"),
      "Re-checks a certificate file with the independent enclosure (`verify "
      "check-certificate`); ValueError for an invalid one.");

  bindResult<ReachData>(m, "ReachResult", "What `quadtrack reach --json` prints.");
  m.def(
      "reach",
      [](const io::LegConfig& leg, int directions, double sigma_min, int segment_samples,
         bool warm_start) {
        Result<ReachData> r;
        r.value.params.directions = directions;
        r.value.params.sigma_min_m = sigma_min;
        r.value.params.segment_samples = segment_samples;
        r.value.params.warm_start = warm_start;
        r.value.robot = singleLegRobot(leg.leg);
        withKeys({},  // the settings' keys are the keyword arguments
                 [&] {
                   verify::validate(r.value.params);
                   r.value.envelope = interruptible([&] {
                     return verify::reachEnvelope(r.value.robot, r.value.params, &r.value.per_leg);
                   });
                 });
        r.json = [](const ReachData& d) {
          return verify::envelopeJson(d.envelope, d.per_leg, d.robot, d.params);
        };
        return r;
      },
      py::arg("leg"), py::kw_only(), py::arg("directions") = 72, py::arg("sigma_min") = 0.0,
      py::arg("segment_samples") = 16, py::arg("warm_start") = true,
      "The largest crab step r_max in each direction (Ipopt; `quadtrack reach`).");
}

}  // namespace quadtrack::python
