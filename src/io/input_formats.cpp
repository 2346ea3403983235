#include "quadtrack/io/input_formats.hpp"

#include "quadtrack/io/config.hpp"
#include "quadtrack/io/fields_yaml.hpp"

namespace quadtrack::io {

nlohmann::ordered_json InputFormat::schema() const {
  return schemaDocument(title, description, fields);
}

std::string InputFormat::keyTable() const { return fields::keyTable(fields, ""); }

std::vector<InputFormat> inputFormats() {
  return {
      {"scenario", "scenario YAML",
       "A world for the planner (docs/formats.md#scenario): floor positions in metres. The "
       "program also checks what a schema cannot: the start and goal outside every obstacle, a "
       "goal tolerance above epsilon/zeta.",
       fields::describeTree<Scenario>()},
      {"planner", "planner YAML",
       "A file holding only a scenario's planner section, as tune planner --out writes it and "
       "--planner reads it (docs/formats.md#planner-section).",
       fields::describeTree<PlannerConfig>()},
      {"leg", "leg YAML",
       "A leg and its controller (docs/formats.md#leg): lengths in metres, angles in radians, "
       "gains in 1/s. The program also checks what a schema cannot: K symmetric positive "
       "definite, min < max, the home within the limits, duration >= dt.",
       fields::describeTree<LegConfig>()},
      {"robot", "robot YAML",
       "A robot of legs at hips of the body frame (docs/commands/walk.md#the-robot-file), for "
       "reach --robot (leg and hips) and walk (also body, gait and controller). Hip names must "
       "differ; the program also checks what a schema cannot: four hips for walk, home feet "
       "below the hips and on one plane, hips and feet apart, a reachable swing apex, duty "
       "factor >= 0.75 unless --allow-unstable.",
       fields::describeTree<RobotFile>()},
  };
}

}  // namespace quadtrack::io
