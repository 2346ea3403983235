// planGait, evaluate, chooseLegOrder and the description's checks.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <set>

#include "quadtrack/common/geometry.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/leg/step_reach.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/walk/stability.hpp"
#include "quadtrack/walk/swing.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinDuty = 0.75;  // below it two feet are in the air at once
// Samples per cycle of the order trials' margin.
constexpr int kTrialSamplesPerCycle = 400;
constexpr double kOrderTie_m = 1e-9;
// At a turn a new order must raise the trial's margin by this much, or, the
// margins equal, shorten the CoM's travel by this fraction. With sway the
// default robot's two best orders are within 1.2 % of each other in every
// direction: the paper path keeps its first order.
constexpr double kOrderMarginGain_m = 5e-4;
constexpr double kOrderTravelGain = 0.005;

// The crab steps as the polyline of the CoM's path positions P_0 .. P_N.
std::vector<Eigen::Vector2d> pathPoints(const WalkPlan& plan) {
  std::vector<Eigen::Vector2d> points;
  if (plan.steps.empty()) return points;
  points.push_back(plan.steps.front().start_W);
  for (const CrabStep& s : plan.steps) points.push_back(s.end_W);
  return points;
}

// The CoM's place on the path at time t, at r per cycle (the continuous gait,
// and where the footholds are aimed for both).
// While the legs change order at a turn the body waits (Pause), so that no
// stance that the change lengthens carries the body further than a crab step.
struct Pause {
  double t0_s, length_s;
};

Eigen::Vector2d nominal(const std::vector<Eigen::Vector2d>& P, double lead, double T, double t,
                        const std::vector<Pause>& pauses = {}) {
  for (const Pause& p : pauses)
    if (t > p.t0_s) t -= std::min(t - p.t0_s, p.length_s);
  const int n = static_cast<int>(P.size()) - 1;
  const double u = (t - lead) / T;
  if (u <= 0.0) return P.front();
  if (u >= n) return P.back();
  const int k = std::min(static_cast<int>(u), n - 1);
  return P[k] + (u - k) * (P[k + 1] - P[k]);
}

// The points of triangle `tri` with a margin of at least m (the triangle
// shrunk by m, homothetic about its incentre; counter-clockwise), or the
// incentre alone when no point has that margin. The sway's target is the point
// of it closest to the aim (closestPoint).
std::vector<Eigen::Vector2d> shrunkTriangle(const std::array<Eigen::Vector2d, 3>& tri, double m) {
  const double la = (tri[1] - tri[2]).norm(), lb = (tri[2] - tri[0]).norm(),
               lc = (tri[0] - tri[1]).norm();
  const double perimeter = la + lb + lc;
  if (perimeter <= 0.0) return {tri[0]};
  const Eigen::Vector2d incentre = (la * tri[0] + lb * tri[1] + lc * tri[2]) / perimeter;
  const Eigen::Vector2d e1 = tri[1] - tri[0], e2 = tri[2] - tri[0];
  const double inradius = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x()) * 2.0 / perimeter;
  if (inradius <= m) return {incentre};
  const double k = (inradius - m) / inradius;
  const auto shrink = [&](const Eigen::Vector2d& v) { return incentre + k * (v - incentre); };
  return supportPolygon({shrink(tri[0]), shrink(tri[1]), shrink(tri[2])});
}

// Nearest point to p of a convex polygon (counter-clockwise; or a segment, a point).
Eigen::Vector2d closestPoint(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  if (hull.size() >= 3 && stabilityMargin(hull, p) >= 0.0) return p;
  Eigen::Vector2d best = hull.front();
  double best_d = (best - p).norm();
  const std::size_t edges = hull.size() == 2 ? 1 : hull.size() >= 3 ? hull.size() : 0;
  for (std::size_t i = 0; i < edges; ++i) {
    const Eigen::Vector2d& u = hull[i];
    const Eigen::Vector2d uv = hull[(i + 1) % hull.size()] - u;
    const double len2 = uv.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - u).dot(uv) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d q = u + t * uv;
    if ((q - p).norm() < best_d) {
      best_d = (q - p).norm();
      best = q;
    }
  }
  return best;
}

// The intersection of two convex polygons of three or more vertices, both
// counter-clockwise (Sutherland and Hodgman's clipping); empty when they do not meet.
std::vector<Eigen::Vector2d> intersectConvex(std::vector<Eigen::Vector2d> a,
                                             const std::vector<Eigen::Vector2d>& b) {
  for (std::size_t e = 0; e < b.size() && !a.empty(); ++e) {
    const Eigen::Vector2d& u = b[e];
    const Eigen::Vector2d uv = b[(e + 1) % b.size()] - u;
    const auto side = [&](const Eigen::Vector2d& q) {
      const Eigen::Vector2d uq = q - u;
      return uv.x() * uq.y() - uv.y() * uq.x();  // >= 0: left of the edge, inside
    };
    std::vector<Eigen::Vector2d> kept;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const Eigen::Vector2d& p = a[i];
      const Eigen::Vector2d& q = a[(i + 1) % a.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0.0) kept.push_back(p);
      if ((sp >= 0.0) != (sq >= 0.0)) kept.push_back(p + sp / (sp - sq) * (q - p));
    }
    a = std::move(kept);
  }
  return a.size() >= 3 ? supportPolygon(a) : a;
}

