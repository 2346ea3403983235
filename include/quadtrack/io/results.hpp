#pragma once
// JSON objects and CSV tables of the contract (README "CLI"), from core results.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"

namespace quadtrack::io {

/// A number, or null for NaN and inf (JSON has neither).
nlohmann::json finiteOrNull(double v);

/// An Eigen vector as a JSON array (NaN and inf as null).
template <typename Derived>
nlohmann::json jsonArray(const Eigen::MatrixBase<Derived>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(finiteOrNull(v(i)));
  return out;
}

/// {"status", "iterations", "path_length", "min_clearance", "final_position",
///  "final_distance", "steps", ...}; +inf (no obstacles) becomes null.
nlohmann::json planJson(const PlanResult& plan, std::size_t step_count);

/// {"p_initial", "p_desired", "converged", "settle_time", "final_error",
///  "v_monotone", "max_joint_speed", ...}; an undefined settle time is null.
nlohmann::json trackJson(const TrackResult& track);
/// The same with "target_reachable" (`track --json`: whether the step's
/// target has a joint solution within the limits).
nlohmann::json trackJson(const TrackResult& track, bool target_reachable);

/// The plan in words, as `plan` and `run` print it: "plan:  STATUS after N
/// iterations ...; K crab steps of r = R m ..." ('\n'-terminated).
std::string planReport(const PlanResult& plan, std::size_t step_count, double step_r_m);

/// One tracked step in words: "track: one step beta = B rad, r = R m from
/// home: settled ..." ('\n'-terminated).
std::string trackReport(const TrackResult& track, double beta_rad, double r_m);

/// The paper's values against its equations, two lines a check.
std::string paperChecksReport(const std::vector<paper::PaperCheck>& checks);

nlohmann::json paperChecksJson(const std::vector<paper::PaperCheck>& checks);

/// path.csv: x,y per iterate.
std::string pathCsv(const std::vector<Eigen::Vector2d>& path_W);
/// steps.csv: r,beta,x,y with x,y the body position after the step.
std::string stepsCsv(const std::vector<CrabStep>& steps);
/// leg_step.csv: t,q1..q3,qdot1..3,pe_x..z,pd_x..z,e_x..z,e_norm,V,sigma_min,lambda.
std::string trackCsv(const TrackResult& track);

/// Writes path.csv and steps.csv of a plan (leg_step.csv of a step) into
/// `folder` and commits it. The folder is made (checked, locked, staged)
/// before the work, so that a bad or busy --out is refused before it and
/// the old result stays whole until the new one is complete.
void writePlanFolder(ResultFolder& folder, const PlanResult& plan, const std::vector<CrabStep>& steps);
void writeTrackFolder(ResultFolder& folder, const TrackResult& track);

}  // namespace quadtrack::io
