#include "quadtrack/io/results.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/walk_results.hpp"

namespace quadtrack::io {

nlohmann::json planJson(const PlanResult& plan, std::size_t step_count) {
  return outputJson([&](auto& a) { describePlan(a, plan, step_count); });
}

nlohmann::json trackJson(const TrackResult& track) {
  return outputJson([&](auto& a) { describeTrack(a, track); });
}

namespace {

template <typename Archive>
void describeTrackReachable(Archive& a, const TrackResult& track, bool target_reachable) {
  describeTrack(a, track);
  a(outputs::field("target_reachable", target_reachable)
        .doc("the target has a joint solution within the limits"));
}

}  // namespace

nlohmann::json trackJson(const TrackResult& track, bool target_reachable) {
  return outputJson([&](auto& a) { describeTrackReachable(a, track, target_reachable); });
}

std::vector<OutputFormat> outputFormats() {
  return {
      {"plan", "quadtrack plan --json",
       "One plan of the potential-field planner (docs/commands/plan-track.md). SI units.",
       [] { return OutputSchema::described([](auto& a) { describePlan(a, PlanResult{}, 0); }); }},
      {"track", "quadtrack track --json",
       "One crab step of one leg with the backstepping controller (docs/commands/plan-track.md). "
       "SI units.",
       [] {
         return OutputSchema::described([](auto& a) { describeTrackReachable(a, TrackResult{}, false); });
       }},
      walkOutputFormat(),
  };
}

nlohmann::json paperChecksJson(const std::vector<paper::PaperCheck>& checks) {
  nlohmann::json out = nlohmann::json::array();
  for (const paper::PaperCheck& c : checks)
    out.push_back(outputJson([&](auto& a) { describePaperCheck(a, c); }));
  return out;
}

std::string pathCsv(const std::vector<Eigen::Vector2d>& path_W) {
  std::string out = "x,y\n";
  out.reserve(path_W.size() * 40 + 4);
  for (const Eigen::Vector2d& p : path_W)
    out += exactNumber(p.x()) + "," + exactNumber(p.y()) + "\n";
  return out;
}

std::string stepsCsv(const std::vector<CrabStep>& steps) {
  std::string out = "r,beta,x,y\n";
  for (const CrabStep& s : steps) {
    out += exactNumber(s.r_m) + "," + exactNumber(s.beta_rad) + "," + exactNumber(s.end_W.x()) +
           "," + exactNumber(s.end_W.y()) + "\n";
  }
  return out;
}

std::string trackCsv(const TrackResult& track) {
  std::ostringstream out;
  out << "t,q1,q2,q3,qdot1,qdot2,qdot3,pe_x,pe_y,pe_z,pd_x,pd_y,pd_z,e_x,e_y,e_z,e_norm,V,"
         "sigma_min,lambda\n";
  const auto put = [&out](const Eigen::Vector3d& v) {
    out << exactNumber(v(0)) << ',' << exactNumber(v(1)) << ',' << exactNumber(v(2)) << ',';
  };
  for (const TrackSample& s : track.samples) {
    out << exactNumber(s.t_s) << ',';
    put(s.q_rad);
    put(s.qdot_rad_s);
    put(s.p_e_H);
    put(s.p_d_H);
    put(s.e_H);
    out << exactNumber(s.e_H.norm()) << ',' << exactNumber(s.V) << ','
        << exactNumber(s.sigma_min_m) << ',' << exactNumber(s.lambda_m) << '\n';
  }
  return out.str();
}

std::string planReport(const PlanResult& plan, std::size_t step_count, double step_r_m) {
  std::ostringstream out;
  out << "plan:  " << statusName(plan.status) << " after " << plan.iterations << " iterations";
  if (plan.method == PlannerMethod::kEscape)
    out << " (escape, " << plan.escapes << (plan.escapes == 1 ? " escape)" : " escapes)");
  if (plan.method == PlannerMethod::kNavigation) {
    out << " (navigation, " << potentialName(plan.potential);
    if (!std::isnan(plan.kappa)) out << " kappa " << plan.kappa;
    if (!std::isnan(plan.grid_cell_m)) out << " cell " << plan.grid_cell_m << " m";
    out << ", inflation " << plan.inflation_m << " m)";
  }
  out << "; path " << std::setprecision(6) << plan.path_length_m << " m; min clearance ";
  if (std::isinf(plan.min_clearance_m))
    out << "none (no obstacles)";
  else
    out << plan.min_clearance_m << " m";
  out << "; final (" << plan.final_position_W.x() << ", " << plan.final_position_W.y() << "), "
      << plan.final_distance_m << " m from the goal; " << step_count << " crab steps of r = "
      << step_r_m << " m";
  if (const auto& lambda = plan.critical_eigenvalues)
    out << "; Hessian eigenvalues at the critical point " << (*lambda)(0) << ", " << (*lambda)(1);
  if (plan.collided_obstacle) out << "; entered obstacles[" << *plan.collided_obstacle << "]";
  out << "\n";
  return out.str();
}

std::string trackReport(const TrackResult& t, double beta_rad, double r_m) {
  std::ostringstream out;
  out << "track: one step beta = " << beta_rad << " rad, r = " << r_m << " m from home: ";
  if (t.converged)
    out << "settled (|e| < 1 % of |e0|) at " << t.settle_time_s << " s";
  else
    out << "NOT settled within the simulated time";
  out << "; final error " << t.final_error_m << " m; V monotone: " << (t.v_monotone ? "yes" : "NO")
      << "; max joint speed " << t.max_joint_speed_rad_s << " rad/s"
      << (t.damping_used ? "; damped near a singularity" : "")
      << (t.joint_limit_hit ? "; hit a joint limit" : "")
      << (t.speed_limit_hit ? "; speed-limited" : "") << "\n";
  return out.str();
}

std::string paperChecksReport(const std::vector<paper::PaperCheck>& checks) {
  const auto vec = [](const std::vector<double>& v) {
    std::ostringstream s;
    s << '[';
    for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << std::setprecision(6) << v[i];
    return s.str() + ']';
  };
  std::ostringstream out;
  for (const paper::PaperCheck& c : checks)
    out << "  " << (c.agrees ? "agrees    " : "DISAGREES ") << c.id << ": " << c.what
        << "\n      paper " << (c.paper.empty() ? "(no value)" : vec(c.paper)) << ", computed "
        << vec(c.computed) << " " << c.unit << "; " << c.note << "\n";
  return out.str();
}

void writePlanFolder(ResultFolder& folder, const PlanResult& plan, const std::vector<CrabStep>& steps) {
  writeFileAtomic(folder.file("path.csv"), pathCsv(plan.path_W));
  writeFileAtomic(folder.file("steps.csv"), stepsCsv(steps));
  folder.commit();
}

void writeTrackFolder(ResultFolder& folder, const TrackResult& track) {
  writeFileAtomic(folder.file("leg_step.csv"), trackCsv(track));
  folder.commit();
}

}  // namespace quadtrack::io
