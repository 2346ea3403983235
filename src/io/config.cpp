#include "quadtrack/io/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::io {

namespace {

int readInt(const YamlNode& node, long lo, long hi) {
  const long v = node.asInteger();
  if (v < lo || v > hi)
    node.fail("an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(v);
}

// The optional method keys of the planner section (planner.hpp's EscapeParams,
// NavigationParams); ranges are checked by the core's validate().
void readMethodKeys(const YamlNode& planner, FieldParams* field, PlannerParams* params) {
  if (auto method = planner.optionalChild("method")) {
    const std::string name = method->asString();
    const std::optional<PlannerMethod> m = parseMethod(name);
    if (!m) method->fail("one of " + methodNames(), "'" + name + "'");
    params->method = *m;
  }
  if (auto repulsion = planner.optionalChild("repulsion")) {
    const std::string name = repulsion->asString();
    if (name == repulsionName(Repulsion::kFiras)) {
      field->repulsion = Repulsion::kFiras;
    } else if (name == repulsionName(Repulsion::kGeCui)) {
      field->repulsion = Repulsion::kGeCui;
    } else {
      repulsion->fail(std::string("one of ") + repulsionName(Repulsion::kFiras) + ", " +
                          repulsionName(Repulsion::kGeCui),
                      "'" + name + "'");
    }
  }
  if (auto n = planner.optionalChild("ge_cui_n")) field->ge_cui_n = n->asPositiveDouble();
  if (auto escape = planner.optionalChild("escape")) {
    escape->requireMap({"max_escapes", "stall_window", "stall_progress", "walk_steps",
                        "walk_clearance", "seed"});
    EscapeParams& e = params->escape;
    if (auto v = escape->optionalChild("max_escapes")) e.max_escapes = readInt(*v, 0, 10000);
    if (auto v = escape->optionalChild("stall_window")) e.stall_window = readInt(*v, 10, 1000000);
    if (auto v = escape->optionalChild("stall_progress")) e.stall_progress = v->asPositiveDouble();
    if (auto v = escape->optionalChild("walk_steps")) e.walk_steps = readInt(*v, 1, 1000000);
    if (auto v = escape->optionalChild("walk_clearance")) e.walk_clearance_m = v->asDouble();
    if (auto v = escape->optionalChild("seed")) {
      const long seed = v->asInteger();
      if (seed < 0) v->fail("an integer >= 0");
      e.seed = static_cast<std::uint64_t>(seed);
    }
  }
  if (auto nav = planner.optionalChild("navigation")) {
    nav->requireMap({"kappa", "inflation", "margin", "grid_cell"});
    NavigationParams& n = params->navigation;
    if (auto v = nav->optionalChild("kappa")) n.kappa = v->asDouble();
    if (auto v = nav->optionalChild("inflation")) n.inflation_m = v->asDouble();
    if (auto v = nav->optionalChild("margin")) n.margin_m = v->asDouble();
    if (auto v = nav->optionalChild("grid_cell")) n.grid_cell_m = v->asDouble();
  }
}

void readPlannerSection(const YamlNode& planner, FieldParams* field, PlannerParams* params) {
  planner.requireMap({"eta", "zeta", "q_star", "d_goal_star", "alpha", "epsilon",
                      "max_iterations", "goal_tolerance", "max_step", "method", "repulsion",
                      "ge_cui_n", "escape", "navigation"});
  readMethodKeys(planner, field, params);
  field->eta = planner.child("eta").asPositiveDouble();
  field->zeta = planner.child("zeta").asPositiveDouble();
  field->q_star_m = planner.child("q_star").asPositiveDouble();
  field->d_goal_star_m = planner.child("d_goal_star").asPositiveDouble();
  params->alpha = planner.child("alpha").asPositiveDouble();
  params->epsilon = planner.child("epsilon").asPositiveDouble();
  const YamlNode max_it = planner.child("max_iterations");
  const long iterations = max_it.asInteger();
  if (iterations < 1 || iterations > kMaxPlannerIterations)
    max_it.fail("an integer in [1, " + std::to_string(kMaxPlannerIterations) + "]");
  params->max_iterations = static_cast<int>(iterations);
  params->goal_tolerance_m = planner.child("goal_tolerance").asPositiveDouble();
  params->max_step_m = planner.child("max_step").asPositiveDouble();
}

Scenario readScenario(const YamlNode& root) {
  root.requireMap({"start", "goal", "obstacles", "planner", "steps"});
  Scenario s;
  s.start_W = root.child("start").asVector<2>();
  s.goal_W = root.child("goal").asVector<2>();
  const YamlNode obstacles = root.child("obstacles");
  obstacles.requireSequence();
  const std::size_t count = obstacles.size();  // before each is read: 200 000 took 30 s
  if (count > kMaxObstacles)
    obstacles.fail("at most 10000 obstacles (docs/formats.md, Limits)", std::to_string(count));
  for (std::size_t i = 0; i < count; ++i) {
    const YamlNode o = obstacles.at(i);
    o.requireMap({"center", "radius", "velocity"});
    const double radius = o.child("radius").asDouble();
    if (radius < 0.0) o.child("radius").fail("a radius >= 0 [m]");
    const Eigen::Vector2d velocity =
        o.has("velocity") ? Eigen::Vector2d(o.child("velocity").asVector<2>()) : Eigen::Vector2d::Zero();
    s.obstacles.push_back(CircleObstacle{o.child("center").asVector<2>(), radius, velocity});
  }
  readPlannerSection(root.child("planner"), &s.field, &s.planner);
  const YamlNode steps = root.child("steps");
  steps.requireMap({"r"});
  s.step_r_m = steps.child("r").asPositiveDouble();
  try {
    validate(s);
  } catch (const ParamError& e) {
    rethrowWithLine(root, e);
  }
  return s;
}

Eigen::Matrix3d readGain(const YamlNode& node) {
  node.requireSequence();
  const bool matrix = node.size() == 3 && node.at(0).isSequence();
  if (!matrix) {
    if (node.size() != 3) node.fail("3 numbers (a diagonal gain) or a 3x3 matrix");
    return node.asVector<3>().asDiagonal();
  }
  Eigen::Matrix3d K;
  for (std::size_t i = 0; i < 3; ++i) K.row(static_cast<Eigen::Index>(i)) = node.at(i).asVector<3>();
  return K;
}

// The `leg` section, shared by the leg and robot files (not yet validated).
LegParams readLeg(const YamlNode& leg) {
  leg.requireMap({"a", "joint_limits", "home", "theta_offset"});
  LegParams p;
  p.a_m = leg.child("a").asVector<3>();
  const YamlNode limits = leg.child("joint_limits");
  limits.requireSequence(3);
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Vector2d lim = limits.at(i).asVector<2>();
    p.q_min_rad(static_cast<Eigen::Index>(i)) = lim(0);
    p.q_max_rad(static_cast<Eigen::Index>(i)) = lim(1);
  }
  p.home_rad = leg.child("home").asVector<3>();
  if (auto offset = leg.optionalChild("theta_offset")) p.theta_offset_rad = offset->asVector<3>();
  return p;
}

// A `controller` section (not yet validated); the robot file's has no duration.
ControllerParams readController(const YamlNode& ctrl, bool with_duration) {
  ControllerParams params;
  if (with_duration) {
    ctrl.requireMap({"K", "dt", "duration", "integrator", "max_joint_speed", "damping"});
    params.duration_s = ctrl.child("duration").asPositiveDouble();
  } else {
    ctrl.requireMap({"K", "dt", "integrator", "max_joint_speed", "damping"});
  }
  params.K = readGain(ctrl.child("K"));
  params.dt_s = ctrl.child("dt").asPositiveDouble();
  if (!with_duration) params.duration_s = params.dt_s;
  if (auto integrator = ctrl.optionalChild("integrator")) {
    const std::string name = integrator->asString();
    if (name == "rk4") {
      params.integrator = Integrator::kRk4;
    } else if (name == "euler") {
      params.integrator = Integrator::kEuler;
    } else {
      integrator->fail("'rk4' or 'euler'");
    }
  }
  if (auto speed = ctrl.optionalChild("max_joint_speed"))
    params.max_joint_speed_rad_s = speed->asPositiveDouble();
  if (auto damping = ctrl.optionalChild("damping")) {
    damping->requireMap({"sigma_threshold", "lambda_max"});
    if (auto s = damping->optionalChild("sigma_threshold"))
      params.damping.sigma_threshold_m = s->asPositiveDouble();
    if (auto l = damping->optionalChild("lambda_max"))
      params.damping.lambda_max_m = l->asPositiveDouble();
  }
  return params;
}

LegConfig readLegConfig(const YamlNode& root) {
  root.requireMap({"leg", "controller"});
  LegConfig c;
  c.leg = readLeg(root.child("leg"));

  c.controller = readController(root.child("controller"), true);
  try {
    validate(c.leg);
    validate(c.controller);
  } catch (const ParamError& e) {
    rethrowWithLine(root, e);
  }
  return c;
}

bool readBool(const YamlNode& node) {
  const std::string text = node.asString();
  if (text == "true") return true;
  if (text == "false") return false;
  node.fail("true or false");
}

BodyParams readBody(const YamlNode& body) {
  body.requireMap({"mass", "com", "size", "standing_height"});
  BodyParams b;
  b.mass_kg = body.child("mass").asDouble();
  b.com_B_m = body.child("com").asVector<3>();
  b.size_m = body.child("size").asVector<3>();
  if (auto h = body.optionalChild("standing_height")) b.standing_height_m = h->asDouble();
  return b;
}

GaitParams readGait(const YamlNode& gait) {
  gait.requireMap({"order", "duty_factor", "swing_height", "cycle_time", "sway", "min_margin"});
  GaitParams g;
  const YamlNode order = gait.child("order");
  if (order.isSequence()) {
    for (std::size_t i = 0; i < order.size(); ++i) g.order.push_back(order.at(i).asString());
    if (g.order.empty()) order.fail("'auto' or the four hip names in swing order");
  } else if (order.asString() != "auto") {
    order.fail("'auto' or the four hip names in swing order");
  }
  g.duty_factor = gait.child("duty_factor").asDouble();
  g.swing_height_m = gait.child("swing_height").asDouble();
  g.cycle_time_s = gait.child("cycle_time").asDouble();
  g.sway = readBool(gait.child("sway"));
  g.min_margin_m = gait.child("min_margin").asDouble();
  return g;
}

// hips (with their legs) and body; gait and controller when `walk`.
RobotDescription readRobotDescription(const YamlNode& root, bool walk, bool allow_unstable) {
  // `physics` is quadtrack::physics' own section (physics/physics_config.hpp),
  // read by `walk --physics` and `export mjcf`; `link` is quadtrack::net's
  // (net/link_config.hpp), read by `serve` and `sim`.
  root.requireMap({"leg", "hips", "body", "gait", "controller", "physics", "link"});
  std::optional<LegParams> shared;
  if (auto leg = root.optionalChild("leg")) shared = readLeg(*leg);
  const YamlNode hips = root.child("hips");
  hips.requireSequence();
  RobotDescription d;
  for (std::size_t i = 0; i < hips.size(); ++i) {
    const YamlNode hip = hips.at(i);
    hip.requireMap({"name", "position", "yaw", "mounting", "leg"});
    RobotLeg leg{hip.child("name").asString(), hip.child("position").asVector<3>(),
                 hip.child("yaw").asDouble(), LegParams{}, HipMounting::kZUp};
    if (auto own = hip.optionalChild("leg")) {
      leg.leg = readLeg(*own);
    } else if (shared) {
      leg.leg = *shared;
    } else {
      hip.fail("a 'leg' of its own, or a top-level 'leg' shared by all hips", "neither");
    }
    if (auto mounting = hip.optionalChild("mounting")) {
      const std::string m = mounting->asString();
      if (m == "z_down") {
        leg.mounting = HipMounting::kZDown;
      } else if (m != "z_up") {
        mounting->fail("'z_up' or 'z_down'");
      }
    }
    d.robot.legs.push_back(leg);
  }
  if (walk) {
    d.robot.body = readBody(root.child("body"));
    d.gait = readGait(root.child("gait"));
    d.controller = readController(root.child("controller"), false);
  } else {
    if (auto body = root.optionalChild("body")) d.robot.body = readBody(*body);
    if (auto gait = root.optionalChild("gait")) d.gait = readGait(*gait);
    if (auto ctrl = root.optionalChild("controller")) d.controller = readController(*ctrl, false);
  }
  try {
    validate(d.robot);
    if (walk) validate(d, allow_unstable);
  } catch (const ParamError& e) {
    rethrowWithLine(root, e);
  }
  return d;
}

RobotParams readRobot(const YamlNode& root) {
  return readRobotDescription(root, false, false).robot;
}

YAML::Emitter& emitVector(YAML::Emitter& out, const double* data, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << data[i];
  return out << YAML::EndSeq;
}

void emitPlanner(YAML::Emitter& out, const FieldParams& field, const PlannerParams& planner) {
  out << YAML::Key << "planner" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "eta" << YAML::Value << field.eta;
  out << YAML::Key << "zeta" << YAML::Value << field.zeta;
  out << YAML::Key << "q_star" << YAML::Value << field.q_star_m;
  out << YAML::Key << "d_goal_star" << YAML::Value << field.d_goal_star_m;
  out << YAML::Key << "alpha" << YAML::Value << planner.alpha;
  out << YAML::Key << "epsilon" << YAML::Value << planner.epsilon;
  out << YAML::Key << "max_iterations" << YAML::Value << planner.max_iterations;
  out << YAML::Key << "goal_tolerance" << YAML::Value << planner.goal_tolerance_m;
  out << YAML::Key << "max_step" << YAML::Value << planner.max_step_m;
  // The method keys only when they differ from the defaults, so that a
  // gradient planner's file reads as it always did.
  const PlannerParams defaults;
  const FieldParams field_defaults;
  if (planner.method != defaults.method)
    out << YAML::Key << "method" << YAML::Value << methodName(planner.method);
  if (field.repulsion != field_defaults.repulsion)
    out << YAML::Key << "repulsion" << YAML::Value << repulsionName(field.repulsion);
  if (field.ge_cui_n != field_defaults.ge_cui_n)
    out << YAML::Key << "ge_cui_n" << YAML::Value << field.ge_cui_n;
  const EscapeParams& e = planner.escape;
  const EscapeParams& de = defaults.escape;
  if (e.max_escapes != de.max_escapes || e.stall_window != de.stall_window ||
      e.stall_progress != de.stall_progress || e.walk_steps != de.walk_steps ||
      e.walk_clearance_m != de.walk_clearance_m || e.seed != de.seed) {
    out << YAML::Key << "escape" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "max_escapes" << YAML::Value << e.max_escapes;
    out << YAML::Key << "stall_window" << YAML::Value << e.stall_window;
    out << YAML::Key << "stall_progress" << YAML::Value << e.stall_progress;
    out << YAML::Key << "walk_steps" << YAML::Value << e.walk_steps;
    out << YAML::Key << "walk_clearance" << YAML::Value << e.walk_clearance_m;
    out << YAML::Key << "seed" << YAML::Value << static_cast<unsigned long long>(e.seed);
    out << YAML::EndMap;
  }
  const NavigationParams& n = planner.navigation;
  const NavigationParams& dn = defaults.navigation;
  if (n.kappa != dn.kappa || n.inflation_m != dn.inflation_m || n.margin_m != dn.margin_m ||
      n.grid_cell_m != dn.grid_cell_m) {
    out << YAML::Key << "navigation" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "kappa" << YAML::Value << n.kappa;
    out << YAML::Key << "inflation" << YAML::Value << n.inflation_m;
    out << YAML::Key << "margin" << YAML::Value << n.margin_m;
    out << YAML::Key << "grid_cell" << YAML::Value << n.grid_cell_m;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

PlannerConfig readPlannerConfig(const YamlNode& root) {
  root.requireMap({"planner"});
  PlannerConfig c;
  readPlannerSection(root.child("planner"), &c.field, &c.planner);
  try {
    validate(c.field);
    validate(c.planner);
    validateGoalTolerance(c.field, c.planner);
  } catch (const ParamError& e) {
    rethrowWithLine(root, e);
  }
  return c;
}

}  // namespace

PlannerConfig parsePlannerConfig(const std::string& yaml_text, const std::string& source) {
  return readPlannerConfig(YamlNode::parse(yaml_text, source));
}

PlannerConfig loadPlannerConfig(const std::string& path) {
  return readPlannerConfig(YamlNode::loadFile(path));
}

std::string toYaml(const PlannerConfig& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  emitPlanner(out, c.field, c.planner);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Scenario parseScenario(const std::string& yaml_text, const std::string& source) {
  return readScenario(YamlNode::parse(yaml_text, source));
}

std::vector<std::string> scenarioFiles(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return {path};
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".yaml" || ext == ".yml")) files.push_back(e.path().string());
  }
  if (ec) throw InputError(path, "cannot read folder: " + ec.message());
  if (files.empty()) throw InputError(path, "expected scenario files (*.yaml) in this folder, found none");
  std::sort(files.begin(), files.end());
  return files;
}

