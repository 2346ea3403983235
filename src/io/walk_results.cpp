#include "quadtrack/io/walk_results.hpp"

#include <cmath>

#include "quadtrack/io/csv_writer.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::io {

namespace {

// CSV numbers: 10 significant digits (0.1 nm at metres) keep the tables small.
constexpr int kCsvDigits = 10;

}  // namespace

nlohmann::json walkJson(const RobotDescription& robot, const WalkResult& w, double step_length_m) {
  nlohmann::json j;
  j["reached"] = w.reached;
  j["stable"] = w.stable;
  j["steps"] = w.steps;
  j["cycles"] = w.cycles;
  j["duration"] = w.duration_s;
  j["final_distance"] = w.final_distance_m;
  j["min_stability_margin"] = finiteOrNull(w.min_stability_margin_m);
  j["min_margin_time"] = w.min_margin_time_s;
  if (w.first_unstable) {
    const UnstableEvent& u = *w.first_unstable;
    j["first_unstable"] = {
        {"t", u.t_s},
        {"leg", u.leg >= 0 ? nlohmann::json(robot.robot.legs[u.leg].name) : nlohmann::json()},
        {"margin", finiteOrNull(u.margin_m)}};
  } else {
    j["first_unstable"] = nullptr;
  }
  j["max_tracking_error"] = w.max_tracking_error_m;
  j["max_joint_speed"] = w.max_joint_speed_rad_s;
  j["max_joint_speed_time"] = w.max_joint_speed_time_s;
  const ServoDemand& demand = w.servo_demand;
  const auto peak = [&robot](const ServoPeak& p) {
    return nlohmann::json{{"value", p.value},
                          {"ratio", p.ratio},
                          {"t", p.t_s},
                          {"leg", robot.robot.legs[static_cast<std::size_t>(p.leg)].name},
                          {"joint", p.joint + 1}};
  };
  const bool planned = demand.samples > 0;  // not computed for a walk beyond reach
  j["max_joint_torque"] = planned ? nlohmann::json(demand.torque.value) : nlohmann::json(nullptr);
  j["max_joint_torque_time"] = planned ? nlohmann::json(demand.torque.t_s) : nlohmann::json(nullptr);
  const ServoParams& sv = robot.robot.servos;
  j["servos"] = {
      {"max_speed", {sv.max_speed_rad_s(0), sv.max_speed_rad_s(1), sv.max_speed_rad_s(2)}},
      {"max_torque", {sv.max_torque_N_m(0), sv.max_torque_N_m(1), sv.max_torque_N_m(2)}},
      {"planned_speed", planned ? peak(demand.speed) : nlohmann::json(nullptr)},
      {"quasi_static_torque", planned ? peak(demand.torque) : nlohmann::json(nullptr)},
      {"min_cycle_time", planned ? nlohmann::json(demand.min_cycle_time_s) : nlohmann::json(nullptr)},
      {"why_null", planned ? nlohmann::json(nullptr)
                           : nlohmann::json("the schedule leaves the reach envelope: not checked")}};
  nlohmann::json changes = nlohmann::json::array();
  const GaitSchedule& sc = w.schedule;
  for (const OrderChange& c : sc.order_changes) {
    std::vector<std::string> names;
    for (int i : c.order) names.push_back(robot.robot.legs[static_cast<std::size_t>(i)].name);
    changes.push_back({{"cycle", c.cycle},
                       {"t", sc.lead_s + c.cycle * sc.gait.cycle_time_s},
                       {"order", names},
                       {"beta", c.beta_rad}});
  }
  j["order_changes"] = changes;
  j["joint_limit_hits"] = w.joint_limit_hits;
  j["body_path_length"] = w.body_path_length_m;
  // The gait as walked (its order filled in when auto): the fields the walk's
  // JSON has always had, named by their descriptions.
  using G = GaitParams;
  const G& g = w.schedule.gait;
  j["gait"] = {{fields::keyOf(&G::order), g.order},
               {fields::keyOf(&G::duty_factor), g.duty_factor},
               {fields::keyOf(&G::cycle_time_s), g.cycle_time_s},
               {fields::keyOf(&G::swing_height_m), g.swing_height_m},
               {fields::keyOf(&G::sway), g.sway},
               {fields::keyOf(&G::body_height_m), sc.body_height_m},
               {fields::keyOf(&G::sway_slack_m), g.sway_slack_m},
               {fields::keyOf(&G::sway_spread), g.sway_spread},
               {fields::keyOf(&G::step_length_m), step_length_m},
               {fields::keyOf(&G::gentle_start), g.gentle_start}};
  return j;
}

