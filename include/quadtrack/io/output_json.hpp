#pragma once
// The two archives of an output description (quadtrack/common/output_fields.hpp):
// OutputJson writes the values as JSON, OutputSchema writes the JSON Schema
// (draft 2020-12) of what OutputJson writes and the docs' table of its keys.
// Both walk the same describe() call, so an output's keys, types, nulls and
// nesting are stated once.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/common/output_fields.hpp"
#include "quadtrack/io/fields_yaml.hpp"

namespace quadtrack::io {

// ------------------------------------------------------------------ values
namespace output_detail {

template <typename T>
struct IsEnumCounts : std::false_type {};
template <typename E>
struct IsEnumCounts<fields::EnumCounts<E>> : std::true_type {};
/// The enum of an EnumCounts (for decltype only).
template <typename E>
E countedEnum(const fields::EnumCounts<E>&);

inline nlohmann::json number(double v, bool finite_or_null) {
  if (finite_or_null && !std::isfinite(v)) return nullptr;
  return v;
}

template <typename T>
nlohmann::json valueJson(const T& v, bool finite_or_null) {
  if constexpr (fields::kIsOptional<T>) {
    if (!v) return nullptr;
    return valueJson(*v, finite_or_null);
  } else if constexpr (std::is_floating_point_v<T>) {
    return number(v, finite_or_null);
  } else if constexpr (std::is_enum_v<T>) {
    return fields::nameOf(v);
  } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string> ||
                       std::is_same_v<T, const char*>) {
    return v;
  } else if constexpr (fields::kIsEigen<T>) {
    nlohmann::json out = nlohmann::json::array();
    if constexpr (T::ColsAtCompileTime == 1) {
      for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(number(v(i), finite_or_null));
    } else {
      for (Eigen::Index r = 0; r < v.rows(); ++r) {
        nlohmann::json row = nlohmann::json::array();
        for (Eigen::Index c = 0; c < v.cols(); ++c) row.push_back(number(v(r, c), finite_or_null));
        out.push_back(std::move(row));
      }
    }
    return out;
  } else if constexpr (IsEnumCounts<T>::value) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& entry : enumNames(decltype(countedEnum(v)){})) out[entry.name] = v[entry.value];
    return out;
  } else if constexpr (outputs::kIsMap<T>) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [key, item] : v) out[key] = valueJson(item, finite_or_null);
    return out;
  } else if constexpr (fields::kIsArray<T> || fields::kIsList<T>) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& item : v) out.push_back(valueJson(item, finite_or_null));
    return out;
  } else {
    static_assert(sizeof(T) == 0, "an output field type without a JSON form");
  }
}

using Schema = nlohmann::ordered_json;

/// `s` also allows null: "type" becomes [type, "null"] (an enum also lists
/// null); a schema without a type (a $ref) becomes anyOf it or null.
Schema nullable(Schema s);
/// The description text: doc, then the unit in brackets.
std::string describeText(const char* doc, const char* unit);

/// What a Field adds to its type's schema.
struct ValueHints {
  bool finite_or_null = false;
  std::optional<double> minimum, maximum;
  const char* except = nullptr;
  const std::vector<const char*>* choices = nullptr;
  bool minimum_open = false, maximum_open = false;  // exclusiveMinimum / exclusiveMaximum
  std::optional<long long> min_items, max_items;    // a std::vector's, not its items'
  std::optional<bool> only;                         // a bool's const
};

/// The hints of a list's item: its bounds, not the list's count.
inline ValueHints itemHints(ValueHints h) {
  h.min_items.reset();
  h.max_items.reset();
  return h;
}

/// A bound as the schema writes it: an integer when it is one.
Schema bound(double v);

/// An array of `items` with minItems and maxItems where given (items()).
Schema counted(Schema items, std::optional<long long> min_items, std::optional<long long> max_items);