std::array<int, kWalkLegs> resolveOrder(const RobotDescription& d) {
  std::array<int, kWalkLegs> order{};
  for (int j = 0; j < kWalkLegs; ++j) {
    for (int i = 0; i < kWalkLegs; ++i) {
      if (d.robot.legs[i].name == d.gait.order[j]) order[j] = i;
    }
  }
  return order;
}

// The schedule walked in `changes[0].order` from cycle 0 and in each later
// change's order from its cycle on.
GaitSchedule planWithOrders(const RobotDescription& d, const WalkPlan& plan,
                            const std::vector<OrderChange>& changes) {
  const GaitParams& g = d.gait;
  const std::array<int, kWalkLegs>& order = changes.front().order;
  GaitSchedule s;
  s.order = order;
  s.order_changes.assign(changes.begin() + 1, changes.end());
  s.gait = g;
  s.gait.order.clear();
  for (int i : order) s.gait.order.push_back(d.robot.legs[i].name);
  const double T = g.cycle_time_s;
  const double slot = T / kWalkLegs;
  s.swing_s = (1.0 - g.duty_factor) * T;
  s.shift_s = slot - s.swing_s;
  // With sway_spread the body also gets w T_sw more before the first lift-off
  // and after the last touch-down: the first and last shifts (from and to the
  // path, a margin's length) then take w of a quarter cycle more, at the pace of the others.
  const double spread_lead_s = g.sway ? g.sway_spread * s.swing_s : 0.0;
  s.lead_s = g.sway ? spread_lead_s : std::max(0.0, -s.shift_s);
  s.body_height_m = walkBodyHeight(d);
  s.com_B_m = d.robot.body.com_B_m;
  s.steps = static_cast<int>(plan.steps.size());
  for (int i = 0; i < kWalkLegs; ++i) s.home_B[i] = standingFootInBody(d, i);

  std::vector<Eigen::Vector2d> P = pathPoints(plan);
  if (P.empty()) P.push_back(plan.goal_W);  // no crab steps: the robot stands at the goal
  const int n = static_cast<int>(P.size()) - 1;
  // Foot i stands at P + offset_i when the CoM is at P.
  std::array<Eigen::Vector2d, kWalkLegs> offset{};
  for (int i = 0; i < kWalkLegs; ++i)
    offset[i] = s.home_B[i].head<2>() - s.com_B_m.head<2>();
  const auto onFloor = [](const Eigen::Vector2d& xy) { return Eigen::Vector3d(xy.x(), xy.y(), 0.0); };
  for (int i = 0; i < kWalkLegs; ++i) {
    Foothold f;
    f.leg = i;
    f.p_W = onFloor(P.front() + offset[i]);
    s.footholds[i].push_back(f);
  }
  if (n == 0) {
    s.body.push_back(BodySegment{0.0, 0.0, P.front(), P.front(), false});
    return s;
  }

  // A change of order that moves a leg's swing m slots later lengthens its
  // stance by m slots once: the two mid-stances around that stance are a
  // cycle and m/2 slots from it, and its footholds (aimed at them) would be
  // (1 + m/8) crab steps apart. The body waits m/2 slots on each side of
  // that stance's middle (one pause covering every such leg's), so that no
  // foothold is more than a crab step from the last.
  std::vector<Pause> pauses;
  double paused_s = 0.0;
  for (std::size_t c = 0; c < s.order_changes.size(); ++c) {
    const std::array<int, kWalkLegs>& before = c == 0 ? order : s.order_changes[c - 1].order;
    const std::array<int, kWalkLegs>& after = s.order_changes[c].order;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int j = 0; j < kWalkLegs; ++j) {
      const int j_old =
          static_cast<int>(std::find(before.begin(), before.end(), after[j]) - before.begin());
      const int m = j - j_old;
      if (m <= 0) continue;
      const double land = s.lead_s + (s.order_changes[c].cycle - 1) * T + (j_old + 1) * slot;
      const double mid = land + 0.5 * (g.duty_factor * T + m * slot);
      lo = std::min(lo, mid - 0.5 * m * slot);
      hi = std::max(hi, mid + 0.5 * m * slot);
    }
    if (!(hi > lo)) continue;
    pauses.push_back(Pause{lo, hi - lo});
    paused_s += hi - lo;
  }
  // The gentle start: the body stands duty / 2 of a cycle after the first
  // lift-off's slot begins, so that the leg of slot j, landing (j + 1) / 4
  // of a cycle in, aims at (j + 1) / 4 of a crab step from home instead of
  // (j + 1) / 4 + duty / 2 (its mid-stance). Last in the list: nominal()
  // takes the order changes' pauses (at their own times) first, and every
  // one of them comes after this one.
  if (g.gentle_start) {
    const double wait_s = 0.5 * g.duty_factor * T;
    pauses.push_back(Pause{s.lead_s, wait_s});
    paused_s += wait_s;
  }
  const int last_cycle = n + static_cast<int>(std::ceil(paused_s / T - 1e-12));

  // Swings, cycle by cycle; the final cycle (k = n) brings the feet home.
  struct Slot {
    double t0, t1;   // the slot
    int leg;         // order[j]
    bool swings;
  };
  std::vector<Slot> slots;
  for (int k = 0; k <= last_cycle; ++k) {
    const std::array<int, kWalkLegs>& now = orderAt(s, k);
    const std::array<int, kWalkLegs>& next = orderAt(s, std::min(k + 1, last_cycle));
    for (int j = 0; j < kWalkLegs; ++j) {
      const int leg = now[j];
      const double t_land = s.lead_s + k * T + (j + 1) * slot;
      // Mid-stance: half a duty cycle after touch-down, or, where the next
      // cycle's order moves this leg's swing to another slot, halfway to its
      // next lift-off.
      const int j_next = static_cast<int>(std::find(next.begin(), next.end(), leg) - next.begin());
      const double t_mid =
          k < last_cycle && j_next != j
              ? 0.5 * (t_land + s.lead_s + (k + 1) * T + (j_next + 1) * slot - s.swing_s)
              : t_land + 0.5 * g.duty_factor * T;
      const Eigen::Vector2d aim = nominal(P, s.lead_s, T, t_mid, pauses) + offset[leg];
      Foothold& last = s.footholds[leg].back();
      const Eigen::Vector2d p_r = aim - last.p_W.head<2>();
      const bool swings = p_r.norm() >= kNoSwing_m;
      slots.push_back(Slot{t_land - slot, t_land, leg, swings});
      if (!swings) continue;
      Foothold f;
      f.leg = leg;
      f.t_land_s = t_land;
      f.r_m = p_r.norm();
      f.beta_rad = std::atan2(p_r.x(), p_r.y());
      f.p_W = crabStepTarget(last.p_W, f.r_m, f.beta_rad);  // eq. (11)
      last.t_lift_s = t_land - s.swing_s;
      s.footholds[leg].push_back(f);
    }
  }
  // The walk ends with the last swing (slots after it are dropped).
  std::size_t used = slots.size();
  while (used > 0 && !slots[used - 1].swings) --used;
  slots.resize(used);
  const double last_land = used > 0 ? slots.back().t1 : s.lead_s + n * T;
  s.cycles = used > 0 ? static_cast<int>((used + kWalkLegs - 1) / kWalkLegs) : n;

  if (!g.sway && !pauses.empty()) {
    // The body's path through its pauses: linear between the times it passes
    // a path point and those it stops and starts.
    std::vector<double> times = {0.0};
    for (int k = 0; k <= n; ++k) {
      double t = s.lead_s + k * T;
      for (const Pause& p : pauses)
        if (t > p.t0_s) t += p.length_s;
      times.push_back(t);
    }
    for (const Pause& p : pauses) {
      times.push_back(p.t0_s);
      times.push_back(p.t0_s + p.length_s);
    }
    std::sort(times.begin(), times.end());
    s.duration_s = std::max(last_land, times.back());
    times.push_back(s.duration_s);
    for (std::size_t i = 0; i + 1 < times.size(); ++i) {
      if (!(times[i + 1] > times[i])) continue;
      s.body.push_back(BodySegment{times[i], times[i + 1],
                                   nominal(P, s.lead_s, T, times[i], pauses),
                                   nominal(P, s.lead_s, T, times[i + 1], pauses), false});
    }
    return s;
  }
  if (!g.sway) {
    if (s.lead_s > 0.0) s.body.push_back(BodySegment{0.0, s.lead_s, P[0], P[0], false});
    for (int k = 0; k < n; ++k)
      s.body.push_back(
          BodySegment{s.lead_s + k * T, s.lead_s + (k + 1) * T, P[k], P[k + 1], false});
    s.duration_s = std::max(last_land, s.lead_s + n * T);
    if (s.duration_s > s.body.back().t1_s)
      s.body.push_back(BodySegment{s.body.back().t1_s, s.duration_s, P[n], P[n], false});
    return s;
  }

  // Sway: in slot (k, j) the CoM shifts (all four feet down) to the target of
  // the triangle that carries the robot while order[j] swings, then stands.
  const double m = g.min_margin_m + g.sway_slack_m;
  std::array<std::size_t, kWalkLegs> landed{};  // footholds[i][landed[i]] is down
  // Each slot's target and, when its leg swings, the triangle's points with margin m.
  std::vector<Eigen::Vector2d> targets;
  std::vector<std::vector<Eigen::Vector2d>> regions;
  Eigen::Vector2d c = P[0];
  if (s.lead_s > 0.0) s.body.push_back(BodySegment{0.0, s.lead_s, P[0], P[0], false});
  for (const Slot& sl : slots) {
    const Eigen::Vector2d aim = nominal(P, s.lead_s, T, sl.t1, pauses);
    Eigen::Vector2d target = aim;
    std::vector<Eigen::Vector2d> region;
    if (sl.swings) {
      std::array<Eigen::Vector2d, 3> tri;
      int v = 0;
      for (int i = 0; i < kWalkLegs; ++i) {
        if (i != sl.leg) tri[v++] = s.footholds[i][landed[i]].p_W.head<2>();
      }
      std::vector<Eigen::Vector2d> shrunk = shrunkTriangle(tri, m);
      target = closestPoint(shrunk, aim);
      if (g.sway_spread > 0.0) region = std::move(shrunk);
    }
    s.body.push_back(BodySegment{sl.t0, sl.t0 + s.shift_s, c, target, true});
    s.body.push_back(BodySegment{sl.t0 + s.shift_s, sl.t1, target, target, false});
    c = target;
    targets.push_back(target);
    regions.push_back(std::move(region));
    if (sl.swings) ++landed[sl.leg];
  }
  const double t_end = s.body.back().t1_s;
  s.body.push_back(BodySegment{t_end, t_end + s.shift_s, c, P[n], true});
  s.duration_s = t_end + s.shift_s + spread_lead_s;
  if (spread_lead_s > 0.0)
    s.body.push_back(BodySegment{t_end + s.shift_s, s.duration_s, P[n], P[n], false});
  if (g.sway_spread <= 0.0) return s;

  // sway_spread: rest-to-rest moves between waypoints, a corner (the point
  // of both triangles closest to the path) in the middle of each four-foot
  // phase that joins two swings whose triangles meet; elsewhere the first
  // way's target at the lift-off, reached from the point of the previous
  // swing's triangle closest to it at the touch-down. Each move during a
  // swing joins two points of that swing's triangle.
  std::vector<std::pair<double, Eigen::Vector2d>> way = {{0.0, P[0]}};
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const Slot& sl = slots[k];
    const bool after_swing = k > 0 && slots[k - 1].swings;
    if (after_swing && sl.swings && regions[k - 1].size() >= 3 && regions[k].size() >= 3) {
      const std::vector<Eigen::Vector2d> both = intersectConvex(regions[k - 1], regions[k]);
      if (!both.empty()) {
        const double t_corner = sl.t0 + 0.5 * s.shift_s;
        way.emplace_back(t_corner, closestPoint(both, nominal(P, s.lead_s, T, t_corner, pauses)));
        continue;
      }
    }
    if (after_swing) way.emplace_back(sl.t0, closestPoint(regions[k - 1], targets[k]));
    way.emplace_back(sl.t0 + s.shift_s, targets[k]);
  }
  if (!slots.empty() && slots.back().swings)
    way.emplace_back(t_end, closestPoint(regions.back(), P[n]));
  way.emplace_back(s.duration_s, P[n]);
  for (std::size_t i = 0; i + 1 < way.size(); ++i) {
    if (!(way[i + 1].first > way[i].first)) continue;
    s.body_spread.push_back(
        BodySegment{way[i].first, way[i + 1].first, way[i].second, way[i + 1].second, true});
  }
  return s;
}

}  // namespace

