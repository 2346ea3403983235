#pragma once
// Output descriptions (STYLE.md §12-13, docs/CONTRIBUTING.md "Adding an output
// field"): what a command prints with --json, or writes as a JSON file, is
// listed once, in a function
//
//   template <typename Archive>
//   void describe(Archive& a, const PlanResult& r, std::size_t steps) {
//     a(outputs::field("iterations", r.iterations).doc("descent steps taken"));
//     a(outputs::field("escapes", r.escapes).when(r.method == PlannerMethod::kEscape));
//     a(outputs::object("navigation", [&](auto& n) { ... }).doc("..."));
//   }
//
// naming each key, its value, unit and one-line doc, its bounds (in, above,
// below, ...) and item count (items, of a vector or of a list of objects),
// and whether the key is always there (when), may be null (std::optional,
// nullUnless, finiteOrNull) or holds a nested object or a list of objects.
// io's archives turn the same call into the JSON value (io::OutputJson) and
// into its JSON Schema (io::OutputSchema): the writer and the schema cannot
// disagree. The types say
// the rest: an enum gives its name table (fields::enumNames), a fixed-size
// Eigen vector or std::array its item count, std::optional its null. Eigen and
// std only: the describing code belongs to whichever layer has the result.
//
// A descriptor points at the value it describes: made and passed in one
// statement, a(field(...)), never kept.

#include <Eigen/Core>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "quadtrack/common/fields.hpp"

namespace quadtrack::outputs {

namespace detail {
template <typename T>
struct IsVector : std::false_type {};
template <typename V>
struct IsVector<std::vector<V>> : std::true_type {};
template <typename V>
struct IsVector<std::vector<std::pair<std::string, V>>> : std::false_type {};  // a map (kIsMap)
template <typename V>
struct IsVector<std::optional<V>> : IsVector<V> {};
/// A std::vector (or an optional one) that is a list, not a map's pairs.
template <typename T>
constexpr bool kIsVector = IsVector<T>::value;
}  // namespace detail

/// What every descriptor carries: its key, doc, unit, and the conditions of
/// its presence and of its null.
template <typename Self>
struct Common {
  const char* key = nullptr;
  const char* doc_ = "";
  const char* unit_ = "";
  bool present_ = true;      // the key is written (when())
  bool conditional_ = false; // when() was given: the schema does not require the key
  bool null_ = false;        // null is written instead of the value (nullUnless())
  bool nullable_ = false;    // the schema allows null

  Self& self() { return static_cast<Self&>(*this); }
  Self& doc(const char* d) { doc_ = d; return self(); }
  Self& unit(const char* u) { unit_ = u; return self(); }
  /// The key is there only when `present` (e.g. a method's own results).
  Self& when(bool present) {
    present_ = present;
    conditional_ = true;
    return self();
  }
  /// The value, or null when `!given` (what was not computed); the schema allows null.
  Self& nullUnless(bool given) {
    null_ = !given;
    nullable_ = true;
    return self();
  }
};

/// The item count of a list (items()): a std::vector field's, or a list of
/// objects' (the schema's minItems and maxItems).
template <typename Self>
struct ItemCount {
  std::optional<long long> min_items_, max_items_;
  /// `min` to `max` items (a robot's legs: 2 to kMaxHips where listed); a
  /// fixed-size type (Eigen, std::array) has its count from the type.
  Self& items(long long min, long long max) {
    static_assert(Self::kCounted, "items() is for a std::vector (or an optional one) or a list");
    min_items_ = min;
    max_items_ = max;
    return static_cast<Self&>(*this);
  }
  /// Exactly `n` items (a gait's order: one name per leg).
  Self& items(long long n) { return items(n, n); }
};

/// A value: bool, integer, floating point, std::string, an enum with a name
/// table, a fixed-size Eigen vector or matrix, std::array, std::vector or
/// std::map<std::string, T> of these (an object of those keys; also a
/// std::vector of (name, T) pairs), std::optional of any of them (null when
/// empty).
template <typename T>
struct Field : Common<Field<T>>, ItemCount<Field<T>> {
  static constexpr bool kCounted = detail::kIsVector<T>;
  const T* value = nullptr;
  bool finite_or_null_ = false;  // non-finite numbers (elements) are written null
  std::optional<double> minimum_, maximum_;  // the schema's bounds of a number (of each element)
  bool minimum_open_ = false, maximum_open_ = false;  // a bound itself excluded (above(), below())
  std::optional<bool> only_;     // a bool that is always this value where written
  const char* except_ = nullptr; // an enum name this output never gives
  std::vector<const char*> choices_;  // a string's only values
  /// A number that is null when not finite (+inf: no obstacle; NaN: not
  /// defined); for a vector, each element.
  Field& finiteOrNull() {
    finite_or_null_ = true;
    if constexpr (std::is_floating_point_v<T>) this->nullable_ = true;
    return *this;
  }
  Field& nonNegative() { return atLeast(0.0); }
  /// Above 0 (a time step, a mass), as fields::Field::positive() for input.
  Field& positive() { return above(0.0); }
  /// Within [lo, hi] (a fraction, an angle in (-pi, pi]).
  Field& in(double lo, double hi) { return atLeast(lo).atMost(hi); }
  /// One bound of each side holds: the last given for that side.
  Field& atLeast(double lo) { return lower(lo, false); }
  Field& atMost(double hi) { return upper(hi, false); }
  /// Strictly above `lo` (a duty factor above 0.75: a four-foot phase).
  Field& above(double lo) { return lower(lo, true); }
  /// Strictly below `hi` (a margin below 1).
  Field& below(double hi) { return upper(hi, true); }
  /// A bool that is `v` wherever the key is written (`valid`: an invalid
  /// certificate is bad input; a key present only when it held).
  Field& only(bool v) {
    static_assert(std::is_same_v<T, bool>, "only() is for a bool");
    only_ = v;
    return *this;
  }
  /// A string that is one of these names (a frame: "floor" or "image").
  Field& choices(std::initializer_list<const char*> names) {
    choices_.assign(names.begin(), names.end());
    return *this;
  }
  template <typename E = T>
  Field& except(E v) {
    static_assert(std::is_enum_v<E>, "except() is for enums");
    except_ = fields::nameOf(v);
    return *this;
  }

