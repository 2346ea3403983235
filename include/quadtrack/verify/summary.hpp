#pragma once
// What the `verify` commands print, built by the library (in the manner of
// Ceres' Solver::Summary): each summary holds a result with what it was
// computed for, and describes itself in words (briefReport, fullReport) and
// as JSON (toJson, the formats of docs/formats.md), so that a C++ caller gets
// the CLI's words and fields.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/verify/certify.hpp"
#include "quadtrack/verify/descent.hpp"
#include "quadtrack/verify/lyapunov.hpp"
#include "quadtrack/verify/reach.hpp"

namespace quadtrack::verify {

/// `verify lyapunov`: the falsifier's search over a region.
struct LyapunovSummary {
  LyapunovReport report;
  std::optional<MaxDtResult> max_dt;  // with find_max_dt
  ControllerParams controller;
  LyapunovRegion region;

  std::string briefReport() const;  ///< the first line, without '\n'
  std::string fullReport() const;   ///< every line, each ending in '\n'
  nlohmann::json toJson() const;    ///< lyapunovJson
};

/// verifyLyapunov (and findMaxDt with find_max_dt) on the leg file's leg and
/// controller.
LyapunovSummary falsifyLyapunov(const io::LegConfig& config, const LyapunovRegion& region,
                                const LyapunovSearch& search, bool find_max_dt);

/// `verify lyapunov --certify`: the interval proof over a region.
struct CertifySummary {
  CertifyReport report;
  std::optional<CertifiedMaxDt> max_dt;  // with find_max_dt
  ControllerParams controller;
  CertifyRegion region;

  std::string briefReport() const;
  std::string fullReport() const;
  nlohmann::json toJson() const;  ///< certifyJson
};

/// The certifier's region: the falsifier's states, proved with margin G.
CertifyRegion certifyRegion(const LyapunovRegion& region, double margin);

/// certifyLyapunov over certifyRegion(region, margin), with the falsifier's
/// threads (falsifier.jobs); with find_max_dt also findMaxCertifiedDt (the
/// falsifier's search beside it).
CertifySummary certify(const io::LegConfig& config, const LyapunovRegion& region, double margin,
                       CertifySearch search, const LyapunovSearch& falsifier, bool find_max_dt);

/// `verify check-certificate`: a certificate re-checked.
struct CertificateCheckSummary {
  CertificateCheck check;
  ControllerParams controller;  // the leg file's (its dt is the certificate's)

  std::string fullReport() const;
  nlohmann::json toJson() const;  ///< certificateCheckJson
};

/// Reads the certificate file and re-checks it (checkCertificate). Throws
/// io::InputError naming the file (and the line) when it cannot be read or is
/// not a valid certificate for the leg file's leg and controller.
CertificateCheckSummary checkCertificateFile(const io::LegConfig& config, const std::string& path,
                                             const CertificateCheckSettings& settings = {});

/// `verify descent`.
struct DescentSummary {
  DescentReport report;
  Scenario scenario;

  std::string fullReport() const;
  nlohmann::json toJson() const;  ///< descentJson
};

/// verifyDescent with the scenario it checked.
DescentSummary checkDescent(const Scenario& scenario);

/// `reach`: the nearest reachable point of one leg (--point), or the envelope
/// of a leg or robot, with the planned steps checked against it (--check).
struct ReachSummary {
  RobotParams robot;
  bool is_robot = false;  // a robot file (its envelope is the minimum over its legs)
  ReachParams params;
  std::optional<Eigen::Vector3d> point_H;  // --point
  std::optional<NearestPoint> nearest;     // with point_H
  ReachEnvelope envelope;                  // without point_H
  std::vector<ReachEnvelope> per_leg;
  std::optional<StepCheckResult> checked;  // the steps file's steps
  std::vector<int> step_lines;             // their lines in the steps file

  std::string fullReport() const;
  nlohmann::json toJson() const;  ///< reach.json: nearestJson, stepCheckJson or envelopeJson
};

/// The planner's steps.csv (r,beta,x,y; each r in [0, 1000] m) as (r, beta)
/// and the file line of each. Throws io::InputError.
std::vector<Eigen::Vector2d> loadStepsCsv(const std::string& path, std::vector<int>* lines);

/// nearestReachable for the robot's first leg.
ReachSummary nearestPointSummary(const RobotParams& robot, const Eigen::Vector3d& p_H,
                                 const ReachParams& params);
/// reachEnvelope, and checkSteps when `steps_csv` is not empty.
ReachSummary envelopeSummary(const RobotParams& robot, bool is_robot, const ReachParams& params,
                             const std::string& steps_csv);

/// reach.csv and check.csv (the envelope's; with checked steps) and reach.json
/// in `dir`.
void writeReachFiles(const std::string& dir, const ReachSummary& summary);

}  // namespace quadtrack::verify