namespace {
// The control steps a walking robot's controller can run [s]: 10 kHz (a joint
// servo loop; 1e-9 s ran past a minute on a short walk) to 1 Hz. The leg
// file's controller has no such bounds: the verifier searches dt beyond them.
constexpr double kMinWalkDt_s = 1e-4;
constexpr double kMaxWalkDt_s = 1.0;
}  // namespace

double walkBodyHeight(const RobotDescription& d) {
  return d.gait.body_height_m ? *d.gait.body_height_m : standingBodyHeight(d.robot);
}

double walkStepLength(const RobotDescription& d, double scenario_r_m) {
  return d.gait.step_length_m.value_or(scenario_r_m);
}

Eigen::Vector3d standingFootInBody(const RobotDescription& d, int leg) {
  Eigen::Vector3d p_B = homeFootInBody(d.robot.legs.at(static_cast<std::size_t>(leg)));
  if (d.gait.body_height_m) p_B.z() = -*d.gait.body_height_m;
  return p_B;
}

Eigen::Vector3d standingJoints(const RobotDescription& d, int leg) {
  const RobotLeg& l = d.robot.legs.at(static_cast<std::size_t>(leg));
  if (!d.gait.body_height_m) return l.leg.home_rad;
  if (const std::optional<Eigen::Vector3d> q = homeBranchIk(l.leg, bodyToHip(l, standingFootInBody(d, leg))))
    return *q;
  throw ParamError(fields::join(kGaitSection, fields::keyOf(&GaitParams::body_height_m)),
                   "a body height at which " + l.name + " reaches its standing foot on its home IK branch",
                   formatNumber(*d.gait.body_height_m) + " m");
}