 private:
  Field& lower(double lo, bool exclusive) {
    minimum_ = lo;
    minimum_open_ = exclusive;
    return *this;
  }
  Field& upper(double hi, bool exclusive) {
    maximum_ = hi;
    maximum_open_ = exclusive;
    return *this;
  }
};

template <typename T>
Field<T> field(const char* key, const T& value) {
  Field<T> f;
  f.key = key;
  f.value = &value;
  return f;
}

/// A nested object whose keys `fn(archive)` describes.
template <typename Fn>
struct Object : Common<Object<Fn>> {
  Fn fn;
  explicit Object(Fn f) : fn(std::move(f)) {}
};

template <typename Fn>
Object<Fn> object(const char* key, Fn fn) {
  Object<Fn> o(std::move(fn));
  o.key = key;
  return o;
}

/// A list of objects, one per item of `items`, each described by
/// `fn(archive, item)`; the schema's item is described from a default item.
/// `.items(min, max)`: how many there may be.
template <typename T, typename Fn>
struct List : Common<List<T, Fn>>, ItemCount<List<T, Fn>> {
  static constexpr bool kCounted = true;
  const std::vector<T>* values = nullptr;
  Fn fn;
  explicit List(Fn f) : fn(std::move(f)) {}
};

template <typename T, typename Fn>
List<T, Fn> list(const char* key, const std::vector<T>& items, Fn fn) {
  List<T, Fn> l(std::move(fn));
  l.key = key;
  l.values = &items;
  return l;
}

/// Another output, whole, as the value of `key` (run's `plan` is `plan
/// --json`'s object): `make()` gives it as that output's writer does, and the
/// schema refers to that output's schema, `schema` (plan.schema.json).
template <typename Make>
struct Embedded : Common<Embedded<Make>> {
  Make make;
  const char* schema = nullptr;
  explicit Embedded(Make m) : make(std::move(m)) {}
};

template <typename Make>
Embedded<Make> embedded(const char* key, const char* schema, Make make) {
  Embedded<Make> e(std::move(make));
  e.key = key;
  e.schema = schema;
  return e;
}

/// An object or null: null when `value` is empty, else the keys
/// `fn(archive, *value)` describes; the schema's from a default T.
template <typename T, typename Fn>
struct Maybe : Common<Maybe<T, Fn>> {
  const std::optional<T>* value = nullptr;
  Fn fn;
  explicit Maybe(Fn f) : fn(std::move(f)) { this->nullable_ = true; }
};

template <typename T, typename Fn>
Maybe<T, Fn> maybe(const char* key, const std::optional<T>& value, Fn fn) {
  Maybe<T, Fn> m(std::move(fn));
  m.key = key;
  m.value = &value;
  return m;
}

/// A described params struct (fields.hpp) as its file would hold it: the
/// section's keys and schema come from its Describe(); `ref`: its schema is
/// an input format's (`planner.schema.json#/properties/planner`).
template <typename S>
struct Params : Common<Params<S>> {
  const S* value = nullptr;
  const char* ref_ = nullptr;
  Params& ref(const char* schema) { ref_ = schema; return *this; }
};

template <typename S>
Params<S> params(const char* key, const S& value) {
  static_assert(fields::kDescribed<S>, "params() is for structs with a Describe()");
  Params<S> p;
  p.key = key;
  p.value = &value;
  return p;
}

/// The name of item `index` of `items` (a robot's legs), or "" for an index
/// they lack: a schema is described from default values, whose lists are empty.
template <typename T>
std::string nameAt(const std::vector<T>& items, int index) {
  return index >= 0 && static_cast<std::size_t>(index) < items.size() ? items[static_cast<std::size_t>(index)].name
                                                                      : std::string();
}

namespace detail {
template <typename T>
struct IsStdMap : std::false_type {};
template <typename V>
struct IsStdMap<std::map<std::string, V>> : std::true_type {};
template <typename V>
struct IsStdMap<std::vector<std::pair<std::string, V>>> : std::true_type {};
}  // namespace detail

template <typename T>
constexpr bool kIsMap = detail::IsStdMap<T>::value;

}  // namespace quadtrack::outputs
