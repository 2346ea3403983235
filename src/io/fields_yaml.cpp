#include "quadtrack/io/fields_yaml.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack::io {

namespace detail {

Eigen::Matrix3d readGainMatrix(const YamlNode& node, bool square) {
  node.requireSequence(square ? 3 : -1);
  const bool matrix = node.size() == 3 && node.at(0).isSequence();
  if (!matrix && square) node.at(0).fail("a row of 3 numbers");
  if (!matrix) {
    if (node.size() != 3) node.fail("3 numbers (a diagonal gain) or a 3x3 matrix");
    return node.asVector<3>().asDiagonal();
  }
  Eigen::Matrix3d K;
  for (std::size_t i = 0; i < 3; ++i) K.row(static_cast<Eigen::Index>(i)) = node.at(i).asVector<3>();
  return K;
}

void emitMatrix3(YAML::Emitter& out, const Eigen::Matrix3d& m, bool square) {
  // A diagonal matrix as its diagonal, as the files write gains.
  const Eigen::Matrix3d diagonal = Eigen::Matrix3d(m.diagonal().asDiagonal());
  if (m == diagonal && !square) {
    out << YAML::Flow << YAML::BeginSeq << m(0, 0) << m(1, 1) << m(2, 2) << YAML::EndSeq;
    return;
  }
  // A square matrix (a homography, intrinsics) on one line, rows in brackets.
  out << (square ? YAML::Flow : YAML::Block) << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i)
    out << YAML::Flow << YAML::BeginSeq << m(i, 0) << m(i, 1) << m(i, 2) << YAML::EndSeq;
  out << YAML::EndSeq;
}

}  // namespace detail

namespace {

using fields::Domain;
using fields::FieldInfo;
using json = nlohmann::ordered_json;

json number(double v, bool integer) {
  if (integer) return json(static_cast<long long>(v));
  if (v == std::floor(v) && std::abs(v) < 1e15) return json(static_cast<long long>(v));
  return json(v);
}

// The bounds of a domain as JSON Schema keywords, added to `s`.
void addBounds(json& s, const Domain& d, bool integer) {
  switch (d.kind) {
    case Domain::Kind::kAny: return;
    case Domain::Kind::kPositive: s["exclusiveMinimum"] = 0; return;
    case Domain::Kind::kNonNegative: s["minimum"] = 0; return;
    case Domain::Kind::kInterval: break;
  }
  json range = json::object();
  if (std::isfinite(d.lo)) range[d.lo_open ? "exclusiveMinimum" : "minimum"] = number(d.lo, integer);
  if (std::isfinite(d.hi)) range[d.hi_open ? "exclusiveMaximum" : "maximum"] = number(d.hi, integer);
  if (d.or_zero) {
    s["anyOf"] = json::array({json{{"const", 0}}, range});
  } else {
    s.update(range);
  }
}

std::string description(const FieldInfo& f) {
  std::string out = f.doc;
  if (!f.unit.empty()) out += (out.empty() ? "[" : " [") + f.unit + "]";
  if (f.optional && !f.default_text.empty()) out += (out.empty() ? "default " : "; default ") + f.default_text;
  return out;
}

json fieldSchema(const FieldInfo& f) {
  json s;
  const bool integer = f.type == FieldInfo::Type::kInteger;
  switch (f.type) {
    case FieldInfo::Type::kNumber:
    case FieldInfo::Type::kInteger:
      s["type"] = integer ? "integer" : "number";
      addBounds(s, f.domain, integer);
      break;
    case FieldInfo::Type::kBool: s["type"] = "boolean"; break;
    case FieldInfo::Type::kString:
      s["type"] = "string";
      if (f.domain.non_empty) s["minLength"] = 1;
      break;
    case FieldInfo::Type::kEnum:
      s["type"] = "string";
      s["enum"] = f.names;
      break;
    case FieldInfo::Type::kVector: {
      json item{{"type", f.integer_items ? "integer" : "number"}};
      addBounds(item, f.domain, f.integer_items);
      const int min_items = f.sizes.empty() ? f.rows : *std::min_element(f.sizes.begin(), f.sizes.end());
      const json list{{"type", "array"}, {"items", item}, {"minItems", min_items}, {"maxItems", f.rows}};
      if (f.broadcast) {
        s["oneOf"] = json::array({item, list});
      } else {
        s = list;
      }
      break;
    }
    case FieldInfo::Type::kMatrix: {
      const json row{{"type", "array"}, {"items", {{"type", "number"}}},
                     {"minItems", f.cols}, {"maxItems", f.cols}};
      const json rows{{"type", "array"}, {"items", row}, {"minItems", f.rows}, {"maxItems", f.rows}};
      if (f.square) s = rows;
      else s["oneOf"] = json::array({row, rows});
      break;
    }
    case FieldInfo::Type::kVariant:  // schemaOf makes the mapping a oneOf of its alternatives
      break;
    case FieldInfo::Type::kLimits: {
      const json pair{{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 2},
                      {"maxItems", 2}};
      s = {{"type", "array"}, {"items", pair}, {"minItems", f.rows}, {"maxItems", f.rows}};
      break;
    }
    case FieldInfo::Type::kObject:
      if (f.external && f.children.empty()) s["type"] = "object";  // described elsewhere
      else s = schemaOf(f.children);
      break;
    case FieldInfo::Type::kList: {
      json list{{"type", "array"}};
      if (!f.children.empty()) list["items"] = schemaOf(f.children);
      else list["items"] = {{"type", "string"}};
      if (f.domain.kind == Domain::Kind::kInterval && f.domain.lo > 0)
        list["minItems"] = static_cast<long long>(std::ceil(f.domain.lo));
      if (f.domain.kind == Domain::Kind::kInterval && std::isfinite(f.domain.hi))
        list["maxItems"] = static_cast<long long>(f.domain.hi);
      if (!f.empty_name.empty()) {
        list["minItems"] = 1;
        s["oneOf"] = json::array({json{{"const", f.empty_name}}, list});
      } else {
        s = list;
      }
      break;
    }
  }
  const std::string text = description(f);
  if (!text.empty()) s["description"] = text;
  return s;
}

}  // namespace