void validate(const RobotDescription& d, bool allow_unstable) {
  using G = GaitParams;
  const auto gaitKey = [](const char* key) { return fields::join(kGaitSection, key); };
  const int n = static_cast<int>(d.robot.legs.size());
  if (n != kWalkLegs)
    throw ParamError(fields::keyOf(&RobotParams::legs),
                     "four hips (the crab gait is a wave of four legs)", std::to_string(n));
  validateStance(d.robot);
  if (!(d.controller.dt_s >= kMinWalkDt_s && d.controller.dt_s <= kMaxWalkDt_s))
    throw ParamError(fields::join(kControllerSection, fields::keyOf(&ControllerParams::dt_s)),
                     "a time step in [" + formatNumber(kMinWalkDt_s) + ", " +
                         formatNumber(kMaxWalkDt_s) + "] s (10 kHz to 1 Hz)",
                     formatNumber(d.controller.dt_s));
  ControllerParams controller = d.controller;
  controller.duration_s = std::max(controller.duration_s, controller.dt_s);  // not used
  validate(controller);
  if (std::isfinite(d.controller.max_joint_speed_rad_s) &&
      d.controller.max_joint_speed_rad_s != walkController(d).max_joint_speed_rad_s)
    throw ParamError(fields::join(kControllerSection,
                                  fields::keyOf(&ControllerParams::max_joint_speed_rad_s)),
                     "no rate limit of its own in a walking robot (the servos' max_speed, "
                     "servos.max_speed, is the controller's: one number)",
                     formatNumber(d.controller.max_joint_speed_rad_s) + " rad/s");

  const GaitParams& g = d.gait;
  fields::validate(g, kGaitSection);
  if (!g.order.empty()) {
    const std::string order = gaitKey(fields::keyOf(&G::order));
    std::set<std::string> seen;
    std::string names;
    for (const RobotLeg& leg : d.robot.legs) names += (names.empty() ? "" : ", ") + leg.name;
    if (g.order.size() != kWalkLegs)
      throw ParamError(order, "'auto' or the four hip names (" + names + ") in swing order",
                       std::to_string(g.order.size()) + " names");
    for (const std::string& name : g.order) {
      const bool known = std::any_of(d.robot.legs.begin(), d.robot.legs.end(),
                                     [&](const RobotLeg& leg) { return leg.name == name; });
      if (!known) throw ParamError(order, "hip names (" + names + ")", "'" + name + "'");
      if (!seen.insert(name).second) throw ParamError(order, "each hip once", "'" + name + "' twice");
    }
  }
  const double duty = g.duty_factor;
  if (duty < kMinDuty && !allow_unstable)
    throw ParamError(gaitKey(fields::keyOf(&G::duty_factor)),
                     "a duty factor >= 0.75 (below it two feet are in the air at once: a "
                     "statically unstable crab gait; --allow-unstable walks it for analysis)",
                     formatNumber(duty));
  if (g.sway && duty <= kMinDuty)
    throw ParamError(gaitKey(fields::keyOf(&G::sway)),
                     "sway: false with a duty factor <= 0.75 (sway shifts the body while all four "
                     "feet are down, and then they never are)",
                     "sway: true with duty_factor " + formatNumber(duty));
  for (int i = 0; i < kWalkLegs; ++i) {
    const RobotLeg& leg = d.robot.legs[static_cast<std::size_t>(i)];
    const Eigen::Vector3d stand_B = standingFootInBody(d, i);
    const auto reaches = [&](double dz) {
      return reachableOnHomeBranch(leg.leg, bodyToHip(leg, stand_B + Eigen::Vector3d(0.0, 0.0, dz)));
    };
    if (g.body_height_m && !reaches(0.0)) {
      // The heights this leg stands at, to 0.1 mm, around its home's.
      const double home_m = -homeFootInBody(leg).z();
      const auto standsAt = [&](double h) {
        return reachableOnHomeBranch(leg.leg, bodyToHip(leg, homeFootInBody(leg) +
                                                                 Eigen::Vector3d(0.0, 0.0, home_m - h)));
      };
      double lo = home_m, hi = home_m;
      while (lo > 1e-4 && standsAt(lo - 1e-4)) lo -= 1e-4;
      while (hi < kMaxHipOffset_m && standsAt(hi + 1e-4)) hi += 1e-4;
      throw ParamError(gaitKey(fields::keyOf(&G::body_height_m)),
                       "a body height every leg stands at on its home IK branch (" + leg.name +
                           ": " + formatNumber(lo) + " to " + formatNumber(hi) + " m)",
                       formatNumber(*g.body_height_m) + " m");
    }
    if (!reaches(g.swing_height_m)) {
      double h = 0.0;  // the highest apex this leg reaches, to 0.1 mm
      while (h < g.swing_height_m && reaches(h + 1e-4)) h += 1e-4;
      throw ParamError(gaitKey(fields::keyOf(&G::swing_height_m)),
                       "a swing apex every leg reaches above its standing foot (" + leg.name +
                           " reaches " + formatNumber(h) + " m)",
                       formatNumber(g.swing_height_m) + " m");
    }
  }
}

