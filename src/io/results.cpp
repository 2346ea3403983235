#include "quadtrack/io/results.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "quadtrack/io/files.hpp"

namespace quadtrack::io {

nlohmann::json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json planJson(const PlanResult& plan, std::size_t step_count) {
  nlohmann::json j;
  j["status"] = statusName(plan.status);
  j["method"] = methodName(plan.method);
  if (plan.method == PlannerMethod::kEscape) j["escapes"] = plan.escapes;
  if (plan.method == PlannerMethod::kNavigation) {
    j["navigation"] = {{"potential", potentialName(plan.potential)},
                       {"kappa", finiteOrNull(plan.kappa)},
                       {"inflation", finiteOrNull(plan.inflation_m)},
                       {"grid_cell", finiteOrNull(plan.grid_cell_m)}};
  }
  j["iterations"] = plan.iterations;
  j["path_length"] = plan.path_length_m;
  j["min_clearance"] = finiteOrNull(plan.min_clearance_m);
  j["final_position"] = jsonArray(plan.final_position_W);
  j["final_distance"] = plan.final_distance_m;
  j["steps"] = step_count;
  j["final_gradient_norm"] = plan.final_gradient_norm;
  j["collided_obstacle"] =
      plan.collided_obstacle >= 0 ? nlohmann::json(plan.collided_obstacle) : nlohmann::json(nullptr);
  j["critical_eigenvalues"] = std::isnan(plan.critical_eigenvalues(0))
                                  ? nlohmann::json(nullptr)
                                  : jsonArray(plan.critical_eigenvalues);
  return j;
}

nlohmann::json trackJson(const TrackResult& track) {
  nlohmann::json j;
  j["p_initial"] = jsonArray(track.p_initial_H);
  j["p_desired"] = jsonArray(track.p_desired_H);
  j["converged"] = track.converged;
  j["settle_time"] = finiteOrNull(track.settle_time_s);
  j["final_error"] = track.final_error_m;
  j["v_monotone"] = track.v_monotone;
  j["max_joint_speed"] = track.max_joint_speed_rad_s;
  j["initial_error"] = track.samples.empty() ? 0.0 : track.samples.front().e_H.norm();
  j["min_sigma"] = finiteOrNull(track.min_sigma_m);
  j["damping_used"] = track.damping_used;
  j["speed_limit_hit"] = track.speed_limit_hit;
  j["joint_limit_hit"] = track.joint_limit_hit;
  j["samples"] = track.samples.size();
  return j;
}

nlohmann::json paperChecksJson(const std::vector<paper::PaperCheck>& checks) {
  nlohmann::json out = nlohmann::json::array();
  for (const paper::PaperCheck& c : checks) {
    nlohmann::json j;
    j["id"] = c.id;
    j["what"] = c.what;
    nlohmann::json paper_values = nlohmann::json::array(), computed = nlohmann::json::array();
    for (double v : c.paper) paper_values.push_back(finiteOrNull(v));
    for (double v : c.computed) computed.push_back(finiteOrNull(v));
    j["paper"] = paper_values;
    j["computed"] = computed;
    j["unit"] = c.unit;
    j["agrees"] = c.agrees;
    j["note"] = c.note;
    out.push_back(j);
  }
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
  if (!std::isnan(plan.critical_eigenvalues(0)))
    out << "; Hessian eigenvalues at the critical point " << plan.critical_eigenvalues(0) << ", "
        << plan.critical_eigenvalues(1);
  if (plan.collided_obstacle >= 0) out << "; entered obstacles[" << plan.collided_obstacle << "]";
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

nlohmann::json trackJson(const TrackResult& track, bool target_reachable) {
  nlohmann::json j = trackJson(track);
  j["target_reachable"] = target_reachable;
  return j;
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