json schemaOf(const std::vector<FieldInfo>& tree) {
  // A variant is the whole of its mapping (fields.hpp): one object schema per
  // alternative, its tag a constant.
  for (const FieldInfo& v : tree) {
    if (v.type != FieldInfo::Type::kVariant) continue;
    json branches = json::array();
    for (const FieldInfo& alt : v.children) {
      json tag{{"const", alt.key}};
      if (!alt.doc.empty()) tag["description"] = alt.doc;
      const json fields = schemaOf(alt.children);
      json properties{{v.key, tag}};
      properties.update(fields["properties"]);
      json required = json::array({v.key});
      if (fields.contains("required"))
        for (const auto& k : fields["required"]) required.push_back(k);
      branches.push_back(json{{"type", "object"}, {"properties", properties}, {"required", required},
                              {"additionalProperties", false}});
    }
    return json{{"oneOf", branches}};
  }
  json properties = json::object();
  json required = json::array();
  for (const FieldInfo& f : tree) {
    properties[f.key] = fieldSchema(f);
    if (!f.optional) required.push_back(f.key);
  }
  json s{{"type", "object"}, {"properties", properties}};
  if (!required.empty()) s["required"] = required;
  json together = json::object();  // keys that come together (fields::optionalFlatten)
  for (const FieldInfo& f : tree)
    if (!f.with.empty()) together[f.key] = f.with;
  if (!together.empty()) s["dependentRequired"] = together;
  s["additionalProperties"] = false;
  return s;
}

json schemaDocument(const std::string& title, const std::string& description,
                    const std::vector<FieldInfo>& tree) {
  json s{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
         {"title", title},
         {"description", description}};
  s.update(schemaOf(tree));
  return s;
}

}  // namespace quadtrack::io