namespace {

// The CoM's floor point and velocity on body segment `seg` at t.
void onSegment(const BodySegment& seg, double t, Eigen::Vector2d* c, Eigen::Vector2d* v) {
  *c = seg.c0_W;
  *v = Eigen::Vector2d::Zero();
  const double len = seg.t1_s - seg.t0_s;
  if (len > 0.0) {
    const double u = std::clamp((t - seg.t0_s) / len, 0.0, 1.0);
    if (seg.smooth) {
      *c = seg.c0_W + smoothStep(u) * (seg.c1_W - seg.c0_W);
      *v = smoothStepDerivative(u) / len * (seg.c1_W - seg.c0_W);
    } else {
      *c = seg.c0_W + u * (seg.c1_W - seg.c0_W);
      *v = (seg.c1_W - seg.c0_W) / len;
    }
  }
}

// The same on a body path: on the segment holding t, the last one starting at or before it.
void onPath(const std::vector<BodySegment>& path, double t, Eigen::Vector2d* c, Eigen::Vector2d* v) {
  auto seg = std::upper_bound(path.begin(), path.end(), t,
                              [](double x, const BodySegment& b) { return x < b.t0_s; });
  if (seg != path.begin()) --seg;
  onSegment(*seg, t, c, v);
}

// Whether a leg standing on footholds[idx] (the last one landed on at t) is in the air at t.
bool swinging(const std::vector<Foothold>& f, std::size_t idx, double t) {
  return t > f[idx].t_lift_s && idx + 1 < f.size();
}

struct OrderScore {
  double margin_m = -std::numeric_limits<double>::infinity();
  double travel_m = std::numeric_limits<double>::infinity();
};

// The trial walk of chooseLegOrder: kOrderTrialCycles crab steps straight in beta.
struct OrderTrial {
  RobotDescription still;
  WalkPlan plan;
  double beta_rad = 0.0;
};

OrderTrial orderTrial(const RobotDescription& d, double beta_rad, double r_m) {
  requireFinite("beta", beta_rad);
  requirePositive("steps.r", r_m);
  // Scored as the sway that waits while a leg swings: the order whose CoM
  // travels least then goes round the feet, and with sway_spread each of its
  // four-foot phases joins two triangles that meet (a diagonal order's CoM
  // travels less, but crosses the body in two four-foot phases a cycle).
  OrderTrial trial{d, straightWalkPlan(kOrderTrialCycles, r_m, beta_rad), beta_rad};
  trial.still.gait.sway_spread = 0.0;
  return trial;
}

// chooseLegOrder's comparison: a larger margin, or one within kOrderTie_m
// whose CoM travels less. It can only turn false as the score's margin falls
// and its travel grows.
bool betterScore(const OrderScore& score, const OrderScore& best) {
  return score.margin_m > best.margin_m + kOrderTie_m ||
         (score.margin_m > best.margin_m - kOrderTie_m && score.travel_m < best.travel_m - kOrderTie_m);
}

// Finite and equal to the bit: a - b is then exactly zero, whatever the signs of zeros.
bool sameFinite(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.allFinite() && std::memcmp(a.data(), b.data(), sizeof(double) * 2) == 0;
}

// The order's trial: its smallest planned margin and the CoM's travel over
// kTrialSamplesPerCycle samples a cycle, each margin plannedMargin(evaluate(s, t))
// computed from the same numbers by the same functions, so the same doubles
// (docs/commands/walk.md#the-gait, "Order"), but
// - the feet in the air are not placed: the margin counts the stance feet only;
// - the support polygon is built again only where a foot lifts or lands;
// - a sample whose polygon and (finite) CoM, to the bit, are the last one's has its
//   margin and adds no travel: the body standing while a leg swings, with sway
//   half of each slot, whose samples are passed over at once;
// - the body segment and the footholds are found by cursors that move on with
//   t, which grows with k (both lists are in time order, as evaluate()'s
//   binary searches need too).
// With `to_beat`, none as soon as the partial score is not betterScore than
// it: the margin is a running minimum and the travel a sum of non-negative
// terms, so the whole trial's score cannot be either.
std::optional<OrderScore> orderScore(const OrderTrial& trial, const std::array<int, kWalkLegs>& order,
                                     const std::optional<OrderScore>& to_beat = std::nullopt) {
  // sway_spread = 0: no body_spread path, the CoM is on s.body alone.
  const GaitSchedule s = planWithOrders(trial.still, trial.plan, {OrderChange{0, order, trial.beta_rad}});
  OrderScore score;
  score.margin_m = std::numeric_limits<double>::infinity();
  score.travel_m = 0.0;
  const int samples = kTrialSamplesPerCycle * std::max(1, s.cycles);
  std::size_t seg = 0;
  std::array<std::size_t, kWalkLegs> foothold{};
  std::array<bool, kWalkLegs> stance{};
  std::vector<Eigen::Vector2d> feet, hull;
  bool have_margin = false;  // the last sample's margin holds while its polygon does
  Eigen::Vector2d last = evaluateBody(s, 0.0).com_W.head<2>();
  const auto sampleTime = [&](int k) { return std::clamp(s.duration_s * k / samples, 0.0, s.duration_s); };
  for (int k = 0; k <= samples; ++k) {
    const double t = sampleTime(k);
    while (seg + 1 < s.body.size() && !(t < s.body[seg + 1].t0_s)) ++seg;
    bool support_changed = k == 0;
    for (int i = 0; i < kWalkLegs; ++i) {
      const std::vector<Foothold>& f = s.footholds[i];
      std::size_t& idx = foothold[i];
      for (; idx + 1 < f.size() && !(t < f[idx + 1].t_land_s); ++idx) support_changed = true;
      const bool down = !swinging(f, idx, t);
      support_changed = support_changed || down != stance[i];
      stance[i] = down;
    }
    if (support_changed) {
      feet.clear();
      for (int i = 0; i < kWalkLegs; ++i)
        if (stance[i]) feet.push_back(s.footholds[i][foothold[i]].p_W.head<2>());
      hull = supportPolygon(feet);
      have_margin = false;
    }
    const BodySegment& body = s.body[seg];
    Eigen::Vector2d c, v;
    onSegment(body, t, &c, &v);
    if (!(have_margin && sameFinite(c, last))) {
      score.margin_m = std::min(score.margin_m, stabilityMargin(hull, c));
      score.travel_m += (c - last).norm();
      last = c;
      have_margin = true;
      if (to_beat && !betterScore(score, *to_beat)) return std::nullopt;
    }
    // A linear segment whose ends are one finite point c0 puts the CoM at
    // c0 + u (+0, +0) at every t in it (u >= +0 as t >= t0; c0 itself if it
    // has no length): the same double. Until the next segment starts, a foot
    // lands or a stance foot lifts, the samples are then this one again.
    if (body.smooth || !sameFinite(body.c0_W, body.c1_W)) continue;
    double until_s = seg + 1 < s.body.size() ? s.body[seg + 1].t0_s : kInf;
    double lift_s = kInf;
    for (int i = 0; i < kWalkLegs; ++i) {
      const std::vector<Foothold>& f = s.footholds[i];
      if (foothold[i] + 1 == f.size()) continue;
      until_s = std::min(until_s, f[foothold[i] + 1].t_land_s);
      if (stance[i]) lift_s = std::min(lift_s, f[foothold[i]].t_lift_s);
    }
    while (k < samples && sampleTime(k + 1) < until_s && sampleTime(k + 1) <= lift_s) ++k;
  }
  return score;
}

// chooseLegOrder, with the winner's score when it was scored (none: no order
// had a margin above -inf, and the first is chosen unscored).
std::pair<std::array<int, kWalkLegs>, std::optional<OrderScore>> bestOrder(const OrderTrial& trial) {
  std::array<int, kWalkLegs> best{0, 1, 2, 3};
  std::optional<OrderScore> best_score;
  std::array<int, 3> rest{1, 2, 3};
  do {
    const std::array<int, kWalkLegs> order{0, rest[0], rest[1], rest[2]};
    const OrderScore to_beat = best_score.value_or(OrderScore{});
    // None: it cannot beat the best so far.
    const std::optional<OrderScore> score = orderScore(trial, order, to_beat);
    if (score && betterScore(*score, to_beat)) {
      best = order;
      best_score = score;
    }
  } while (std::next_permutation(rest.begin(), rest.end()));
  return {best, best_score};
}

// Whether `best` is worth a change from `current` for a new direction: a
// larger margin, or (the margins equal, as sway makes them) a CoM that travels
// kOrderGain less; a smaller gain is not worth the transition.
bool worthChanging(const OrderScore& current, const OrderScore& best) {
  if (best.margin_m > current.margin_m + kOrderMarginGain_m) return true;
  return best.margin_m > current.margin_m - kOrderTie_m &&
         best.travel_m < (1.0 - kOrderTravelGain) * current.travel_m;
}

}  // namespace

