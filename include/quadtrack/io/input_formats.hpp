#pragma once
// The YAML input formats of io (scenario, planner section, ...), each with the
// field descriptions it is read by: `quadtrack schema NAME` prints the JSON
// Schema generated from them (docs/schemas/NAME.schema.json is that output) and
// the table of keys that docs/formats.md shows between its markers.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/common/fields.hpp"

namespace quadtrack::io {

struct InputFormat {
  std::string name;         // docs/schemas/<name>.schema.json
  std::string title;        // the schema's title
  std::string description;  // the schema's description
  std::vector<fields::FieldInfo> fields;

  nlohmann::ordered_json schema() const;
  /// The markdown table of every key (docs/formats.md).
  std::string keyTable() const;
};

/// io's formats: scenario, planner.
std::vector<InputFormat> inputFormats();

}  // namespace quadtrack::io
