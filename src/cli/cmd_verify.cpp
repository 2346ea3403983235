// quadtrack reach | verify lyapunov | verify descent: the verification tools.

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "src/cli/cli.hpp"
#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/results.hpp"
#include "quadtrack/mpi/mpi.hpp"
#include "quadtrack/verify/certify.hpp"
#include "quadtrack/verify/report.hpp"
#include "src/cli/verify_figure.hpp"

namespace quadtrack::cli {

namespace {

using nlohmann::json;

// "x,y,z" -> three finite numbers.
Eigen::Vector3d parsePoint(const std::string& text) {
  std::vector<std::string> cells;
  std::stringstream stream(text);
  std::string cell;
  while (std::getline(stream, cell, ',')) cells.push_back(cell);
  if (!text.empty() && text.back() == ',') cells.push_back("");
  const std::string expected = "3 comma-separated numbers x,y,z [m]";
  if (cells.size() != 3)
    throw ParamError("--point", expected,
                     "'" + text + "' (" + std::to_string(cells.size()) + " values)");
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    const char* begin = cells[static_cast<std::size_t>(i)].c_str();
    char* end = nullptr;
    errno = 0;
    p(i) = std::strtod(begin, &end);
    if (end == begin || *end != '\0' || !std::isfinite(p(i)) || errno == ERANGE)
      throw ParamError("--point", expected, "'" + text + "'");
    if (std::abs(p(i)) > kMaxCoordinate_m)
      throw ParamError("--point", "x,y,z each within +-10000 m (docs/formats.md, Limits)",
                       "'" + text + "'");
  }
  return p;
}

struct StepsFile {
  std::vector<Eigen::Vector2d> r_beta;
  std::vector<int> lines;
};

// The planner's steps.csv (r,beta,x,y), each r >= 0.
StepsFile readSteps(const std::string& path) {
  const io::NumericCsv csv = io::readNumericCsv(path, {"r", "beta", "x", "y"});
  StepsFile steps;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const double r = csv.rows[i][0];
    if (r < 0.0 || r > kMaxLength_m)
      throw io::InputError(path, "r", "a step length in [0, 1000] m", formatNumber(r),
                           csv.lines[i]);
    steps.r_beta.emplace_back(r, csv.rows[i][1]);
    steps.lines.push_back(csv.lines[i]);
  }
  return steps;
}

// A number as the rest of the human output prints it (6 significant digits).
std::string sixDigits(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << std::setprecision(6) << '[' << v(0) << ", " << v(1) << ", " << v(2) << ']';
  return s.str();
}

void writeJsonFile(const std::string& dir, const std::string& name, const json& j) {
  io::writeFileAtomic(io::joinPath(dir, name), j.dump(2) + "\n");
}

// The command whose results folder reach writes (io::ResultFolder).
constexpr const char* kReachCommand = "quadtrack reach";

// Library errors name struct fields; the command's flags for them.
const FlagMap kLyapunovFlags = {{"radius_m", "--radius"},       {"sigma_min_m", "--sigma-min"},
                                {"samples", "--samples"},       {"starts", "--starts"},
                                {"jobs", "--jobs"},             {"exclude_clamped", "--exclude-clamped"},
                                {"margin", "--margin"},         {"max_boxes", "--max-boxes"},
                                {"time_limit_s", "--time-limit"}};
const FlagMap kReachFlags = {{"directions", "--directions"},
                             {"sigma_min_m", "--sigma-min"},
                             {"segment_samples", "--segment-samples"},
                             {"p_H[0]", "--point"}, {"p_H[1]", "--point"}, {"p_H[2]", "--point"}};

std::string percent(double fraction) {
  std::ostringstream s;
  s << std::setprecision(6) << 100.0 * fraction << " %";
  return s.str();
}