template <typename T>
Schema valueSchema(const ValueHints& h) {
  const auto bounded = [&h](Schema s) {
    if (h.minimum) s[h.minimum_open ? "exclusiveMinimum" : "minimum"] = bound(*h.minimum);
    if (h.maximum) s[h.maximum_open ? "exclusiveMaximum" : "maximum"] = bound(*h.maximum);
    return s;
  };
  if constexpr (fields::kIsOptional<T>) {
    return nullable(valueSchema<typename T::value_type>(h));
  } else if constexpr (std::is_same_v<T, bool>) {
    Schema s{{"type", "boolean"}};
    if (h.only) s["const"] = *h.only;
    return s;
  } else if constexpr (std::is_integral_v<T>) {
    Schema s{{"type", "integer"}};
    if (std::is_unsigned_v<T> && !h.minimum) s["minimum"] = 0;
    return bounded(s);
  } else if constexpr (std::is_floating_point_v<T>) {
    return bounded(Schema{{"type", h.finite_or_null ? Schema::array({"number", "null"}) : Schema("number")}});
  } else if constexpr (std::is_same_v<T, std::string> || std::is_same_v<T, const char*>) {
    Schema s{{"type", "string"}};
    if (h.choices != nullptr && !h.choices->empty()) s["enum"] = *h.choices;
    return s;
  } else if constexpr (std::is_enum_v<T>) {
    return Schema{{"type", "string"}, {"enum", fields::namesOf<T>(h.except)}};
  } else if constexpr (fields::kIsEigen<T>) {
    const Schema item = valueSchema<double>(h);
    const auto fixed = [](Schema items, long long n) {
      return Schema{{"type", "array"}, {"items", std::move(items)}, {"minItems", n}, {"maxItems", n}};
    };
    if constexpr (T::ColsAtCompileTime == 1) {
      static_assert(T::RowsAtCompileTime > 0, "an output vector has a fixed size");
      return fixed(item, T::RowsAtCompileTime);
    } else {
      static_assert(T::RowsAtCompileTime > 0 && T::ColsAtCompileTime > 0,
                    "an output matrix has a fixed size");
      return fixed(fixed(item, T::ColsAtCompileTime), T::RowsAtCompileTime);
    }
  } else if constexpr (IsEnumCounts<T>::value) {
    // A count for each name of the enum's table.
    Schema properties = Schema::object();
    for (const std::string& name : fields::namesOf<decltype(countedEnum(T{}))>())
      properties[name] = Schema{{"type", "integer"}, {"minimum", 0}};
    return Schema{{"type", "object"},
                  {"properties", properties},
                  {"required", fields::namesOf<decltype(countedEnum(T{}))>()},
                  {"additionalProperties", false}};
  } else if constexpr (outputs::kIsMap<T>) {
    using V = typename T::value_type::second_type;
    return Schema{{"type", "object"}, {"additionalProperties", valueSchema<V>(h)}};
  } else if constexpr (fields::kIsArray<T>) {
    const long long n = static_cast<long long>(std::tuple_size_v<T>);
    return Schema{{"type", "array"},
                  {"items", valueSchema<typename T::value_type>(h)},
                  {"minItems", n},
                  {"maxItems", n}};
  } else if constexpr (fields::kIsList<T>) {
    return counted(valueSchema<typename T::value_type>(itemHints(h)), h.min_items, h.max_items);
  } else {
    static_assert(sizeof(T) == 0, "an output field type without a schema");
  }
}

}  // namespace output_detail

// ------------------------------------------------------------------ writer
/// Writes what a description describes into a JSON object.
class OutputJson {
 public:
  explicit OutputJson(nlohmann::json* out) : out_(out) {
    if (!out_->is_object()) *out_ = nlohmann::json::object();
  }

  template <typename T>
  void operator()(const outputs::Field<T>& f) {
    if (!f.present_) return;
    (*out_)[f.key] = f.null_ ? nlohmann::json(nullptr)
                             : output_detail::valueJson(*f.value, f.finite_or_null_);
  }
  template <typename Fn>
  void operator()(const outputs::Object<Fn>& o) {
    if (!o.present_) return;
    if (o.null_) {
      (*out_)[o.key] = nullptr;
      return;
    }
    nlohmann::json child = nlohmann::json::object();
    OutputJson a(&child);
    o.fn(a);
    (*out_)[o.key] = std::move(child);
  }
  template <typename T, typename Fn>
  void operator()(const outputs::List<T, Fn>& l) {
    if (!l.present_) return;
    if (l.null_) {
      (*out_)[l.key] = nullptr;
      return;
    }
    nlohmann::json items = nlohmann::json::array();
    for (const T& item : *l.values) {
      nlohmann::json child = nlohmann::json::object();
      OutputJson a(&child);
      l.fn(a, item);
      items.push_back(std::move(child));
    }
    (*out_)[l.key] = std::move(items);
  }
  template <typename Make>
  void operator()(const outputs::Embedded<Make>& e) {
    if (!e.present_) return;
    (*out_)[e.key] = e.null_ ? nlohmann::json(nullptr) : nlohmann::json(e.make());
  }
  template <typename T, typename Fn>
  void operator()(const outputs::Maybe<T, Fn>& m) {
    if (!m.present_) return;
    if (m.null_ || !*m.value) {
      (*out_)[m.key] = nullptr;
      return;
    }
    nlohmann::json child = nlohmann::json::object();
    OutputJson a(&child);
    m.fn(a, **m.value);
    (*out_)[m.key] = std::move(child);
  }
  template <typename S>
  void operator()(const outputs::Params<S>& p) {
    if (!p.present_) return;
    (*out_)[p.key] = p.null_ ? nlohmann::json(nullptr) : fieldsJson(*p.value);
  }

 private:
  nlohmann::json* out_;
};

/// The JSON object `describe(archive)` describes.
template <typename Describe>
nlohmann::json outputJson(Describe&& describe) {
  nlohmann::json out = nlohmann::json::object();
  OutputJson a(&out);
  describe(a);
  return out;
}

