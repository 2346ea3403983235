#pragma once
// JSON objects and CSV tables of the contract (README "CLI"), from core results.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"

namespace quadtrack::io {

/// `plan --json` (docs/commands/plan-track.md): the plan and its crab steps'
/// count, described once (quadtrack/common/output_fields.hpp) for planJson
/// and the plan schema.
template <typename Archive>
void describePlan(Archive& a, const PlanResult& plan, std::size_t step_count) {
  using outputs::field;
  using outputs::object;
  a(field("status", plan.status).doc("how the descent ended"));
  a(field("method", plan.method).doc("planner.method of the scenario"));
  a(field("escapes", plan.escapes)
        .nonNegative()
        .when(plan.method == PlannerMethod::kEscape)
        .doc("escape only: random walks taken"));
  a(object("navigation",
           [&](auto& n) {
             n(field("potential", plan.potential).except(NavigationPotential::kNone));
             n(field("kappa", plan.kappa).finiteOrNull().doc("Rimon-Koditschek kappa (sphere_world), else null"));
             n(field("inflation", plan.inflation_m).finiteOrNull().unit("m").doc("obstacle growth used"));
             n(field("grid_cell", plan.grid_cell_m)
                   .finiteOrNull()
                   .unit("m")
                   .doc("harmonic grid cell (harmonic_grid), else null"));
           })
        .when(plan.method == PlannerMethod::kNavigation)
        .doc("navigation only: the potential descended"));
  a(field("iterations", plan.iterations).doc("descent steps taken"));
  a(field("path_length", plan.path_length_m).unit("m").doc("sum of the step lengths"));
  a(field("min_clearance", plan.min_clearance_m)
        .finiteOrNull()
        .unit("m")
        .doc("smallest distance from an iterate to an obstacle boundary; null without obstacles"));
  a(field("final_position", plan.final_position_W).unit("m").doc("the last iterate, world frame"));
  a(field("final_distance", plan.final_distance_m).unit("m").doc("from the last iterate to the goal"));
  a(field("steps", step_count).doc("crab steps along the path"));
  a(field("final_gradient_norm", plan.final_gradient_norm).doc("|grad U| at the last iterate (0 after a collision)"));
  a(field("collided_obstacle", plan.collided_obstacle).doc("index of the obstacle entered; null when none was"));
  a(field("critical_eigenvalues", plan.critical_eigenvalues)
        .doc("Hessian eigenvalues at the critical point the plan ended at, ascending; else null"));
}

/// `track --json` (docs/commands/plan-track.md) without target_reachable, as
/// run's summary holds it: one tracked step, described once.
template <typename Archive>
void describeTrack(Archive& a, const TrackResult& track) {
  using outputs::field;
  const double initial_error_m = track.samples.empty() ? 0.0 : track.samples.front().e_H.norm();
  a(field("p_initial", track.p_initial_H).unit("m").doc("the foot at the start, hip frame"));
  a(field("p_desired", track.p_desired_H).unit("m").doc("the step's target, hip frame"));
  a(field("converged", track.converged).doc("the error settled below 1 % of its start"));
  a(field("settle_time", track.settle_time_s)
        .finiteOrNull()
        .unit("s")
        .doc("first time after which |e| stays below 1 % of |e0|; null when it never does"));
  a(field("final_error", track.final_error_m).unit("m").doc("|e| at the last sample"));
  a(field("v_monotone", track.v_monotone).doc("V never increased between samples"));
  a(field("max_joint_speed", track.max_joint_speed_rad_s).unit("rad/s"));
  a(field("initial_error", initial_error_m).unit("m").doc("|e| at the first sample"));
  a(field("min_sigma", track.min_sigma_m).finiteOrNull().unit("m").doc("smallest sigma_min(J) met"));
  a(field("damping_used", track.damping_used).doc("damped least squares near a singularity"));
  a(field("speed_limit_hit", track.speed_limit_hit));
  a(field("joint_limit_hit", track.joint_limit_hit));
  a(field("samples", track.samples.size()).doc("rows of leg_step.csv"));
}

/// {"status", "iterations", "path_length", "min_clearance", "final_position",
///  "final_distance", "steps", ...}: describePlan's JSON.
nlohmann::json planJson(const PlanResult& plan, std::size_t step_count);

/// describeTrack's JSON.
nlohmann::json trackJson(const TrackResult& track);
/// `track --json`: the same with "target_reachable" (whether the step's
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

/// One of the paper's checks (run's `paper_checks`), described once.
template <typename Archive>
void describePaperCheck(Archive& a, const paper::PaperCheck& c) {
  using outputs::field;
  a(field("id", c.id).doc("stable identifier, e.g. table3.p_e0"));
  a(field("what", c.what).doc("the table and equation checked"));
  a(field("paper", c.paper).finiteOrNull().doc("the printed value, SI"));
  a(field("computed", c.computed).finiteOrNull().doc("from the equations, SI"));
  a(field("unit", c.unit));
  a(field("agrees", c.agrees).doc("within the table's printed precision"));
  a(field("note", c.note));
}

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