// verify lyapunov --certify.
template <typename Opts>
int runCertify(Opts& o, const io::LegConfig& config, CLI::App* cmd, Streams& s) {
  verify::CertifyRegion& region = o.certify_region;
  region.radius_m = o.region.radius_m;
  region.sigma_min_m = o.region.sigma_min_m;
  region.exclude_clamped = o.region.exclude_clamped;
  verify::CertifySearch search = o.certify_search;
  search.jobs = o.search.jobs;
  search.keep_certificate = !o.certificate.empty();
  (void)cmd;
  // Under mpirun every rank runs the search (its subtrees split over them) and
  // ends with the same report and certificate: rank 0 alone writes it.
  if (!o.certificate.empty()) io::requireWritableFile(o.certificate);
  const verify::CertifyReport r = withFlags(kLyapunovFlags, [&] {
    return verify::certifyLyapunov(config.leg, config.controller, region, search);
  });
  std::optional<verify::CertifiedMaxDt> max_dt;
  if (o.find_max_dt)
    max_dt = withFlags(kLyapunovFlags, [&] {
      return verify::findMaxCertifiedDt(config.leg, config.controller, region, search, o.search);
    });
  const bool wrote = !o.certificate.empty() && r.verdict == verify::Verdict::kCertified;
  if (wrote && mpi::isRoot()) io::writeFileAtomic(o.certificate, r.certificate);
  if (o.json) {
    s.out << verify::certifyJson(r, config.controller, region, max_dt).dump() << "\n";
  } else {
    const ControllerParams& c = config.controller;
    s.out << "verify lyapunov --certify: " << verify::verdictName(r.verdict) << " at dt = "
          << formatNumber(c.dt_s) << " s (" << integratorName(c.integrator) << ")\n  claim: "
          << verify::claimStatement(c, region) << "\n  boxes: " << r.proved << " proved, "
          << r.excluded << " outside the region (sigma " << r.excluded_by_reason[0] << ", ball "
          << r.excluded_by_reason[1] << ", clamped " << r.excluded_by_reason[2] << "), "
          << r.undecided << " undecided; " << r.total << " enclosed\n";
    if (r.proved > 0)
      s.out << "  worst proved bound: V(e_k+1) / V(e_k) <= " << formatNumber(r.worst_proved_bound)
            << "; proved " << percent(r.proved_volume_fraction) << " of the region's volume\n";
    if (r.counterexample) {
      const verify::LyapunovState& x = r.counterexample->state;
      s.out << "  counterexample: q = " << vec(x.q_rad) << ", e = " << vec(x.e_H)
            << ", V " << x.V_before << " -> " << x.V_after << " (ratio " << formatNumber(x.ratio)
            << " in double precision, ";
      if (std::isnan(r.counterexample->ratio_lower_bound))
        s.out << r.counterexample->enclosure_note << ")\n";
      else
        s.out << ">= " << formatNumber(r.counterexample->ratio_lower_bound) << " enclosed)\n";
    }
    if (r.verdict == verify::Verdict::kUnknown) {
      s.out << "  undecided: bound " << r.undecided_by_reason[0] << ", damping "
            << r.undecided_by_reason[1] << ", speed_limit " << r.undecided_by_reason[2]
            << ", budget " << r.undecided_by_reason[3] << "\n";
    }
    if (max_dt) {
      s.out << "  max dt: certified "
            << (max_dt->certified_max_dt_s ? formatNumber(*max_dt->certified_max_dt_s) + " s" : "none")
            << " (" << max_dt->note << ", " << max_dt->runs << " runs); falsifier "
            << (max_dt->falsified_max_dt_s ? formatNumber(*max_dt->falsified_max_dt_s) + " s" : "none")
            << "\n";
    }
    s.out << "  time: " << sixDigits(r.time_s) << " s ("
          << sixDigits(r.time_s > 0.0 ? static_cast<double>(r.total) / r.time_s : 0.0)
          << " boxes/s)\n";
    if (wrote) s.out << "wrote " << o.certificate << "\n";
  }
  if (!o.certificate.empty() && !wrote)
    s.err << "quadtrack verify lyapunov: no certificate written: the verdict is "
          << verify::verdictName(r.verdict) << "\n";
  return kExitOk;
}
}  // namespace