GaitSchedule planGait(const RobotDescription& d, const WalkPlan& plan, bool allow_unstable) {
  validate(d, allow_unstable);
  for (std::size_t k = 0; k < plan.steps.size(); ++k) {
    const CrabStep& st = plan.steps[k];
    if (!st.start_W.allFinite() || !st.end_W.allFinite() || !std::isfinite(st.r_m))
      throw ParamError("steps[" + std::to_string(k) + "]", "finite coordinates", "NaN or inf");
  }
  if (!(plan.goal_tolerance_m >= 0.0 && std::isfinite(plan.goal_tolerance_m)))
    requireNonNegative(fields::join(kPlannerSection, fields::keyOf(&PlannerParams::goal_tolerance_m)),
                       plan.goal_tolerance_m);
  for (int k = 0; k < 2; ++k) requireFinite(kGoalKey, plan.goal_W(k));
  if (!d.gait.order.empty()) return planWithOrders(d, plan, {OrderChange{0, resolveOrder(d), 0.0}});
  const double r = plan.steps.empty() || !(plan.steps.front().r_m > 0.0) ? 0.02
                                                                          : plan.steps.front().r_m;
  std::vector<OrderChange> changes;
  for (const auto& [step, beta] : turnSegments(plan)) {
    const OrderTrial trial = orderTrial(d, beta, r);
    const auto [best, best_score] = bestOrder(trial);
    if (changes.empty()) {
      changes.push_back(OrderChange{0, best, beta});
      continue;
    }
    // The rotation of the cyclic order `best` that moves each leg's swing
    // least from its slot in the order before (largest move, then their sum):
    // a leg whose swing moves by m slots stands m quarter cycles longer or
    // shorter once.
    const std::array<int, kWalkLegs>& before = changes.back().order;
    if (!worthChanging(*orderScore(trial, before), best_score ? *best_score : *orderScore(trial, best)))
      continue;
    std::array<int, kWalkLegs> slot_before{};
    for (int j = 0; j < kWalkLegs; ++j) slot_before[before[j]] = j;
    std::array<int, kWalkLegs> chosen = before;
    int chosen_max = kWalkLegs + 1, chosen_sum = 0;
    for (int rot = 0; rot < kWalkLegs; ++rot) {
      std::array<int, kWalkLegs> o{};
      int worst = 0, sum = 0;
      for (int j = 0; j < kWalkLegs; ++j) {
        o[j] = best[(j + rot) % kWalkLegs];
        const int moved = std::abs(j - slot_before[o[j]]);
        worst = std::max(worst, moved);
        sum += moved;
      }
      if (worst < chosen_max || (worst == chosen_max && sum < chosen_sum)) {
        chosen = o;
        chosen_max = worst;
        chosen_sum = sum;
      }
    }
    if (chosen_max == 0) continue;  // the same order: nothing changes
    changes.push_back(OrderChange{step, chosen, beta});
  }
  GaitSchedule s = planWithOrders(d, plan, changes);
  s.order_chosen = true;
  return s;
}