std::string bodyCsv(const RobotDescription& robot, const WalkResult& w) {
  CsvWriter csv({"t", "com_x", "com_y", "com_z", "stance", "stance_count", "margin"});
  for (const WalkSample& s : w.samples) {
    std::string stance;
    int count = 0;
    for (int i = 0; i < kWalkLegs; ++i) {
      if (!s.legs[i].stance) continue;
      stance += (count++ ? "+" : "") + robot.robot.legs[i].name;
    }
    csv.number(s.t_s, kCsvDigits).numbers(s.com_W, kCsvDigits).text(stance).integer(count);
    csv.number(s.margin_m, kCsvDigits).endRow();
  }
  return csv.take();
}

std::string feetCsv(const RobotDescription& robot, const WalkResult& w) {
  std::vector<std::string> header = {"t"};
  for (const RobotLeg& leg : robot.robot.legs) {
    for (const char* what : {"target_W", "actual_W", "target_H", "actual_H"})
      for (const char* axis : {"x", "y", "z"}) header.push_back(leg.name + "_" + what + "_" + axis);
    header.push_back(leg.name + "_error");
  }
  CsvWriter csv(header);
  for (const WalkSample& s : w.samples) {
    csv.number(s.t_s, kCsvDigits);
    for (const LegSample& l : s.legs) {
      csv.numbers(l.p_d_W, kCsvDigits).numbers(l.p_W, kCsvDigits);
      csv.numbers(l.p_d_H, kCsvDigits).numbers(l.p_H, kCsvDigits).number(l.e_H.norm(), kCsvDigits);
    }
    csv.endRow();
  }
  return csv.take();
}

std::string jointsCsv(const RobotDescription& robot, const WalkResult& w) {
  std::vector<std::string> header = {"t"};
  for (const RobotLeg& leg : robot.robot.legs)
    for (const char* what : {"q1", "q2", "q3", "qdot1", "qdot2", "qdot3"})
      header.push_back(leg.name + "_" + what);
  CsvWriter csv(header);
  for (const WalkSample& s : w.samples) {
    csv.number(s.t_s, kCsvDigits);
    for (const LegSample& l : s.legs) csv.numbers(l.q_rad, kCsvDigits).numbers(l.qdot_rad_s, kCsvDigits);
    csv.endRow();
  }
  return csv.take();
}

std::string footholdsCsv(const RobotDescription& robot, const WalkResult& w) {
  CsvWriter csv({"leg", "index", "t_land", "t_lift", "x", "y", "z", "r", "beta"});
  for (int i = 0; i < kWalkLegs; ++i) {
    const std::vector<Foothold>& fs = w.schedule.footholds[i];
    for (std::size_t k = 0; k < fs.size(); ++k) {
      const Foothold& f = fs[k];
      csv.text(robot.robot.legs[i].name).integer(static_cast<long long>(k)).number(f.t_land_s, kCsvDigits);
      if (std::isfinite(f.t_lift_s))
        csv.number(f.t_lift_s, kCsvDigits);
      else
        csv.none();  // the last stay: no lift-off
      csv.numbers(f.p_W, kCsvDigits).number(f.r_m, kCsvDigits).number(f.beta_rad, kCsvDigits);
      csv.endRow();
    }
  }
  return csv.take();
}

}  // namespace quadtrack::io