void registerVerifyCommands(Registry& registry) {
  CLI::App& app = registry.app;

  // --- reach ---------------------------------------------------------------
  {
    struct ReachOpts {
      std::string leg, robot, out, point, check;
      verify::ReachParams params;
      bool cold = false, no_figures = false, json = false;
    };
    auto o = std::make_shared<ReachOpts>();
    CLI::App* cmd = app.add_subcommand(
        "reach", "Crab-step reachability envelope r_max(beta) of a leg or robot (Ipopt)");
    CLI::Option* leg = cmd->add_option("--leg", o->leg, "Leg YAML");
    CLI::Option* robot = cmd->add_option("--robot", o->robot, "Robot YAML (hips and a leg)");
    leg->excludes(robot);
    cmd->add_option("--directions", o->params.directions, "Number of directions N")
        ->capture_default_str();
    cmd->add_option("--sigma-min", o->params.sigma_min_m,
                    "Required smallest singular value of J along the step [m/rad]")
        ->capture_default_str();
    cmd->add_option("--segment-samples", o->params.segment_samples,
                    "Points of the segment that Ipopt constrains at first")
        ->capture_default_str();
    cmd->add_flag("--no-warm-start", o->cold, "Start every direction cold");
    CLI::Option* point = cmd->add_option("--point", o->point, "x,y,z: nearest reachable point [m]");
    CLI::Option* check = cmd->add_option("--check", o->check,
                                         "steps.csv of `quadtrack plan --out`: check each step");
    point->excludes(check);
    cmd->add_option("--out", o->out, "Folder for reach.csv, check.csv, reach.json, the figure");
    cmd->add_flag("--no-figures", o->no_figures, "Skip the gnuplot figure");
    cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
    cmd->callback([&registry, o] {
      registry.select([o](Streams& s) { return withFlags(kReachFlags, [&] {
        o->params.warm_start = !o->cold;
        if (o->leg.empty() && o->robot.empty())
          throw ParamError("--leg", "a leg YAML (--leg L.yaml) or a robot YAML (--robot R.yaml)",
                           "neither");
        verify::validate(o->params);
        const bool is_robot = !o->robot.empty();
        const RobotParams robot = is_robot ? io::loadRobotConfig(o->robot)
                                           : singleLegRobot(io::loadLegConfig(o->leg).leg);
        if (!o->out.empty()) {
          io::requireOutputFolder(o->out, kReachCommand);
          io::requireApart({{"--leg", o->leg}, {"--robot", o->robot}, {"--check", o->check}},
                           {{"--out", o->out}});
        }
        std::optional<io::ResultFolder> folder;
        if (!o->out.empty()) folder.emplace(o->out, kReachCommand);
        json result;
        int code = kExitOk;

        if (!o->point.empty()) {
          if (is_robot)
            throw ParamError("--point", "--leg L.yaml (a point is in one leg's hip frame)",
                             "--robot");
          const Eigen::Vector3d p = parsePoint(o->point);
          const verify::NearestPoint n =
              verify::nearestReachable(robot.legs[0].leg, p, o->params.sigma_min_m);
          result = verify::nearestJson(n);
          if (!o->json) {
            s.out << "reach: point " << vec(p) << " is "
                  << (n.reachable ? "reachable" : "NOT reachable") << "; nearest reachable "
                  << vec(n.nearest_H) << " at " << n.distance_m << " m, q = " << vec(n.q_rad)
                  << " (Ipopt, " << n.starts << " starts)\n";
          }
        } else {
          std::vector<verify::ReachEnvelope> per_leg;
          const verify::ReachEnvelope envelope = verify::reachEnvelope(robot, o->params, &per_leg);
          std::optional<verify::StepCheckResult> checked;
          StepsFile steps;
          if (!o->check.empty()) {
            steps = readSteps(o->check);
            checked = verify::checkSteps(robot, o->params, steps.r_beta);
            result = verify::stepCheckJson(*checked, steps.lines, robot);
            result["min_r_max"] = io::finiteOrNull(envelope.min_r_max_m);
          } else {
            result = verify::envelopeJson(envelope, per_leg, robot, o->params);
          }
          if (!o->out.empty()) {
            io::writeFileAtomic(folder->file("reach.csv"), verify::envelopeCsv(envelope, robot));
            if (checked)
              io::writeFileAtomic(folder->file("check.csv"),
                                  verify::stepCheckCsv(*checked, steps.lines, robot));
            if (!o->no_figures) {
              const app::FigureReport fig =
                  drawEnvelope(folder->dir(), envelope, per_leg, robot,
                               checked ? &*checked : nullptr, o->out);
              if (!fig.drawn) {
                s.err << "quadtrack reach: figure not drawn: " << fig.error << "\n";
                code = kExitFailure;
              }
            }
          }
          if (!o->json) {
            s.out << "reach: " << envelope.directions.size() << " directions"
                  << (is_robot ? " (minimum over " + std::to_string(robot.legs.size()) + " legs)"
                               : "")
                  << ", min r_max " << envelope.min_r_max_m
                  << " m at beta = " << envelope.argmin_beta_rad << " rad; Ipopt "
                  << envelope.iterations << " iterations, " << envelope.failures
                  << " failed directions\n";
            for (const verify::DirectionReach& d : envelope.directions) {
              if (!d.solve.usable)
                s.out << "  beta = " << d.beta_rad << " rad: " << d.solve.status << "\n";
            }
            if (checked) {
              s.out << "check: " << checked->steps.size() << " steps, " << checked->violations
                    << " beyond r_max";
              if (checked->worst >= 0) {
                const verify::StepCheck& w =
                    checked->steps[static_cast<std::size_t>(checked->worst)];
                s.out << "; worst: step " << checked->worst << " (line "
                      << steps.lines[static_cast<std::size_t>(checked->worst)] << ") r = " << w.r_m
                      << " m, beta = " << w.beta_rad << " rad, r_max = " << w.r_max_m
                      << " m, margin " << w.margin_m << " m";
              }
              s.out << "\n";
            }
          }
        }
        if (!o->out.empty()) {
          writeJsonFile(folder->dir(), "reach.json", result);
          folder->commit();
          if (!o->json) s.out << "wrote " << o->out << "/\n";
        }
        if (o->json) s.out << result.dump() << "\n";
        return code;
      }); });
    });
  }

  CLI::App* group = commandGroup(app, "verify",
                                 "Check the paper's stability claims on the "
                                 "implementation (Lyapunov decrease, descent)");
  // --- verify lyapunov -----------------------------------------------------
  {
    struct LyapunovOpts {
      std::string leg, certificate;
      double dt = 0.0;
      verify::LyapunovRegion region;
      verify::LyapunovSearch search;
      verify::CertifyRegion certify_region;
      verify::CertifySearch certify_search;
      bool find_max_dt = false, json = false, certify = false;
    };
    auto o = std::make_shared<LyapunovOpts>();
    CLI::App* cmd = group->add_subcommand(
        "lyapunov", "V(e_{k+1}) < V(e_k) for one controller step over a region of states: "
                    "a search for a counterexample, or with --certify a proof");
    cmd->add_option("--leg", o->leg, "Leg YAML (leg and controller)")->required();
    cmd->add_option("--dt", o->dt, "Integration step [s] (default: the leg file's)");
    cmd->add_option("--samples", o->search.samples, "Random states")->capture_default_str();
    cmd->add_option("--starts", o->search.starts, "Optimisation starts")->capture_default_str();
    cmd->add_option("--sigma-min", o->region.sigma_min_m,
                    "Only joint configurations with sigma_min(J) >= S [m/rad]")
        ->capture_default_str();
    cmd->add_option("--radius", o->region.radius_m, "Targets within this distance of the foot [m]")
        ->capture_default_str();
    cmd->add_flag("--exclude-clamped", o->region.exclude_clamped,
                  "Leave states whose step clamps a joint out of the verdict");
    cmd->add_option("--seed", o->search.seed, "Random seed")->capture_default_str();
    cmd->add_option("--jobs,--threads", o->search.jobs,
                    "Threads (0: one per hardware thread; --threads is the old name)")
        ->capture_default_str();
    cmd->add_flag("--find-max-dt", o->find_max_dt,
                  "Also search the largest dt that decreases V (with --certify: that is certified)");
    cmd->add_flag("--certify", o->certify,
                  "Prove the decrease (interval branch and bound) instead of searching");
    cmd->add_option("--margin", o->certify_region.margin,
                    "--certify: prove V(e_k+1) <= (1 - G) V(e_k), G in [0, 1)")
        ->capture_default_str();
    cmd->add_option("--max-boxes", o->certify_search.max_boxes, "--certify: boxes enclosed at most")
        ->capture_default_str();
    cmd->add_option("--time-limit", o->certify_search.time_limit_s,
                    "--certify: wall-clock budget [s] (per run with --find-max-dt)")
        ->capture_default_str();
    cmd->add_option("--certificate", o->certificate,
                    "--certify: write the box tree with each leaf's bound to this file");
    cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
    cmd->callback([&registry, o, cmd] {
      registry.select([o, cmd](Streams& s) {
        io::LegConfig config = io::loadLegConfig(o->leg);
        if (cmd->count("--dt") > 0) {
          requirePositive("--dt", o->dt);
          config.controller.dt_s = o->dt;
        }
        if (!o->certify) {
          for (const char* flag : {"--margin", "--max-boxes", "--time-limit", "--certificate"})
            if (cmd->count(flag) > 0)
              throw ParamError(flag, "--certify with it", "no --certify");
        }
        if (o->certify) return runCertify(*o, config, cmd, s);
        const verify::LyapunovReport report = withFlags(kLyapunovFlags, [&] {
          return verify::verifyLyapunov(config.leg, config.controller, o->region, o->search);
        });
        std::optional<verify::MaxDtResult> max_dt;
        if (o->find_max_dt)
          max_dt = withFlags(kLyapunovFlags, [&] {
            return verify::findMaxDt(config.leg, config.controller, o->region, o->search);
          });
        if (o->json) {
          s.out << verify::lyapunovJson(report, max_dt, config.controller, o->region).dump()
                << "\n";
          return kExitOk;
        }
        s.out << "verify lyapunov: " << (report.holds ? "holds" : "VIOLATED")
              << " at dt = " << config.controller.dt_s << " s ("
              << integratorName(config.controller.integrator)
              << "): worst V(e_k+1)/V(e_k) = " << report.worst_ratio << " over " << report.samples
              << " samples and " << report.starts << " optimisation starts";
        if (report.excluded > 0) s.out << " (" << report.excluded << " clamped samples left out)";
        s.out << "\n  sampling: " << report.sampling_violations << " violations (";
        for (int k = 0; k < verify::kCauseCount; ++k)
          s.out << (k ? ", " : "") << verify::causeName(static_cast<verify::DecreaseCause>(k))
                << " " << report.violations_by_cause[static_cast<std::size_t>(k)];
        s.out << "); continuous law: worst dV/dt / V = " << report.continuous_worst_rate
              << " 1/s\n";
        if (!report.holds && report.worst) {
          const verify::LyapunovState& c = *report.worst;
          s.out << "  counterexample (" << c.found_by << ", cause " << verify::causeName(c.cause)
                << "): q = " << vec(c.q_rad) << ", target " << vec(c.p_d_H)
                << ", e = " << vec(c.e_H) << ", V " << c.V_before << " -> " << c.V_after << "\n";
        }
        if (max_dt) {
          s.out << "  max dt: "
                << (max_dt->max_dt_s ? formatNumber(*max_dt->max_dt_s) + " s" : "none") << " ("
                << max_dt->note << ", " << max_dt->runs << " runs)\n";
        }
        return kExitOk;
      });
    });
  }

  // --- verify check-certificate -----------------------------------------------
  {
    struct CheckOpts {
      std::string leg, certificate;
      bool json = false;
    };
    auto o = std::make_shared<CheckOpts>();
    CLI::App* cmd = group->add_subcommand(
        "check-certificate",
        "Re-check a `verify lyapunov --certify --certificate` file with an independent enclosure");
    cmd->add_option("--leg", o->leg, "Leg YAML the certificate is for")->required();
    cmd->add_option("--certificate", o->certificate, "Certificate file")->required();
    cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
    cmd->callback([&registry, o] {
      registry.select([o](Streams& s) {
        const io::LegConfig config = io::loadLegConfig(o->leg);
        std::ifstream in(o->certificate, std::ios::binary);
        if (!in || std::filesystem::is_directory(o->certificate))
          throw io::InputError(o->certificate, "cannot read the certificate file");
        std::ostringstream text;
        text << in.rdbuf();
        verify::CertificateCheck check;
        try {
          check = verify::checkCertificate(config.leg, config.controller, text.str());
        } catch (const verify::CertificateError& e) {
          throw io::InputError(o->certificate + (e.line() > 0 ? ":" + std::to_string(e.line()) : ""),
                               std::string("not a valid certificate: ") + e.what());
        }
        if (o->json) {
          s.out << verify::certificateCheckJson(check, config.controller).dump() << "\n";
          return kExitOk;
        }
        ControllerParams at = config.controller;
        at.dt_s = check.dt_s;
        s.out << "verify check-certificate: valid: " << check.proved << " boxes proved and "
              << check.excluded << " outside the region re-checked, worst bound "
              << formatNumber(check.worst_bound) << "\n  claim: "
              << verify::claimStatement(at, check.region) << "\n";
        return kExitOk;
      });
    });
  }

  // --- verify descent ------------------------------------------------------
  {
    struct DescentOpts {
      std::string scenario;
      bool json = false;
    };
    auto o = std::make_shared<DescentOpts>();
    CLI::App* cmd = group->add_subcommand(
        "descent", "U decreases along the planner's iterates; the alpha above which it would not");
    cmd->add_option("--scenario", o->scenario, "Scenario YAML")->required();
    cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
    cmd->callback([&registry, o] {
      registry.select([o](Streams& s) {
        const Scenario scenario = io::loadScenario(o->scenario);
        const verify::DescentReport r = verify::verifyDescent(scenario);
        if (o->json) {
          s.out << verify::descentJson(r, scenario).dump() << "\n";
          return kExitOk;
        }
        s.out << "verify descent: " << r.plan.iterations << " iterations ("
              << statusName(r.plan.status) << "), U "
              << (r.violations == 0
                      ? "decreased at every step"
                      : "did NOT decrease at " + std::to_string(r.violations) +
                            " steps (first at iteration " + std::to_string(r.first_violation) + ")")
              << "\n  alpha = " << scenario.planner.alpha
              << "; every iterate still descends for alpha up to "
              << (std::isfinite(r.alpha_max)
                      ? sixDigits(r.alpha_max)
                      : std::string("any value (steps shortened to max_step)"))
              << "; without the max_step shortening up to " << r.alpha_max_unshortened << "\n";
        return kExitOk;
      });
    });
  }
}

}  // namespace quadtrack::cli
