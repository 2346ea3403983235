// quadtrack reach | verify lyapunov | verify check-certificate | verify descent:
// the verification tools (their reports: quadtrack/verify/summary.hpp).

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ostream>
#include <sstream>

#include "src/cli/cli.hpp"
#include "quadtrack/common/bounds.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/mpi/mpi.hpp"
#include "quadtrack/verify/reach_figure.hpp"
#include "quadtrack/verify/summary.hpp"
#include "quadtrack/verify/verify_json.hpp"

namespace quadtrack::cli {

namespace {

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

// The command whose results folder reach writes (io::ResultFolder).
constexpr const char* kReachCommand = "quadtrack reach";

// Library errors name the fields of the settings (their descriptions give the
// flags); nearestReachable's point is --point's.
FlagMap lyapunovFlags() {
  return flagsOf<verify::LyapunovRegion>(
      "", flagsOf<verify::LyapunovSearch>(
              "", flagsOf<verify::CertifyRegion>("", flagsOf<verify::CertifySearch>())));
}
FlagMap reachFlags() {
  return flagsOf<verify::ReachParams>(
      "", {{"p_H[0]", "--point"}, {"p_H[1]", "--point"}, {"p_H[2]", "--point"}});
}

// --- reach -------------------------------------------------------------------

struct ReachOpts {
  std::string leg, robot, out, point, check;
  verify::ReachParams params;
  bool cold = false, no_figures = false, json = false;
};

// The reach job: the summary, its files in --out (with the figure); exit 1
// when the figure was not drawn.
int runReach(const ReachOpts& o, Streams& s) {
  if (o.leg.empty() && o.robot.empty())
    throw ParamError("--leg", "a leg YAML (--leg L.yaml) or a robot YAML (--robot R.yaml)",
                     "neither");
  verify::validate(o.params);
  const bool is_robot = !o.robot.empty();
  const RobotParams robot = is_robot ? io::loadRobotConfig(o.robot)
                                     : singleLegRobot(io::loadLegConfig(o.leg).leg);
  std::optional<io::ResultFolder> folder;
  if (!o.out.empty())
    folder.emplace(io::PathArg{"--out", o.out}, kReachCommand,
                   std::vector<io::PathArg>{{"--leg", o.leg}, {"--robot", o.robot}, {"--check", o.check}});
  if (!o.point.empty() && is_robot)
    throw ParamError("--point", "--leg L.yaml (a point is in one leg's hip frame)", "--robot");
  const verify::ReachSummary r =
      o.point.empty() ? verify::envelopeSummary(robot, is_robot, o.params, o.check)
                      : verify::nearestPointSummary(robot, parsePoint(o.point), o.params);
  int code = kExitOk;
  if (folder) {
    verify::writeReachFiles(folder->dir(), r);
    if (!r.nearest && !o.no_figures) {
      const app::FigureReport fig = verify::drawEnvelope(folder->dir(), r.envelope, r.per_leg, robot,
                                                 r.checked ? &*r.checked : nullptr, o.out);
      if (!fig.drawn) {
        s.err << "quadtrack reach: figure not drawn: " << fig.error << "\n";
        code = kExitFailure;
      }
    }
    folder->commit();
  }
  if (o.json) {
    s.out << r.toJson().dump() << "\n";
  } else {
    s.out << r.fullReport();
    if (folder) s.out << "wrote " << o.out << "/\n";
  }
  return code;
}

void registerReach(Registry& registry) {
  auto o = std::make_shared<ReachOpts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "reach", "Crab-step reachability envelope r_max(beta) of a leg or robot (Ipopt)");
  CLI::Option* leg = cmd->add_option("--leg", o->leg, "Leg YAML");
  CLI::Option* robot = cmd->add_option("--robot", o->robot, "Robot YAML (hips and a leg)");
  leg->excludes(robot);
  using R = verify::ReachParams;
  cmd->add_option(flagName(&R::directions), o->params.directions, "Number of directions N")
      ->capture_default_str();
  cmd->add_option(flagName(&R::sigma_min_m), o->params.sigma_min_m,
                  "Required smallest singular value of J along the step [m/rad]")
      ->capture_default_str();
  cmd->add_option(flagName(&R::segment_samples), o->params.segment_samples,
                  "Points of the segment that Ipopt constrains at first")
      ->capture_default_str();
  cmd->add_flag("--no-warm-start", o->cold, "Start every direction cold");
  CLI::Option* point = cmd->add_option("--point", o->point, "x,y,z: nearest reachable point [m]");
  CLI::Option* check = cmd->add_option("--check", o->check,
                                       "steps.csv of `quadtrack plan --out`: check each step");
  point->excludes(check);
  {
    OutputFlag f;
    f.example = {"--leg", "@examples/config/paper_leg.yaml", "--directions", "8", "--no-figures", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "Folder for reach.csv, check.csv, reach.json, the figure", f);
  }
  cmd->add_flag("--no-figures", o->no_figures, "Skip the gnuplot figure");
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      o->params.warm_start = !o->cold;
      return withFlags(reachFlags(), [&] { return runReach(*o, s); });
    });
  });
}