Scenario loadScenario(const std::string& path) { return readScenario(YamlNode::loadFile(path)); }

LegConfig parseLegConfig(const std::string& yaml_text, const std::string& source) {
  return readLegConfig(YamlNode::parse(yaml_text, source));
}

LegConfig loadLegConfig(const std::string& path) {
  return readLegConfig(YamlNode::loadFile(path));
}

RobotParams parseRobotConfig(const std::string& yaml_text, const std::string& source) {
  return readRobot(YamlNode::parse(yaml_text, source));
}

RobotParams loadRobotConfig(const std::string& path) {
  return readRobot(YamlNode::loadFile(path));
}

RobotDescription parseWalkingRobot(const std::string& yaml_text, const std::string& source,
                                   bool allow_unstable) {
  return readRobotDescription(YamlNode::parse(yaml_text, source), true, allow_unstable);
}

RobotDescription loadWalkingRobot(const std::string& path, bool allow_unstable) {
  return readRobotDescription(YamlNode::loadFile(path), true, allow_unstable);
}

std::string toYaml(const Scenario& s) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "start" << YAML::Value;
  emitVector(out, s.start_W.data(), 2);
  out << YAML::Key << "goal" << YAML::Value;
  emitVector(out, s.goal_W.data(), 2);
  out << YAML::Key << "obstacles" << YAML::Value << YAML::BeginSeq;
  for (const CircleObstacle& o : s.obstacles) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "center" << YAML::Value;
    emitVector(out, o.center_W.data(), 2);
    out << YAML::Key << "radius" << YAML::Value << o.radius_m;
    if (o.velocity_W_m_s != Eigen::Vector2d::Zero()) {
      out << YAML::Key << "velocity" << YAML::Value;
      emitVector(out, o.velocity_W_m_s.data(), 2);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  emitPlanner(out, s.field, s.planner);
  out << YAML::Key << "steps" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "r"
      << YAML::Value << s.step_r_m << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string toYaml(const LegConfig& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "leg" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "a" << YAML::Value;
  emitVector(out, c.leg.a_m.data(), 3);
  out << YAML::Key << "joint_limits" << YAML::Value << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) {
    const double lim[2] = {c.leg.q_min_rad(i), c.leg.q_max_rad(i)};
    emitVector(out, lim, 2);
  }
  out << YAML::EndSeq;
  out << YAML::Key << "home" << YAML::Value;
  emitVector(out, c.leg.home_rad.data(), 3);
  out << YAML::Key << "theta_offset" << YAML::Value;
  emitVector(out, c.leg.theta_offset_rad.data(), 3);
  out << YAML::EndMap;

  const ControllerParams& k = c.controller;
  out << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "K" << YAML::Value;
  const Eigen::Matrix3d Kd = Eigen::Matrix3d(k.K.diagonal().asDiagonal());
  if (k.K == Kd) {
    const Eigen::Vector3d diag = k.K.diagonal();
    emitVector(out, diag.data(), 3);
  } else {
    out << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d row = k.K.row(i).transpose();
      emitVector(out, row.data(), 3);
    }
    out << YAML::EndSeq;
  }
  out << YAML::Key << "dt" << YAML::Value << k.dt_s;
  out << YAML::Key << "duration" << YAML::Value << k.duration_s;
  out << YAML::Key << "integrator" << YAML::Value << integratorName(k.integrator);
  if (std::isfinite(k.max_joint_speed_rad_s))
    out << YAML::Key << "max_joint_speed" << YAML::Value << k.max_joint_speed_rad_s;
  out << YAML::Key << "damping" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "sigma_threshold" << YAML::Value << k.damping.sigma_threshold_m;
  out << YAML::Key << "lambda_max" << YAML::Value << k.damping.lambda_max_m;
  out << YAML::EndMap << YAML::EndMap << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace quadtrack::io