// ------------------------------------------------------------------ schema
/// A row of an output's key table (`quadtrack schema NAME --keys`): the key's
/// path (`bad_messages.total`, `legs[i].name`), its schema (the table shows its
/// type, null, bounds and names), unit and doc, whether the key is always
/// there, and whether rows of its own keys follow it.
struct OutputKey {
  std::string path;
  nlohmann::ordered_json schema;
  std::string unit, doc;
  bool always = true;
  bool nested = false;
};

/// The markdown table of `keys`: key, type, unit, allowed, present, description.
std::string keyTable(const std::vector<OutputKey>& keys);

/// Writes the JSON Schema of what a description describes: an object schema
/// whose properties are the keys in their order of description, every key
/// required but those given when(), no other keys; and the rows of its key
/// table, nested keys after their object's.
class OutputSchema {
 public:
  using Schema = nlohmann::ordered_json;

  template <typename T>
  void operator()(const outputs::Field<T>& f) {
    add(f, output_detail::valueSchema<T>({f.finite_or_null_, f.minimum_, f.maximum_, f.except_, &f.choices_,
                                          f.minimum_open_, f.maximum_open_, f.min_items_, f.max_items_,
                                          f.only_}));
  }
  template <typename Fn>
  void operator()(const outputs::Object<Fn>& o) {
    const OutputSchema keys = described(o.fn);
    add(o, keys.schema(), &keys, ".");
  }
  template <typename T, typename Fn>
  void operator()(const outputs::List<T, Fn>& l) {
    const T item{};
    const OutputSchema keys = described([&](OutputSchema& a) { l.fn(a, item); });
    add(l, output_detail::counted(keys.schema(), l.min_items_, l.max_items_), &keys, "[i].");
  }
  template <typename Make>
  void operator()(const outputs::Embedded<Make>& e) {
    add(e, Schema{{"$ref", e.schema}});
  }
  template <typename T, typename Fn>
  void operator()(const outputs::Maybe<T, Fn>& m) {
    const T item{};
    const OutputSchema keys = described([&](OutputSchema& a) { m.fn(a, item); });
    add(m, keys.schema(), &keys, ".");
  }
  template <typename S>
  void operator()(const outputs::Params<S>& p) {
    add(p, p.ref_ != nullptr ? Schema{{"$ref", p.ref_}} : schemaOf(fields::describeTree<S>()));
  }

  /// The object schema of the keys described so far.
  Schema schema() const;
  /// Their key table's rows.
  const std::vector<OutputKey>& keys() const { return keys_; }

  /// The archive once `describe(archive)` has described its keys.
  template <typename Describe>
  static OutputSchema described(Describe&& describe) {
    OutputSchema a;
    describe(a);
    return a;
  }
  /// The object schema of the keys `describe(archive)` describes.
  template <typename Describe>
  static Schema of(Describe&& describe) {
    return described(std::forward<Describe>(describe)).schema();
  }

 private:
  // `nested`: the keys of an object or list item, their rows after its own,
  // their paths joined to its key by `join` ("." or "[i].").
  template <typename D>
  void add(const D& d, Schema s, const OutputSchema* nested = nullptr, const char* join = "") {
    if (d.nullable_) s = output_detail::nullable(std::move(s));
    const std::string text = output_detail::describeText(d.doc_, d.unit_);
    if (!text.empty()) s["description"] = text;
    keys_.push_back({d.key, s, d.unit_, d.doc_, !d.conditional_, nested != nullptr});
    if (nested != nullptr)
      for (OutputKey k : nested->keys_) {
        k.path = d.key + std::string(join) + k.path;
        keys_.push_back(std::move(k));
      }
    properties_[d.key] = std::move(s);
    if (!d.conditional_) required_.push_back(d.key);
  }

  Schema properties_ = Schema::object();
  std::vector<std::string> required_;
  std::vector<OutputKey> keys_;
};

/// A section another component adds to an output when its options were given
/// (walk's `physics`, run's `vision`): its one-line doc and its keys.
struct OutputSection {
  std::string doc;
  OutputSchema keys;
  /// Its schema: the doc, then the object schema of its keys.
  nlohmann::ordered_json schema() const;
};

/// The section `describe` describes, with its one-line doc.
template <typename Describe>
OutputSection outputSection(const char* doc, Describe&& describe) {
  return {doc, OutputSchema::described(std::forward<Describe>(describe))};
}

/// A JSON output of the library (`plan --json`, a results folder's
/// summary.json): docs/schemas/<name>.schema.json is `quadtrack schema <name>`,
/// this document.
struct OutputFormat {
  std::string name;
  std::string title;        // the schema's title: where the output comes from
  std::string description;  // the schema's description
  std::function<OutputSchema()> properties;  // OutputSchema::described(its describe)
  /// The keys another component adds to the object when its options were
  /// given (walk's `physics`, run's `vision`): optional.
  std::vector<std::pair<std::string, std::function<OutputSection()>>> sections = {};

  nlohmann::ordered_json schema() const;
  /// `quadtrack schema NAME --keys`: every key, the sections' after the rest.
  std::string keyTable() const;
};

/// io's outputs: plan, track.
std::vector<OutputFormat> outputFormats();

}  // namespace quadtrack::io