// --- verify lyapunov -----------------------------------------------------------

struct LyapunovOpts {
  std::string leg, certificate;
  double dt = 0.0, margin = verify::CertifyRegion{}.margin;
  double error_min = 0.0;  // the region's error_min when --error-min is given
  verify::LyapunovRegion region;
  verify::LyapunovSearch search;
  verify::CertifySearch certify_search;
  bool find_max_dt = false, json = false, certify = false;
  std::vector<const CLI::Option*> certify_only;  // refused without --certify
};

// verify lyapunov --certify. Under mpirun every rank runs the search (its
// subtrees split over them) and ends with the same report and certificate:
// rank 0 alone writes it.
int runCertify(const LyapunovOpts& o, const io::LegConfig& config, Streams& s) {
  verify::CertifySearch search = o.certify_search;
  search.keep_certificate = !o.certificate.empty();
  // Checked, locked and staged before the proof; rank 0 alone writes it.
  std::optional<io::OutputFile> out;
  if (!o.certificate.empty() && mpi::isRoot())
    out.emplace(io::PathArg{"--certificate", o.certificate}, "quadtrack verify lyapunov",
                std::vector<io::PathArg>{{"--leg", o.leg}});
  else if (!o.certificate.empty())
    io::requireOutputFile(o.certificate);
  const verify::CertifySummary r = withFlags(lyapunovFlags(), [&] {
    return verify::certify(config, o.region, o.margin, search, o.search, o.find_max_dt);
  });
  const bool wrote = !o.certificate.empty() && r.report.verdict == verify::Verdict::kCertified;
  if (wrote && out) {
    out->write(r.report.certificate);
    out->commit();
  }
  if (o.json) {
    s.out << r.toJson().dump() << "\n";
  } else {
    s.out << r.fullReport();
    if (wrote) s.out << "wrote " << o.certificate << "\n";
  }
  if (!o.certificate.empty() && !wrote)
    s.err << "quadtrack verify lyapunov: no certificate written: the verdict is "
          << verify::verdictName(r.report.verdict) << "\n";
  return kExitOk;
}

int runLyapunov(const LyapunovOpts& o, const CLI::App& cmd, Streams& s) {
  io::LegConfig config = io::loadLegConfig(o.leg);
  if (cmd.count("--dt") > 0) {
    requirePositive("--dt", o.dt);
    config.controller.dt_s = o.dt;
  }
  LyapunovOpts stated = o;
  if (cmd.count(flagName(&verify::LyapunovRegion::error_min_m)) > 0) stated.region.error_min_m = o.error_min;
  if (!o.certify) {
    for (const CLI::Option* option : o.certify_only)
      if (option->count() > 0) throw ParamError(option->get_name(), "--certify with it", "no --certify");
  }
  if (o.certify) return runCertify(stated, config, s);
  const verify::LyapunovSummary r = withFlags(lyapunovFlags(), [&] {
    return verify::falsifyLyapunov(config, stated.region, o.search, o.find_max_dt);
  });
  s.out << (o.json ? r.toJson().dump() + "\n" : r.fullReport());
  return kExitOk;
}

void addCertifyOptions(CLI::App* cmd, LyapunovOpts* o) {
  cmd->add_flag("--certify", o->certify,
                "Prove the decrease (interval branch and bound) instead of searching");
  using C = verify::CertifySearch;
  o->certify_only = {
      cmd->add_option(flagName(&verify::CertifyRegion::margin), o->margin,
                      "--certify: prove V(e_k+1) <= (1 - G) V(e_k), G in [0, 1)")
          ->capture_default_str(),
      cmd->add_option(flagName(&C::max_boxes), o->certify_search.max_boxes,
                      "--certify: boxes enclosed at most")
          ->capture_default_str(),
      cmd->add_option(flagName(&C::time_limit_s), o->certify_search.time_limit_s,
                      "--certify: wall-clock budget [s] (per run with --find-max-dt)")
          ->capture_default_str(),
      cmd->add_flag(flagName(&C::rotation_symmetry), o->certify_search.rotation_symmetry,
                    "--certify: prove at one first-joint reading and carry it to the others by the "
                    "rotation about that joint's axis"),
      cmd->add_flag(flagName(&C::mirror_symmetry), o->certify_search.mirror_symmetry,
                    "--certify: prove on theta3 >= 0 and e_y >= 0 and carry it to the other states "
                    "by two reflections"),
      cmd->add_option("--certificate", o->certificate,
                      "--certify: write the box tree with each leaf's bound to this file")};
}

