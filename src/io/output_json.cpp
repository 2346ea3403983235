#include "quadtrack/io/output_json.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack::io {

namespace output_detail {

Schema nullable(Schema s) {
  if (!s.contains("type")) return Schema{{"anyOf", Schema::array({std::move(s), Schema{{"type", "null"}}})}};
  Schema& type = s["type"];
  if (type.is_string()) type = Schema::array({type, "null"});
  else if (std::find(type.begin(), type.end(), "null") == type.end()) type.push_back("null");
  if (s.contains("enum") && std::find(s["enum"].begin(), s["enum"].end(), nullptr) == s["enum"].end())
    s["enum"].push_back(nullptr);
  if (s.contains("const")) {  // only(): that value or null
    s["enum"] = Schema::array({s["const"], nullptr});
    s.erase("const");
  }
  return s;
}

Schema bound(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return static_cast<long long>(v);
  return v;
}

Schema counted(Schema items, std::optional<long long> min_items, std::optional<long long> max_items) {
  Schema s{{"type", "array"}, {"items", std::move(items)}};
  if (min_items) s["minItems"] = *min_items;
  if (max_items) s["maxItems"] = *max_items;
  return s;
}

std::string describeText(const char* doc, const char* unit) {
  std::string out = doc;
  if (*unit != '\0') out += (out.empty() ? "[" : " [") + std::string(unit) + "]";
  return out;
}

}  // namespace output_detail

OutputSchema::Schema OutputSchema::schema() const {
  Schema s{{"type", "object"}, {"properties", properties_}};
  if (!required_.empty()) s["required"] = required_;
  s["additionalProperties"] = false;
  return s;
}

nlohmann::ordered_json OutputFormat::schema() const {
  nlohmann::ordered_json s{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
                           {"title", title},
                           {"description", description}};
  s.update(properties());
  for (const auto& [key, section] : sections) s["properties"][key] = section();
  return s;
}

}  // namespace quadtrack::io
