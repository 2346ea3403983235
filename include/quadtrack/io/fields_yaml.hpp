#pragma once
// The YAML reader and writer and the JSON Schema of a described params struct
// (quadtrack/common/fields.hpp), generated from its field descriptions: a
// struct's keys, domains and defaults are written once, in its Describe().

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::io {

/// What readFields does with a key the format requires that the mapping leaves out.
enum class Missing {
  kError,  // a file: the key is required
  kKeep,   // keyword arguments (Python's): the value in *s stays, the default they start from
};

/// Reads the mapping `node` into *s: unknown keys are errors, required fields
/// must be there (or keep *s's value, `Missing::kKeep`), optional ones keep
/// *s's value when absent; each value is checked for its type and its domain
/// (the message quotes the file's text). Validation across fields is the
/// caller's (the core's validate()).
template <typename S>
void readFields(const YamlNode& node, S* s, const char* omit = nullptr, Missing missing = Missing::kError);

/// Writes S's fields as keys of the map being emitted: required fields always,
/// optional ones when they differ from the default (so a file written from
/// defaults reads as the format's minimal file); nested maps in flow style.
template <typename S>
void writeFields(YAML::Emitter& out, const S& s, const char* omit = nullptr);

/// A whole file of S's fields, as writeFields writes them, each number with
/// 17 significant digits so that readFields reads the same value back.
template <typename S>
std::string fieldsYaml(const S& s) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  writeFields(out, s);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

/// The same fields as JSON (a results file that holds a params section, as
/// its YAML would): the writer's rule for optional fields, NaN as null.
template <typename S>
nlohmann::json fieldsJson(const S& s);

/// The JSON Schema (draft 2020-12) of a mapping with these fields.
nlohmann::ordered_json schemaOf(const std::vector<fields::FieldInfo>& tree);
/// A whole schema document: $schema, title, description, and schemaOf(tree).
nlohmann::ordered_json schemaDocument(const std::string& title, const std::string& description,
                              const std::vector<fields::FieldInfo>& tree);

// ------------------------------------------------------------------ details
namespace detail {

template <typename S>
void collectKeys(std::vector<std::string>* keys);

/// Whether a descriptor has a key of its own (Flatten, OptionalFlatten and
/// Variant put their fields at their parent's level).
template <typename D>
struct HasKey
    : std::bool_constant<!fields::detail::IsFlatten<D>::value && !fields::detail::IsOptionalFlatten<D>::value &&
                         !fields::detail::IsVariant<D>::value> {};

template <typename M>
struct MemberType;
template <typename S, typename T>
struct MemberType<T S::*> {
  using type = T;
};

template <typename D>
void collectKey(const D& d, std::vector<std::string>* keys) {
  if constexpr (fields::detail::IsFlatten<D>::value) {
    collectKeys<typename MemberType<decltype(d.member)>::type>(keys);
  } else if constexpr (fields::detail::IsOptionalFlatten<D>::value) {
    collectKeys<typename MemberType<decltype(d.member)>::type::value_type>(keys);
  } else if constexpr (fields::detail::IsVariant<D>::value) {
    keys->push_back(d.tag);
    fields::forEachChild(d.alternatives, [&](const auto& alt) {
      fields::forEachChild(alt.children, [&](const auto& c) { collectKey(c, keys); });
    });
  } else {
    keys->push_back(d.key);
  }
}

/// The tag's names of a Variant's alternatives, in their order.
template <typename D>
std::vector<std::string> alternativeNames(const D& d) {
  std::vector<std::string> names;
  fields::forEachChild(d.alternatives, [&](const auto& alt) { names.emplace_back(fields::nameOf(alt.value)); });
  return names;
}

template <typename S>
void collectKeys(std::vector<std::string>* keys) {
  fields::forEach<S>([&](const auto& d) { collectKey(d, keys); });
}

/// Whether the mapping `node` has any of S's keys.
template <typename S>
bool hasAnyKey(const YamlNode& node) {
  std::vector<std::string> keys;
  collectKeys<S>(&keys);
  for (const std::string& k : keys)
    if (node.optionalChild(k.c_str())) return true;
  return false;
}

/// A gain: 3 numbers (its diagonal) or a 3x3 matrix; `square`: the matrix only.
Eigen::Matrix3d readGainMatrix(const YamlNode& node, bool square = false);
/// `square`: as its rows even when diagonal.
void emitMatrix3(YAML::Emitter& out, const Eigen::Matrix3d& m, bool square = false);

template <typename T>
void checkRead(const YamlNode& node, const T& v, const fields::Domain& d, const char* unit) {
  if (!d.contains(static_cast<double>(v))) node.fail(d.expected(fields::kIsInteger<T>, true, unit));
}

/// What a Field says about how its value may be written (fields.hpp: without,
/// broadcast, emptyAs).
struct ReadHints {
  const char* without = nullptr;
  bool broadcast = false;
  const char* empty_name = nullptr;
  bool square = false;
  const std::array<int, 4>* sizes = nullptr;
  int size_count = 0;
  Missing missing = Missing::kError;
};

template <typename T>
T readValue(const YamlNode& node, const fields::Domain& d, const char* unit, const T& current,
            const ReadHints& hints = {}) {
  if constexpr (fields::kIsOptional<T>) {
    using V = typename T::value_type;
    return readValue<V>(node, d, unit, current ? *current : V{}, hints);
  } else if constexpr (std::is_same_v<T, bool>) {
    const std::string text = node.asString();
    if (text == "true") return true;
    if (text == "false") return false;
    node.fail("true or false");
  } else if constexpr (fields::kIsInteger<T>) {
    const long v = node.asInteger();
    checkRead(node, v, d, unit);
    if constexpr (std::is_signed_v<T>) {
      if (v < static_cast<long>(std::numeric_limits<T>::min()) ||
          v > static_cast<long>(std::numeric_limits<T>::max()))
        node.fail("an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
                  std::to_string(std::numeric_limits<T>::max()) + "]");
    } else {
      if (v < 0) node.fail("an integer >= 0");
    }
    return static_cast<T>(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    const double v = node.asDouble();
    checkRead(node, v, d, unit);
    return v;
  } else if constexpr (std::is_same_v<T, std::string>) {
    std::string text = node.asString();
    if (d.non_empty && text.empty()) node.fail(d.text != nullptr ? d.text : "a non-empty string", "''");
    return text;
  } else if constexpr (std::is_enum_v<T>) {
    const std::string name = node.asString();
    const std::optional<T> v = fields::parseAllowed<T>(name, d);
    if (!v)
      node.fail(fields::expectedName(fields::namesOf<T>(d.except), d), "'" + name + "'");
    return *v;
  } else if constexpr (fields::kIsEigen<T>) {
    if constexpr (T::ColsAtCompileTime == 1) {
      if (hints.broadcast && !node.isSequence()) {
        const double one = node.asDouble();
        if (!d.contains(one)) node.fail(d.expected(false, true, unit));
        return T::Constant(one);
      }
      const T v = node.asVector<T::RowsAtCompileTime>();
      if (d.kind != fields::Domain::Kind::kAny || d.text != nullptr)
        for (int i = 0; i < T::RowsAtCompileTime; ++i)
          if (!d.contains(v(i))) node.at(static_cast<std::size_t>(i)).fail(d.expected(false, true, unit));
      return v;
    } else {
      static_assert(T::RowsAtCompileTime == 3 && T::ColsAtCompileTime == 3,
                    "matrices are read as 3x3 gains");
      return readGainMatrix(node, hints.square);
    }
  } else if constexpr (fields::kIsArray<T>) {
    node.requireSequence(hints.size_count == 0 ? static_cast<long>(std::tuple_size_v<T>) : -1);
    const std::size_t count = node.size();
    bool allowed = hints.size_count == 0 && count == std::tuple_size_v<T>;
    for (int i = 0; i < hints.size_count; ++i)
      allowed = allowed || count == static_cast<std::size_t>((*hints.sizes)[static_cast<std::size_t>(i)]);
    if (!allowed) {
      std::string counts;
      for (int i = 0; i < hints.size_count; ++i)
        counts += (i == 0 ? "" : i + 1 == hints.size_count ? " or " : ", ") +
                  std::to_string((*hints.sizes)[static_cast<std::size_t>(i)]);
      node.fail(d.text != nullptr ? std::string(d.text) : counts + " numbers");
    }
    T v{};
    for (std::size_t i = 0; i < count; ++i) v[i] = node.at(i).asDouble();
    // The list as a whole, as validate() names it: "found [100, 400]".
    for (std::size_t i = 0; i < count; ++i)
      if (!d.contains(v[i])) node.fail(d.expected(false, true, unit), fields::formatValue(v));
    return v;
  } else if constexpr (fields::kDescribed<T>) {
    T v = current;
    readFields(node, &v, hints.without, hints.missing);
    return v;
  } else if constexpr (fields::kIsList<T>) {
    using Item = typename T::value_type;
    if (hints.empty_name != nullptr && !node.isSequence()) {
      if (node.asString() == hints.empty_name) return T{};
      node.fail(std::string("'") + hints.empty_name + "' or a list");
    }
    node.requireSequence();
    const std::size_t count = node.size();  // checked before the items are read
    if (d.kind != fields::Domain::Kind::kAny && !d.contains(static_cast<double>(count)))
      node.fail(d.expected(true, true, unit), std::to_string(count));
    T out;
    out.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
      if constexpr (fields::kDescribed<Item>) {
        Item item{};
        readFields(node.at(i), &item, nullptr, hints.missing);
        out.push_back(item);
      } else {
        out.push_back(readValue<Item>(node.at(i), fields::Domain{}, "", Item{}));
      }
    }
    return out;
  } else {
    static_assert(sizeof(T) == 0, "a field type without a YAML reading");
  }
}

template <typename S, typename D>
void readDescriptor(const YamlNode& node, S* s, const D& d, Missing missing) {
  const bool keep = missing == Missing::kKeep;
  if constexpr (fields::detail::IsField<D>::value) {
    auto& value = s->*(d.member);
    const ReadHints hints{d.without_, d.broadcast_, d.empty_name_, d.square_, &d.sizes_,
                          d.size_count_, missing};
    if (d.optional_ || keep) {
      if (auto child = node.optionalChild(d.key))
        value = readValue(*child, d.domain, d.unit_, value, hints);
    } else {
      value = readValue(node.child(d.key), d.domain, d.unit_, value, hints);
    }
  } else if constexpr (fields::detail::IsLimits<D>::value) {
    if (keep && !node.has(d.key)) return;
    const YamlNode list = node.child(d.key);
    auto& lo = s->*(d.lo);
    auto& hi = s->*(d.hi);
    list.requireSequence(lo.size());
    for (Eigen::Index i = 0; i < lo.size(); ++i) {
      const Eigen::Vector2d pair = list.at(static_cast<std::size_t>(i)).asVector<2>();
      lo(i) = pair(0);
      hi(i) = pair(1);
    }
  } else if constexpr (fields::detail::IsFlatten<D>::value) {
    using T = typename MemberType<decltype(d.member)>::type;
    fields::forEach<T>([&](const auto& inner) { readDescriptor(node, &(s->*(d.member)), inner, missing); });
  } else if constexpr (fields::detail::IsOptionalFlatten<D>::value) {
    using T = typename MemberType<decltype(d.member)>::type::value_type;
    auto& value = s->*(d.member);
    if (!hasAnyKey<T>(node)) {
      value.reset();
      return;
    }
    T v = value ? *value : T{};  // one key given: the others are required (they come together)
    fields::forEach<T>([&](const auto& inner) {
      using I = std::decay_t<decltype(inner)>;
      if constexpr (fields::detail::IsField<I>::value) {
        const ReadHints hints{inner.without_, inner.broadcast_, inner.empty_name_, inner.square_,
                              &inner.sizes_, inner.size_count_};
        v.*(inner.member) = readValue(node.child(inner.key), inner.domain, inner.unit_,
                                      v.*(inner.member), hints);
      } else {
        readDescriptor(node, &v, inner, missing);
      }
    });
    value = v;
  } else if constexpr (fields::detail::IsPair<D>::value) {
    if (keep && !node.has(d.key)) return;
    const YamlNode list = node.child(d.key);
    list.requireSequence(2);
    using T = typename D::Type;
    const T a = readValue<T>(list.at(0), fields::Domain{}, d.unit_, s->*(d.first));
    const T b = readValue<T>(list.at(1), fields::Domain{}, d.unit_, s->*(d.second));
    // The pair as a whole: "[width, height] in pixels, each >= 1".
    if (!d.domain.contains(static_cast<double>(a)) || !d.domain.contains(static_cast<double>(b)))
      list.fail(d.domain.expected(fields::kIsInteger<T>, true, d.unit_));
    s->*(d.first) = a;
    s->*(d.second) = b;
  } else if constexpr (fields::detail::IsExternal<D>::value) {
    // Read by the layer that describes it.
  } else if constexpr (fields::detail::IsVariant<D>::value) {
    // The tag first: it says which keys the mapping may have (kept, it is *s's).
    const std::optional<YamlNode> given =
        keep ? node.optionalChild(d.tag) : std::optional<YamlNode>(node.child(d.tag));
    const YamlNode tag = given ? *given : node;
    const std::string name = given ? tag.asString() : std::string(fields::nameOf(s->*(d.member)));
    bool known = false;
    fields::forEachChild(d.alternatives, [&](const auto& alt) {
      if (name != fields::nameOf(alt.value)) return;
      known = true;
      std::vector<std::string> keys{d.tag};
      fields::forEachChild(alt.children, [&](const auto& c) { collectKey(c, &keys); });
      node.requireMap(keys);
      s->*(d.member) = alt.value;
      fields::forEachChild(alt.children, [&](const auto& c) { readDescriptor(node, s, c, missing); });
    });
    if (!known) {
      fields::Domain quoted;
      quoted.quoted = true;
      tag.fail(fields::expectedName(alternativeNames(d), quoted));
    }
  } else {
    if ((d.optional_ || keep) && !node.has(d.key)) return;
    const YamlNode group = node.child(d.key);
    std::vector<std::string> keys;
    fields::forEachChild(d.children, [&](const auto& c) { collectKey(c, &keys); });
    group.requireMap(keys);
    fields::forEachChild(d.children, [&](const auto& c) { readDescriptor(group, s, c, missing); });
  }
}

template <typename T>
bool sameValue(const T& a, const T& b) {
  if constexpr (fields::kIsOptional<T>) {
    if (a && b) return sameValue(*a, *b);
    return !a && !b;
  } else if constexpr (fields::kDescribed<T>) {
    return fields::equal(a, b);
  } else if constexpr (fields::kIsList<T>) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!sameValue(a[i], b[i])) return false;
    return true;
  } else {
    return a == b;
  }
}

