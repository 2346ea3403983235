#include "quadtrack/io/walk_results.hpp"

#include <cmath>
#include <optional>
#include <vector>

#include "quadtrack/io/csv_writer.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"

namespace quadtrack::io {

namespace {

// CSV numbers: 10 significant digits (0.1 nm at metres) keep the tables small.
constexpr int kCsvDigits = 10;

}  // namespace

namespace {

template <typename Archive>
void describePeak(Archive& a, const RobotDescription& robot, const ServoPeak& p, const char* unit) {
  using outputs::field;
  a(field("value", p.value).nonNegative().unit(unit));
  a(field("ratio", p.ratio).nonNegative().doc("value / the servo's limit"));
  a(field("t", p.t_s).nonNegative().unit("s"));
  a(field("leg", outputs::nameAt(robot.robot.legs, p.leg)));
  a(field("joint", p.joint + 1).in(1, 3).doc("1..3"));
}

template <typename Archive>
void describeWalk(Archive& a, const RobotDescription& robot, const WalkResult& w, double step_length_m) {
  using outputs::field;
  using outputs::object;
  a(field("reached", w.reached).doc("completed with the CoM within goal_tolerance of the goal"));
  a(field("stable", w.stable).doc("margin >= gait.min_margin at every control sample"));
  a(field("steps", w.steps).nonNegative());
  a(field("cycles", w.cycles).nonNegative());
  a(field("duration", w.duration_s).nonNegative().unit("s"));
  a(field("final_distance", w.final_distance_m).nonNegative().unit("m").doc("CoM to the goal at the end"));
  a(field("min_stability_margin", w.min_stability_margin_m).finiteOrNull().unit("m"));
  a(field("min_margin_time", w.min_margin_time_s).nonNegative().unit("s"));
  a(outputs::maybe("first_unstable", w.first_unstable, [&](auto& f, const UnstableEvent& u) {
     f(field("t", u.t_s).nonNegative().unit("s"));
     const std::optional<std::string> leg = u.leg ? std::optional(outputs::nameAt(robot.robot.legs, *u.leg)) : std::nullopt;
     f(field("leg", leg).doc("the hip in the air; null with four feet down"));
     f(field("margin", u.margin_m).finiteOrNull().unit("m"));
   }).doc("the first control sample below gait.min_margin; null when there is none"));
  a(field("max_tracking_error", w.max_tracking_error_m).nonNegative().unit("m"));
  a(field("max_joint_speed", w.max_joint_speed_rad_s)
        .nonNegative()
        .unit("rad/s")
        .doc("of the controller's commands (within the servos' max_speed)"));
  a(field("max_joint_speed_time", w.max_joint_speed_time_s).nonNegative().unit("s"));
  const ServoDemand& demand = w.servo_demand;
  const bool planned = demand.samples > 0;  // not computed for a walk beyond reach
  a(field("max_joint_torque", demand.torque.value)
        .nullUnless(planned)
        .nonNegative()
        .unit("N m")
        .doc("the quasi-static torque of the planned stance (docs/commands/walk.md#servos); null when "
             "the walk left the reach envelope (servos.why_null)"));
  a(field("max_joint_torque_time", demand.torque.t_s).nullUnless(planned).nonNegative().unit("s"));
  const ServoParams& sv = robot.robot.servos;
  a(object("servos", [&](auto& v) {
    v(field("max_speed", sv.max_speed_rad_s).positive().unit("rad/s").doc("joints 1..3"));
    v(field("max_torque", sv.max_torque_N_m).positive().unit("N m").doc("joints 1..3"));
    v(object("planned_speed", [&](auto& p) { describePeak(p, robot, demand.speed, "rad/s"); })
          .nullUnless(planned)
          .doc("largest planned |qdot| (feed-forward, e = 0)"));
    v(object("quasi_static_torque", [&](auto& p) { describePeak(p, robot, demand.torque, "N m"); })
          .nullUnless(planned)
          .doc("largest quasi-static |tau|"));
    v(field("min_cycle_time", demand.min_cycle_time_s)
          .nullUnless(planned)
          .nonNegative()
          .unit("s")
          .doc("the shortest gait.cycle_time within max_speed"));
    const std::optional<std::string> why_null =
        planned ? std::nullopt : std::optional<std::string>("the schedule leaves the reach envelope: not checked");
    v(field("why_null", why_null).doc("why the demand is null; null when it was checked"));
  }));
  const GaitSchedule& sc = w.schedule;
  a(outputs::list("order_changes", sc.order_changes, [&](auto& c, const OrderChange& change) {
     std::vector<std::string> names;
     for (int i : change.order) names.push_back(outputs::nameAt(robot.robot.legs, i));
     c(field("cycle", change.cycle).atLeast(1).doc("the first cycle walked in this order"));
     c(field("t", sc.lead_s + change.cycle * sc.gait.cycle_time_s).nonNegative().unit("s").doc("its start"));
     c(field("order", names).items(kWalkLegs).doc("hip names in swing order"));
     c(field("beta", change.beta_rad).unit("rad").doc("the crab direction it was chosen for"));
   }).doc("order: auto re-chooses the leg order where the path turns (docs/commands/walk.md#the-gait): "
          "each later order, from the cycle it starts; empty with one order all along"));
  a(field("joint_limit_hits", w.joint_limit_hits).nonNegative().doc("control samples where a joint was clamped"));
  a(field("body_path_length", w.body_path_length_m).nonNegative().unit("m"));
  // The gait as walked (its order filled in when auto), keyed as the robot
  // file's gait section names its fields.
  using G = GaitParams;
  const G& g = w.schedule.gait;
  a(object("gait", [&](auto& o) {
    o(field(fields::keyOf(&G::order), g.order).items(kWalkLegs).doc("hip names in swing order"));
    o(field(fields::keyOf(&G::duty_factor), g.duty_factor));
    o(field(fields::keyOf(&G::cycle_time_s), g.cycle_time_s).unit("s"));
    o(field(fields::keyOf(&G::swing_height_m), g.swing_height_m).unit("m"));
    o(field(fields::keyOf(&G::sway), g.sway));
    o(field(fields::keyOf(&G::body_height_m), sc.body_height_m)
          .positive()
          .unit("m")
          .doc("the body origin above the floor while walking (gait.body_height, or standing at home)"));
    o(field(fields::keyOf(&G::sway_slack_m), g.sway_slack_m)
          .nonNegative()
          .unit("m")
          .doc("the sway aims this far beyond gait.min_margin (its amplitude)"));
    o(field(fields::keyOf(&G::sway_spread), g.sway_spread).in(0, 1).doc("the sway's timing (docs/commands/walk.md#the-gait)"));
    o(field(fields::keyOf(&G::step_length_m), step_length_m)
          .positive()
          .unit("m")
          .doc("the crab step length the path was cut into (gait.step_length, or the scenario's r)"));
    o(field(fields::keyOf(&G::gentle_start), g.gentle_start)
          .doc("gait.gentle_start: the body waited duty_factor / 2 of a cycle at the start"));
  }));
}

}  // namespace

nlohmann::json walkJson(const RobotDescription& robot, const WalkResult& w, double step_length_m) {
  return outputJson([&](auto& a) { describeWalk(a, robot, w, step_length_m); });
}

OutputFormat walkOutputFormat() {
  return {"walk", "walk --json",
          "quadtrack walk's result (stdout with --json, and summary.json's \"walk\"), SI units "
          "(docs/commands/walk.md#json).",
          [] {
            const RobotDescription robot;
            const WalkResult walk;
            return OutputSchema::described([&](OutputSchema& a) { describeWalk(a, robot, walk, 0.0); });
          }};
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
