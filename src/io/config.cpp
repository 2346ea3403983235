#include "quadtrack/io/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "quadtrack/common/bounds.hpp"
#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::io {

namespace {

Scenario readScenario(const YamlNode& root) {
  Scenario s;
  readFields(root, &s);
  try {
    validate(s);
  } catch (const ParamError& e) {
    rethrowWithLine(root, e);
  }
  return s;
}

// The `leg` section, shared by the leg and robot files (not yet validated).
LegParams readLeg(const YamlNode& leg) {
  LegParams p;
  readFields(leg, &p);
  return p;
}

// A `controller` section (not yet validated); the robot file's has no duration.
ControllerParams readController(const YamlNode& ctrl, bool with_duration) {
  ControllerParams params;
  if (with_duration) {
    readFields(ctrl, &params);
  } else {
    readFields(ctrl, &params, fields::keyOf(&ControllerParams::duration_s));
    params.duration_s = params.dt_s;
  }
  return params;
}

LegConfig readLegConfig(const YamlNode& root) {
  LegConfig c;
  readFields(root, &c);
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

// The `servos` section: joints 1..3 of every leg, a number (all three) or
// three numbers per key (leg/robot.hpp's ServoParams).
ServoParams readServos(const YamlNode& servos) {
  servos.requireMap({"max_speed", "max_torque"});
  ServoParams p;
  const auto read = [&servos](const char* key, Eigen::Vector3d& value) {
    const std::optional<YamlNode> n = servos.optionalChild(key);
    if (!n) return;
    value = n->isSequence() ? Eigen::Vector3d(n->asVector<3>())
                            : Eigen::Vector3d::Constant(n->asPositiveDouble());
  };
  read("max_speed", p.max_speed_rad_s);
  read("max_torque", p.max_torque_N_m);
  return p;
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
  root.requireMap({"leg", "hips", "body", "gait", "controller", "physics", "servos", "link"});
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
  if (auto servos = root.optionalChild("servos")) d.robot.servos = readServos(*servos);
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


PlannerConfig readPlannerConfig(const YamlNode& root) {
  PlannerConfig c;
  readFields(root, &c);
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
  writeFields(out, c);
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
  writeFields(out, s);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string toYaml(const LegConfig& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  writeFields(out, c);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace quadtrack::io