template <typename T>
void emitValue(YAML::Emitter& out, const T& v, const char* without = nullptr, bool square = false) {
  if constexpr (fields::kIsOptional<T>) {
    emitValue(out, *v, without);  // writeDescriptor leaves out an empty one
  } else if constexpr (std::is_same_v<T, bool>) {
    out << (v ? "true" : "false");
  } else if constexpr (fields::kIsInteger<T>) {
    if constexpr (std::is_signed_v<T>) {
      out << static_cast<long long>(v);
    } else {
      out << static_cast<unsigned long long>(v);
    }
  } else if constexpr (std::is_floating_point_v<T> || std::is_same_v<T, std::string>) {
    out << v;
  } else if constexpr (std::is_enum_v<T>) {
    out << fields::nameOf(v);
  } else if constexpr (fields::kIsEigen<T>) {
    if constexpr (T::ColsAtCompileTime == 1) {
      out << YAML::Flow << YAML::BeginSeq;
      for (int i = 0; i < T::RowsAtCompileTime; ++i) out << v(i);
      out << YAML::EndSeq;
    } else {
      emitMatrix3(out, v, square);
    }
  } else if constexpr (fields::kIsArray<T>) {
    out << YAML::Flow << YAML::BeginSeq;
    for (const double x : v) out << x;
    out << YAML::EndSeq;
  } else if constexpr (fields::kDescribed<T>) {
    out << YAML::Flow << YAML::BeginMap;
    writeFields(out, v, without);
    out << YAML::EndMap;
  } else if constexpr (fields::kIsList<T>) {
    out << YAML::BeginSeq;
    for (const auto& item : v) emitValue(out, item);
    out << YAML::EndSeq;
  }
}