std::vector<std::pair<int, double>> turnSegments(const WalkPlan& plan) {
  const int n = static_cast<int>(plan.steps.size());
  const auto point = [&](int k) {
    return k < n ? plan.steps[static_cast<std::size_t>(k)].start_W : plan.steps.back().end_W;
  };
  const auto direction = [&](int a, int b) {
    const Eigen::Vector2d chord = point(b) - point(a);
    return std::atan2(chord.x(), chord.y());
  };
  if (n == 0) return {{0, 0.0}};
  // Where the direction of the next window of steps leaves the current
  // stretch's by more than the threshold.
  std::vector<int> starts = {0};
  double reference = direction(0, std::min(kTurnWindowSteps, n));
  for (int k = 1; k < n; ++k) {
    if (k - starts.back() < kTurnWindowSteps) continue;
    const double here = direction(k, std::min(k + kTurnWindowSteps, n));
    if (std::abs(wrapAngle(here - reference)) <= kTurnThreshold_rad) continue;
    starts.push_back(k);
    // The new stretch's direction from beyond the turn: the window that
    // found it still straddles the corner.
    const int ahead = std::min(k + kTurnWindowSteps, n);
    reference = ahead < n ? direction(ahead, std::min(ahead + kTurnWindowSteps, n)) : here;
  }
  // Each stretch's order is chosen for its chord (one stretch: the whole plan's).
  std::vector<std::pair<int, double>> segments;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const int end = i + 1 < starts.size() ? starts[i + 1] : n;
    segments.emplace_back(starts[i], direction(starts[i], end));
  }
  return segments;
}

