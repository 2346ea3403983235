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

Scenario readScenario(const YamlNode& root, Scenario s = {}, Missing missing = Missing::kError) {
  readFields(root, &s, nullptr, missing);
  withLines(root, [&] { validate(s); });
  return s;
}

LegConfig readLegConfig(const YamlNode& root, LegConfig c = {}, Missing missing = Missing::kError) {
  readFields(root, &c, nullptr, missing);
  withLines(root, [&] {
    validate(c.leg);
    validate(c.controller);
  });
  return c;
}

std::string hipKey(std::size_t i) {
  return fields::Path(fields::Path(fields::keyOf(&RobotParams::legs)), i).str();
}

// hips (with their legs), body and servos; gait and controller too when `walk`
// (then required). A hip without a leg of its own gets the shared one.
RobotDescription readRobotDescription(const YamlNode& root, bool walk, bool allow_unstable) {
  if (walk) {
    root.child(fields::keyOf(&RobotParams::body));
    root.child(fields::keyOf(&RobotDescription::gait));
    root.child(fields::keyOf(&RobotDescription::controller));
  }
  RobotFile file;
  readFields(root, &file);
  RobotDescription& d = file.description;
  const YamlNode hips = root.child(fields::keyOf(&RobotParams::legs));
  std::vector<bool> own(d.robot.legs.size(), false);
  for (std::size_t i = 0; i < d.robot.legs.size(); ++i) {
    own[i] = hips.at(i).has(kLegSection);
    if (own[i]) continue;
    if (!file.leg)
      hips.at(i).fail("a 'leg' of its own, or a top-level 'leg' shared by all hips", "neither");
    d.robot.legs[i].leg = *file.leg;
  }
  withLines(root, [&] {
    if (file.leg) validate(*file.leg);
    for (std::size_t i = 0; i < d.robot.legs.size(); ++i) {
      if (!own[i]) continue;
      try {
        validate(d.robot.legs[i].leg);
      } catch (const ParamError& e) {  // the hip's own leg: its whole path
        throw ParamError(hipKey(i) + "." + e.key(), e.expected(), e.found());
      }
    }
    validate(d.robot);
    if (walk) validate(d, allow_unstable);
  });
  return d;
}

RobotParams readRobot(const YamlNode& root) {
  return readRobotDescription(root, false, false).robot;
}


PlannerConfig readPlannerConfig(const YamlNode& root, PlannerConfig c = {},
                                Missing missing = Missing::kError) {
  readFields(root, &c, nullptr, missing);
  withLines(root, [&] {
    validate(c.field);
    validate(c.planner);
    validateGoalTolerance(c.field, c.planner);
  });
  return c;
}

}  // namespace

PlannerConfig parsePlannerConfig(const std::string& yaml_text, const std::string& source) {
  return readPlannerConfig(YamlNode::parse(yaml_text, source));
}

PlannerConfig parsePlannerConfigOver(const PlannerConfig& base, const std::string& yaml_text,
                                     const std::string& source) {
  return readPlannerConfig(YamlNode::parse(yaml_text, source), base, Missing::kKeep);
}

PlannerConfig loadPlannerConfig(const std::string& path) {
  return readPlannerConfig(YamlNode::loadFile(path));
}

std::string toYaml(const PlannerConfig& c) { return fieldsYaml(c); }

Scenario parseScenario(const std::string& yaml_text, const std::string& source) {
  return readScenario(YamlNode::parse(yaml_text, source));
}

Scenario parseScenarioOver(const Scenario& base, const std::string& yaml_text, const std::string& source) {
  return readScenario(YamlNode::parse(yaml_text, source), base, Missing::kKeep);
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

LegConfig parseLegConfigOver(const LegConfig& base, const std::string& yaml_text, const std::string& source) {
  return readLegConfig(YamlNode::parse(yaml_text, source), base, Missing::kKeep);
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

std::string toYaml(const Scenario& s) { return fieldsYaml(s); }

std::string toYaml(const RobotDescription& d) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  // Every section is written, even when it holds the defaults: walk needs them.
  const auto section = [&out](const char* key, const auto& value, const char* omit) {
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
    writeFields(out, value, omit);
    out << YAML::EndMap;
  };
  // The shared leg is the default one: a hip whose leg is the default leaves
  // its own out (the writer's rule for optional fields) and reads it back.
  section(kLegSection, LegParams{}, nullptr);
  out << YAML::Key << fields::keyOf(&RobotParams::legs) << YAML::Value << YAML::BeginSeq;
  for (const RobotLeg& leg : d.robot.legs) {
    out << YAML::Flow << YAML::BeginMap;
    writeFields(out, leg);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  section(fields::keyOf(&RobotParams::body), d.robot.body, nullptr);
  section(fields::keyOf(&RobotParams::servos), d.robot.servos, nullptr);
  section(fields::keyOf(&RobotDescription::gait), d.gait, nullptr);
  section(fields::keyOf(&RobotDescription::controller), d.controller,
          fields::keyOf(&ControllerParams::duration_s));
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string toYaml(const LegConfig& c) { return fieldsYaml(c); }

}  // namespace quadtrack::io