template <typename S, typename D>
void writeDescriptor(YAML::Emitter& out, const S& s, const S& defaults, const D& d) {
  if constexpr (fields::detail::IsField<D>::value) {
    const auto& value = s.*(d.member);
    if (d.optional_ && sameValue(value, defaults.*(d.member))) return;
    if constexpr (fields::kIsOptional<std::decay_t<decltype(value)>>)
      if (!value) return;
    out << YAML::Key << d.key << YAML::Value;
    if constexpr (fields::kIsList<std::decay_t<decltype(value)>>) {
      if (d.empty_name_ != nullptr && value.empty()) {
        out << d.empty_name_;
        return;
      }
    }
    emitValue(out, value, d.without_, d.square_);
  } else if constexpr (fields::detail::IsLimits<D>::value) {
    out << YAML::Key << d.key << YAML::Value << YAML::BeginSeq;
    for (Eigen::Index i = 0; i < (s.*(d.lo)).size(); ++i)
      out << YAML::Flow << YAML::BeginSeq << (s.*(d.lo))(i) << (s.*(d.hi))(i) << YAML::EndSeq;
    out << YAML::EndSeq;
  } else if constexpr (fields::detail::IsFlatten<D>::value) {
    using T = typename MemberType<decltype(d.member)>::type;
    const T inner_defaults{};
    fields::forEach<T>([&](const auto& inner) {
      writeDescriptor(out, s.*(d.member), inner_defaults, inner);
    });
  } else if constexpr (fields::detail::IsOptionalFlatten<D>::value) {
    using T = typename MemberType<decltype(d.member)>::type::value_type;
    if (const auto& v = s.*(d.member)) {
      fields::forEach<T>([&](const auto& inner) {
        using I = std::decay_t<decltype(inner)>;
        if constexpr (fields::detail::IsField<I>::value) {
          out << YAML::Key << inner.key << YAML::Value;  // all of them: they come together
          emitValue(out, (*v).*(inner.member), inner.without_, inner.square_);
        } else {
          writeDescriptor(out, *v, T{}, inner);
        }
      });
    }
  } else if constexpr (fields::detail::IsPair<D>::value) {
    out << YAML::Key << d.key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    emitValue(out, s.*(d.first));
    emitValue(out, s.*(d.second));
    out << YAML::EndSeq;
  } else if constexpr (fields::detail::IsExternal<D>::value) {
    // Written by the layer that describes it.
  } else if constexpr (fields::detail::IsVariant<D>::value) {
    out << YAML::Key << d.tag << YAML::Value << fields::nameOf(s.*(d.member));
    fields::forEachChild(d.alternatives, [&](const auto& alt) {
      if (alt.value != s.*(d.member)) return;
      fields::forEachChild(alt.children, [&](const auto& c) { writeDescriptor(out, s, defaults, c); });
    });
  } else {
    // An optional section that holds its defaults is left out, as an optional field is.
    if (d.optional_ && !fields::detail::compareDescriptor(s, defaults, "", d)) return;
    out << YAML::Key << d.key << YAML::Value;
    if (!d.block_) out << YAML::Flow;
    out << YAML::BeginMap;
    fields::forEachChild(d.children, [&](const auto& c) { writeDescriptor(out, s, defaults, c); });
    out << YAML::EndMap;
  }
}

