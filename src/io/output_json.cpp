#include "quadtrack/io/output_json.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "quadtrack/common/format.hpp"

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

nlohmann::ordered_json OutputSection::schema() const {
  nlohmann::ordered_json s{{"description", doc}};
  s.update(keys.schema());
  return s;
}

nlohmann::ordered_json OutputFormat::schema() const {
  nlohmann::ordered_json s{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
                           {"title", title},
                           {"description", description}};
  s.update(properties().schema());
  for (const auto& [key, section] : sections) s["properties"][key] = section().schema();
  return s;
}

std::string OutputFormat::keyTable() const {
  std::vector<OutputKey> keys = properties().keys();
  for (const auto& [key, make] : sections) {
    const OutputSection section = make();
    keys.push_back({key, section.schema(), "", section.doc, false, true});
    for (OutputKey k : section.keys.keys()) {
      k.path = key + "." + k.path;
      keys.push_back(std::move(k));
    }
  }
  return io::keyTable(keys);
}

namespace {

using output_detail::Schema;

// A bound as the table prints it.
std::string boundText(const Schema& v) {
  return v.is_number_integer() || v.is_number_unsigned() ? v.dump() : formatNumber(v.get<double>());
}

// A number's bounds: ">= 0", "> 0", "in [0, 1]", "in (0.75, 1)"; "" for none.
std::string rangeText(const Schema& s) {
  const auto side = [&s](const char* open, const char* closed) -> std::optional<std::pair<bool, Schema>> {
    if (s.contains(open)) return std::make_pair(true, s[open]);
    if (s.contains(closed)) return std::make_pair(false, s[closed]);
    return std::nullopt;
  };
  const auto lo = side("exclusiveMinimum", "minimum"), hi = side("exclusiveMaximum", "maximum");
  if (lo && hi)
    return std::string("in ") + (lo->first ? "(" : "[") + boundText(lo->second) + ", " + boundText(hi->second) +
           (hi->first ? ")" : "]");
  if (lo) return (lo->first ? "> " : ">= ") + boundText(lo->second);
  if (hi) return (hi->first ? "< " : "<= ") + boundText(hi->second);
  return "";
}

// The schema's types but null, and whether null is one.
std::pair<std::vector<std::string>, bool> typesOf(const Schema& s) {
  std::vector<std::string> types;
  bool null = false;
  if (s.contains("type")) {
    const Schema& t = s["type"];
    for (const Schema& one : t.is_array() ? t : Schema::array({t})) {
      if (one == "null") null = true;
      else types.push_back(one.get<std::string>());
    }
  }
  return {types, null};
}

// A list of exactly one count of items (minItems == maxItems).
bool fixedCount(const Schema& s) {
  return s.contains("minItems") && s.contains("maxItems") && s["minItems"] == s["maxItems"];
}

std::string plural(const Schema& item) {
  const std::vector<std::string> types = typesOf(item).first;
  const std::string t = types.empty() ? "" : types.front();
  if (t == "object") return "objects";
  if (t == "array") return "lists";
  if (t == "boolean") return "bools";
  if (t == "string") return item.contains("enum") ? "names" : "strings";
  return t + "s";  // numbers, integers
}

std::string typeText(const Schema& s) {
  if (s.contains("$ref")) return "object (" + s["$ref"].get<std::string>() + ")";
  if (s.contains("anyOf")) return typeText(s["anyOf"][0]) + " or null";  // a $ref or null
  const auto [types, null] = typesOf(s);
  const std::string t = types.empty() ? "" : types.front();
  std::string out = t;
  if (t == "boolean") out = "bool";
  if (t == "string" && s.contains("enum")) out = "name";
  if (t == "array") {
    const Schema& item = s["items"];
    const bool fixed = fixedCount(s);
    if (fixed && typesOf(item).first == std::vector<std::string>{"array"} && item.contains("maxItems"))
      out = s["maxItems"].dump() + "x" + item["maxItems"].dump() + " matrix";
    else if (fixed && !typesOf(item).first.empty() && typesOf(item).first.front() != "object")
      out = s["maxItems"].dump() + " " + plural(item);
    else
      out = "list of " + plural(item);
    if (typesOf(item).second) out += " (each may be null)";
  }
  if (t == "object" && s.contains("additionalProperties") && s["additionalProperties"].is_object())
    out = "map of " + plural(s["additionalProperties"]);
  return null ? out + " or null" : out;
}

// An enum's values but null: "stop, duration, signal".
std::string namesText(const Schema& values) {
  std::string out;
  for (const Schema& v : values)
    if (!v.is_null()) out += (out.empty() ? "" : ", ") + (v.is_string() ? v.get<std::string>() : v.dump());
  return out;
}

// What the values may be beyond their type: names, bounds, item counts.
std::string allowedText(const OutputKey& k) {
  const Schema& s = k.schema.contains("anyOf") ? k.schema["anyOf"][0] : k.schema;
  std::vector<std::string> parts;
  if (s.contains("enum")) parts.push_back(namesText(s["enum"]));
  if (s.contains("const")) parts.push_back("always " + s["const"].dump());
  if (const std::string range = rangeText(s); !range.empty()) parts.push_back(range);
  if (s.contains("items")) {
    const bool fixed = fixedCount(s);
    const bool counted_in_type = fixed && typesOf(s["items"]).first != std::vector<std::string>{"object"};
    if (!counted_in_type) {
      if (fixed) parts.push_back(s["maxItems"].dump() + " items");
      else if (s.contains("minItems") && s.contains("maxItems"))
        parts.push_back(s["minItems"].dump() + " to " + s["maxItems"].dump() + " items");
      else if (s.contains("maxItems")) parts.push_back("at most " + s["maxItems"].dump() + " items");
      else if (s.contains("minItems")) parts.push_back("at least " + s["minItems"].dump() + " items");
    }
    const Schema& item = s["items"];
    if (const std::string range = rangeText(item.contains("items") ? item["items"] : item); !range.empty())
      parts.push_back("each " + range);
    if (item.contains("enum")) parts.push_back("each one of " + namesText(item["enum"]));
  }
  if (s.contains("additionalProperties") && s["additionalProperties"].is_object())
    if (const std::string range = rangeText(s["additionalProperties"]); !range.empty())
      parts.push_back("each " + range);  // a map's values
  // An object whose keys have no rows of their own (a count per name).
  if (!k.nested && s.contains("properties")) {
    std::string names;
    for (const auto& [key, value] : s["properties"].items()) names += (names.empty() ? "" : ", ") + key;
    parts.push_back("keys " + names);
  }
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : "; ") + p;
  return out;
}

}  // namespace

std::string keyTable(const std::vector<OutputKey>& keys) {
  std::string out =
      "| key | type | unit | allowed | present | description |\n"
      "|---|---|---|---|---|---|\n";
  for (const OutputKey& k : keys)
    out += "| `" + markdownCell(k.path) + "` | " + markdownCell(typeText(k.schema)) + " | " + markdownCell(k.unit) +
           " | " + markdownCell(allowedText(k)) + " | " + (k.always ? "always" : "not always") + " | " +
           markdownCell(k.doc) + " |\n";
  return out;
}

}  // namespace quadtrack::io