const std::array<int, kWalkLegs>& orderAt(const GaitSchedule& s, int cycle) {
  const std::array<int, kWalkLegs>* order = &s.order;
  for (const OrderChange& c : s.order_changes) {
    if (c.cycle > cycle) break;
    order = &c.order;
  }
  return *order;
}

WalkPlan straightWalkPlan(int steps, double r_m, double beta_rad) {
  WalkPlan plan;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector2d q = p + stepDisplacement(r_m, beta_rad);
    plan.steps.push_back(CrabStep{r_m, beta_rad, p, q});
    p = q;
  }
  plan.goal_W = p;
  return plan;
}

std::array<int, kWalkLegs> chooseLegOrder(const RobotDescription& d, double beta_rad, double r_m) {
  return bestOrder(orderTrial(d, beta_rad, r_m)).first;
}

BodyState evaluateBody(const GaitSchedule& s, double t_s) {
  const double t = std::clamp(t_s, 0.0, s.duration_s);
  Eigen::Vector2d c, v;
  onPath(s.body, t, &c, &v);
  if (!s.body_spread.empty()) {
    // Both paths keep the margin at every time, in convex sets: so does the blend.
    const double w = s.gait.sway_spread;
    Eigen::Vector2d c1, v1;
    onPath(s.body_spread, t, &c1, &v1);
    c = (1.0 - w) * c + w * c1;
    v = (1.0 - w) * v + w * v1;
  }
  BodyState b;
  b.com_W = Eigen::Vector3d(c.x(), c.y(), s.body_height_m + s.com_B_m.z());
  b.p_WB = b.com_W - s.com_B_m;
  b.v_WB = Eigen::Vector3d(v.x(), v.y(), 0.0);
  return b;
}

FootState evaluateFoot(const GaitSchedule& s, int leg, double t_s) {
  const double t = std::clamp(t_s, 0.0, s.duration_s);
  const std::vector<Foothold>& f = s.footholds[leg];
  auto it = std::upper_bound(f.begin(), f.end(), t,
                             [](double v, const Foothold& h) { return v < h.t_land_s; });
  const std::size_t idx = it == f.begin() ? 0 : static_cast<std::size_t>(it - f.begin()) - 1;
  FootState foot;
  foot.foothold = static_cast<int>(idx);
  if (swinging(f, idx, t)) {
    const SwingPoint p = swingPoint(f[idx].p_W, f[idx + 1].p_W, s.gait.swing_height_m, s.swing_s,
                                    t - f[idx].t_lift_s);
    foot.p_W = p.p_W;
    foot.v_W = p.v_W;
    foot.stance = false;
  } else {
    foot.p_W = f[idx].p_W;
    foot.stance = true;
  }
  return foot;
}

GaitState evaluate(const GaitSchedule& s, double t_s) {
  GaitState g;
  g.t_s = std::clamp(t_s, 0.0, s.duration_s);
  const BodyState b = evaluateBody(s, g.t_s);
  g.p_WB = b.p_WB;
  g.v_WB = b.v_WB;
  g.com_W = b.com_W;
  g.cycle = std::max(0, static_cast<int>(std::floor((g.t_s - s.lead_s) / s.gait.cycle_time_s)));
  for (int i = 0; i < kWalkLegs; ++i) {
    g.feet[i] = evaluateFoot(s, i, g.t_s);
    if (!g.feet[i].stance && !g.swing_leg) g.swing_leg = i;
  }
  return g;
}

double plannedMargin(const GaitState& g) {
  std::vector<Eigen::Vector2d> feet;
  for (const FootState& f : g.feet) {
    if (f.stance) feet.push_back(f.p_W.head<2>());
  }
  return stabilityMargin(feet, g.com_W.head<2>(), false);
}

}  // namespace quadtrack