template <typename T>
nlohmann::json jsonValue(const T& v) {
  if constexpr (fields::kIsOptional<T>) {
    return v ? jsonValue(*v) : nlohmann::json(nullptr);
  } else if constexpr (std::is_floating_point_v<T>) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  } else if constexpr (std::is_enum_v<T>) {
    return fields::nameOf(v);
  } else if constexpr (fields::kIsEigen<T>) {
    nlohmann::json out = nlohmann::json::array();
    if constexpr (T::ColsAtCompileTime == 1) {
      for (int i = 0; i < T::RowsAtCompileTime; ++i) out.push_back(jsonValue(v(i)));
    } else {
      for (int i = 0; i < T::RowsAtCompileTime; ++i) {
        nlohmann::json row = nlohmann::json::array();
        for (int j = 0; j < T::ColsAtCompileTime; ++j) row.push_back(jsonValue(v(i, j)));
        out.push_back(row);
      }
    }
    return out;
  } else if constexpr (fields::kIsArray<T>) {
    nlohmann::json out = nlohmann::json::array();
    for (const double x : v) out.push_back(jsonValue(x));
    return out;
  } else if constexpr (fields::kDescribed<T>) {
    return fieldsJson(v);
  } else if constexpr (fields::kIsList<T>) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& item : v) out.push_back(jsonValue(item));
    return out;
  } else {
    return nlohmann::json(v);
  }
}