void registerVerifyLyapunov(Registry& registry, CLI::App* group) {
  auto o = std::make_shared<LyapunovOpts>();
  CLI::App* cmd = group->add_subcommand(
      "lyapunov", "V(e_{k+1}) < V(e_k) for one controller step over a region of states: "
                  "a search for a counterexample, or with --certify a proof");
  cmd->add_option("--leg", o->leg, "Leg YAML (leg and controller)")->required();
  cmd->add_option("--dt", o->dt, "Integration step [s] (default: the leg file's)");
  using S = verify::LyapunovSearch;
  using R = verify::LyapunovRegion;
  cmd->add_option(flagName(&S::samples), o->search.samples, "Random states")->capture_default_str();
  cmd->add_option(flagName(&S::starts), o->search.starts, "Optimisation starts")->capture_default_str();
  cmd->add_option(flagName(&R::sigma_min_m), o->region.sigma_min_m,
                  "Only joint configurations with sigma_min(J) >= S [m/rad]")
      ->capture_default_str();
  cmd->add_option(flagName(&R::radius_m), o->region.radius_m,
                  "Targets within this distance of the foot [m]")
      ->capture_default_str();
  cmd->add_flag(flagName(&R::exclude_clamped), o->region.exclude_clamped,
                "Leave states whose step clamps a joint out of the verdict");
  cmd->add_option(flagName(&R::target_speed_m_s), o->region.target_speed_m_s,
                  "The target moves at a constant velocity of norm <= V during the step [m/s]")
      ->capture_default_str();
  cmd->add_option(flagName(&R::error_min_m), o->error_min,
                  "Only errors |e| >= this [m] (default: 0, or with --target-speed the "
                  "second-order bound)");
  cmd->add_option(flagName(&S::seed), o->search.seed, "Random seed")->capture_default_str();
  cmd->add_option(flagName(&S::jobs) + ",--threads", o->search.jobs,
                  "Threads (0: one per hardware thread; --threads is the old name)")
      ->capture_default_str();
  cmd->add_flag("--find-max-dt", o->find_max_dt,
                "Also search the largest dt that decreases V (with --certify: that is certified)");
  addCertifyOptions(cmd, o.get());
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".cert";
    f.example = {"--leg", "@tests/data/verify/leg_patch.yaml", "--certify", "--sigma-min", "0.01",
                 "--exclude-clamped", "--margin", "0.009", "--certificate", "{out}"};
    declareOutput(registry, cmd, "--certificate", f);
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o, cmd] {
    registry.select([o, cmd](Streams& s) { return runLyapunov(*o, *cmd, s); });
  });
}

// --- verify check-certificate, verify descent ----------------------------------

void registerCheckCertificate(Registry& registry, CLI::App* group) {
  struct CheckOpts {
    std::string leg, certificate;
    verify::CertificateCheckSettings settings;
    bool json = false;
  };
  auto o = std::make_shared<CheckOpts>();
  CLI::App* cmd = group->add_subcommand(
      "check-certificate",
      "Re-check a `verify lyapunov --certify --certificate` file with an independent enclosure");
  cmd->add_option("--leg", o->leg, "Leg YAML the certificate is for")->required();
  cmd->add_option("--certificate", o->certificate, "Certificate file")->required();
  using C = verify::CertificateCheckSettings;
  cmd->add_option(flagName(&C::jobs), o->settings.jobs,
                  "Threads (1; 0: one per hardware thread; the result does not depend on it)");
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      const io::LegConfig leg = io::loadLegConfig(o->leg);
      const verify::CertificateCheckSummary r = withFlags(flagsOf<C>(), [&] {
        return verify::checkCertificateFile(leg, o->certificate, o->settings);
      });
      s.out << (o->json ? r.toJson().dump() + "\n" : r.fullReport());
      return kExitOk;
    });
  });
}

void registerVerifyDescent(Registry& registry, CLI::App* group) {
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
      const verify::DescentSummary r = verify::checkDescent(io::loadScenario(o->scenario));
      s.out << (o->json ? r.toJson().dump() + "\n" : r.fullReport());
      return kExitOk;
    });
  });
}

}  // namespace

void registerVerifyCommands(Registry& registry) {
  for (io::OutputFormat& f : verify::outputFormats()) registry.output_formats.push_back(std::move(f));
  registerReach(registry);
  CLI::App* group = commandGroup(registry.app, "verify",
                                 "Check the paper's stability claims on the "
                                 "implementation (Lyapunov decrease, descent)");
  registerVerifyLyapunov(registry, group);
  registerCheckCertificate(registry, group);
  registerVerifyDescent(registry, group);
}

}  // namespace quadtrack::cli