template <typename S, typename D>
void jsonDescriptor(nlohmann::json& out, const S& s, const S& defaults, const D& d) {
  if constexpr (fields::detail::IsField<D>::value) {
    const auto& value = s.*(d.member);
    if (d.optional_ && sameValue(value, defaults.*(d.member))) return;
    out[d.key] = jsonValue(value);
  } else if constexpr (fields::detail::IsLimits<D>::value) {
    nlohmann::json pairs = nlohmann::json::array();
    for (Eigen::Index i = 0; i < (s.*(d.lo)).size(); ++i)
      pairs.push_back({(s.*(d.lo))(i), (s.*(d.hi))(i)});
    out[d.key] = pairs;
  } else if constexpr (fields::detail::IsFlatten<D>::value) {
    using T = typename MemberType<decltype(d.member)>::type;
    const T inner_defaults{};
    fields::forEach<T>([&](const auto& inner) {
      jsonDescriptor(out, s.*(d.member), inner_defaults, inner);
    });
  } else if constexpr (fields::detail::IsOptionalFlatten<D>::value) {
    using T = typename MemberType<decltype(d.member)>::type::value_type;
    if (const auto& v = s.*(d.member))
      fields::forEach<T>([&](const auto& inner) {
        using I = std::decay_t<decltype(inner)>;
        if constexpr (fields::detail::IsField<I>::value) out[inner.key] = jsonValue((*v).*(inner.member));
        else jsonDescriptor(out, *v, T{}, inner);
      });
  } else if constexpr (fields::detail::IsPair<D>::value) {
    out[d.key] = nlohmann::json::array({jsonValue(s.*(d.first)), jsonValue(s.*(d.second))});
  } else if constexpr (fields::detail::IsExternal<D>::value) {
  } else if constexpr (fields::detail::IsVariant<D>::value) {
    out[d.tag] = fields::nameOf(s.*(d.member));
    fields::forEachChild(d.alternatives, [&](const auto& alt) {
      if (alt.value != s.*(d.member)) return;
      fields::forEachChild(alt.children, [&](const auto& c) { jsonDescriptor(out, s, defaults, c); });
    });
  } else {
    if (d.optional_ && !fields::detail::compareDescriptor(s, defaults, "", d)) return;
    nlohmann::json& group = out[d.key];
    group = nlohmann::json::object();
    fields::forEachChild(d.children, [&](const auto& c) { jsonDescriptor(group, s, defaults, c); });
  }
}

}  // namespace detail

template <typename S>
nlohmann::json fieldsJson(const S& s) {
  const S defaults{};
  nlohmann::json out = nlohmann::json::object();
  fields::forEach<S>([&](const auto& d) { detail::jsonDescriptor(out, s, defaults, d); });
  return out;
}

/// `omit`: a key of S this file does not have (the robot file's controller
/// has no duration): unknown there, and not read.
template <typename S>
void readFields(const YamlNode& node, S* s, const char* omit, Missing missing) {
  std::vector<std::string> keys;
  detail::collectKeys<S>(&keys);
  if (omit != nullptr) keys.erase(std::remove(keys.begin(), keys.end(), omit), keys.end());
  bool variant = false;  // a Variant checks its keys itself, once its tag is known
  fields::forEach<S>([&](const auto& d) {
    variant = variant || fields::detail::IsVariant<std::decay_t<decltype(d)>>::value;
  });
  if (!variant) node.requireMap(keys);
  fields::forEach<S>([&](const auto& d) {
    using D = std::decay_t<decltype(d)>;
    if constexpr (detail::HasKey<D>::value)
      if (omit != nullptr && std::string_view(d.key) == omit) return;
    detail::readDescriptor(node, s, d, missing);
  });
}

template <typename S>
void writeFields(YAML::Emitter& out, const S& s, const char* omit) {
  const S defaults{};
  fields::forEach<S>([&](const auto& d) {
    using D = std::decay_t<decltype(d)>;
    if constexpr (detail::HasKey<D>::value)
      if (omit != nullptr && std::string_view(d.key) == omit) return;
    detail::writeDescriptor(out, s, defaults, d);
  });
}

}  // namespace quadtrack::io
