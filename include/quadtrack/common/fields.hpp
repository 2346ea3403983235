#pragma once
// Field descriptions (STYLE.md §12, docs/CONTRIBUTING.md "Adding a configuration
// field"): each params struct lists its fields once, in a static
//
//   template <typename Archive> static void Describe(Archive& a) {
//     a(fields::field("max_escapes", &EscapeParams::max_escapes).in(0, 10000).doc("..."));
//   }
//
// naming the YAML key, the member, its unit, its domain (range or allowed
// values), whether the file may omit it, and a one-line doc; the default is the
// struct's initialiser. From that one list come validation (here), equality
// (here), the key tables and the description tree (describeTree, here), and in
// io/ the YAML reader and writer and the JSON Schema. Eigen and std only.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::fields {

// ---------------------------------------------------------------- enum names
/// One entry of an enum's name table. Each enum E has one table, returned by a
/// function `enumNames(E)` found by argument-dependent lookup.
template <typename E>
struct EnumName {
  E value;
  const char* name;
};

template <typename E>
const char* nameOf(E value) {
  for (const auto& entry : enumNames(E{}))
    if (entry.value == value) return entry.name;
  return "unknown";
}

template <typename E>
std::optional<E> parseName(std::string_view name) {
  for (const auto& entry : enumNames(E{}))
    if (name == entry.name) return entry.value;
  return std::nullopt;
}

/// "gradient, escape, navigation": the names, for messages.
template <typename E>
std::string joinNames() {
  std::string out;
  for (const auto& entry : enumNames(E{})) {
    if (!out.empty()) out += ", ";
    out += entry.name;
  }
  return out;
}

template <typename E>
std::vector<std::string> namesOf(const char* except = nullptr) {
  std::vector<std::string> out;
  for (const auto& entry : enumNames(E{}))
    if (except == nullptr || std::string_view(entry.name) != except) out.emplace_back(entry.name);
  return out;
}

/// A count for each value of enum E, indexed by the enum (its name table
/// gives the values and their order), not by a position and a comment.
template <typename E>
struct EnumCounts {
  static constexpr std::size_t kSize = std::tuple_size_v<std::decay_t<decltype(enumNames(E{}))>>;
  std::array<long, kSize> counts{};

  static std::size_t index(E value) {
    std::size_t i = 0;
    for (const auto& entry : enumNames(E{})) {
      if (entry.value == value) return i;
      ++i;
    }
    return i;  // not in the table: out of range, at() below throws
  }
  long& operator[](E value) { return counts.at(index(value)); }
  long operator[](E value) const { return counts.at(index(value)); }
  EnumCounts& operator+=(const EnumCounts& other) {
    for (std::size_t i = 0; i < kSize; ++i) counts[i] += other.counts[i];
    return *this;
  }
};

// ---------------------------------------------------------------- domains
/// The values a number (or each number of a vector, or a list's item count) may take.
struct Domain {
  enum class Kind { kAny, kPositive, kNonNegative, kInterval };
  Kind kind = Kind::kAny;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool or_zero = false;          // 0 also allowed ("0 (automatic) or ...")
  const char* noun = nullptr;    // "a fraction" in "a fraction in (0, 1)"
  const char* text = nullptr;    // the whole expected text, when given
  bool non_empty = false;        // a string: not ""
  // An enum: a name of its table this file may not give (a detection's role
  // `unknown` in a palette), and whether messages quote the names.
  const char* except = nullptr;
  bool quoted = false;

  bool contains(double v) const {
    if (std::isnan(v)) return false;
    if (or_zero && v == 0.0) return true;
    switch (kind) {
      case Kind::kAny: return std::isfinite(v);
      case Kind::kPositive: return std::isfinite(v) && v > 0.0;
      case Kind::kNonNegative: return std::isfinite(v) && v >= 0.0;
      case Kind::kInterval:
        return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    }
    return false;
  }
  /// The expected text of a message. `integer`: the value is an integer;
  /// `read`: a reader already found a finite number, so "finite" goes unsaid.
  std::string expected(bool integer, bool read, const char* unit) const;
};

/// What a message expects of an enum's name: the domain's text when given;
/// with a noun, "one of <noun>: a, b, c"; quoted, "'a' or 'b'" for two names
/// and "one of 'a', 'b', 'c'" for more; else "one of a, b, c".
std::string expectedName(const std::vector<std::string>& names, const Domain& d);

/// The value of E named `name` that domain `d` allows (not its except()), or
/// nothing: then expectedName(namesOf<E>(d.except), d) says what was expected.
/// The one reading of an enum's name, for files and flags alike.
template <typename E>
std::optional<E> parseAllowed(std::string_view name, const Domain& d) {
  if (d.except != nullptr && name == d.except) return std::nullopt;
  return parseName<E>(name);
}

// ---------------------------------------------------------------- descriptors
/// A field of struct S: its YAML key, member, unit, domain, doc.
template <typename S, typename T>
struct Field {
  using Owner = S;
  using Type = T;
  const char* key = nullptr;
  T S::*member = nullptr;
  const char* unit_ = "";
  const char* doc_ = "";
  Domain domain;
  bool optional_ = false;       // the file may omit it (the default is kept)
  const char* flag_ = nullptr;  // the CLI flag that sets it, when one does
  const char* without_ = nullptr;  // a key of a described T this file does not have
  bool broadcast_ = false;      // a vector may be given as one number for every element
  const char* empty_name_ = nullptr;  // a list may be given as this name, meaning empty
  bool square_ = false;         // a 3x3 matrix given as its rows only (no diagonal form)
  std::array<int, 4> sizes_{};  // a std::array<double, N>: the item counts it may be given with
  int size_count_ = 0;

  Field& unit(const char* u) { unit_ = u; return *this; }
  Field& doc(const char* d) { doc_ = d; return *this; }
  Field& positive() { domain.kind = Domain::Kind::kPositive; return *this; }
  Field& nonNegative() { domain.kind = Domain::Kind::kNonNegative; return *this; }
  Field& finite() { domain.kind = Domain::Kind::kAny; return *this; }
  /// Closed interval [lo, hi].
  Field& in(double lo, double hi) { return interval(lo, hi, false, false); }
  Field& interval(double lo, double hi, bool lo_open, bool hi_open) {
    domain.kind = Domain::Kind::kInterval;
    domain.lo = lo;
    domain.hi = hi;
    domain.lo_open = lo_open;
    domain.hi_open = hi_open;
    return *this;
  }
  Field& orZero() { domain.or_zero = true; return *this; }
  Field& noun(const char* n) { domain.noun = n; return *this; }
  Field& expect(const char* text) { domain.text = text; return *this; }
  Field& optional() { optional_ = true; return *this; }
  Field& flag(const char* f) { flag_ = f; return *this; }
  /// A string that may not be empty.
  Field& nonEmpty() { domain.non_empty = true; return *this; }
  /// An enum whose names messages quote ("'disc' or 'ball'").
  Field& quoted() { domain.quoted = true; return *this; }
  /// An enum value this file may not give (its name stays in the table for
  /// the other formats that print it).
  template <typename E = T>
  Field& except(E value) {
    static_assert(std::is_enum_v<E>, "except() is for enums");
    domain.except = nameOf(value);
    return *this;
  }
  /// A described struct whose key `key` this file leaves out (the robot
  /// file's controller has no duration): unknown there, not read or written.
  Field& without(const char* key) { without_ = key; return *this; }
  /// A vector that may be one number, meaning that number for every element.
  Field& broadcast() { broadcast_ = true; return *this; }
  /// A list that may be the name `name` instead (`order: auto`): the empty list.
  Field& emptyAs(const char* name) { empty_name_ = name; return *this; }
  /// A matrix given as its rows only, never as a diagonal (a homography).
  Field& square() { square_ = true; return *this; }
  /// A std::array<double, N> that may be given with these item counts (the
  /// rest zero): `distortion` as [k1, k2], [k1, k2, p1, p2] or all five.
  Field& sizes(std::initializer_list<int> counts) {
    size_count_ = 0;
    for (int c : counts) sizes_.at(static_cast<std::size_t>(size_count_++)) = c;
    return *this;
  }
};

template <typename S, typename T>
Field<S, T> field(const char* key, T S::*member) {
  Field<S, T> f;
  f.key = key;
  f.member = member;
  return f;
}

/// A list of N [min, max] pairs held as two vectors of S (a leg's joint
/// limits): each pair finite with min < max.
template <typename S, typename T>
struct Limits {
  using Owner = S;
  using Type = T;
  const char* key = nullptr;
  T S::*lo = nullptr;
  T S::*hi = nullptr;
  const char* unit_ = "";
  const char* doc_ = "";
  bool optional_ = false;
  const char* flag_ = nullptr;
  Limits& unit(const char* u) { unit_ = u; return *this; }
  Limits& doc(const char* d) { doc_ = d; return *this; }
};
template <typename S, typename T>
Limits<S, T> limits(const char* key, T S::*lo, T S::*hi) {
  Limits<S, T> l;
  l.key = key;
  l.lo = lo;
  l.hi = hi;
  return l;
}

/// Two scalar members of S given as one list [first, second] (an image's
/// [width, height]), each within the domain.
template <typename S, typename T>
struct Pair {
  using Owner = S;
  using Type = T;
  const char* key = nullptr;
  T S::*first = nullptr;
  T S::*second = nullptr;
  const char* unit_ = "";
  const char* doc_ = "";
  Domain domain;
  Pair& unit(const char* u) { unit_ = u; return *this; }
  Pair& doc(const char* d) { doc_ = d; return *this; }
  Pair& in(double lo, double hi) {
    domain.kind = Domain::Kind::kInterval;
    domain.lo = lo;
    domain.hi = hi;
    return *this;
  }
  Pair& expect(const char* text) { domain.text = text; return *this; }
};
template <typename S, typename T>
Pair<S, T> pair(const char* key, T S::*first, T S::*second) {
  Pair<S, T> p;
  p.key = key;
  p.first = first;
  p.second = second;
  return p;
}

/// The fields of an optional member (a std::optional of a described struct)
/// listed at this level: all of its keys or none (a camera's K and
/// distortion, its lens); none leaves it empty.
template <typename S, typename T>
struct OptionalFlatten {
  std::optional<T> S::*member;
  const char* doc = nullptr;
};
template <typename S, typename T>
OptionalFlatten<S, T> optionalFlatten(std::optional<T> S::*member, const char* doc) {
  return {member, doc};
}

/// The fields of member `member` (itself described) listed at this level, as
/// if they were S's own (the planner section holds FieldParams and
/// PlannerParams side by side).
template <typename S, typename T>
struct Flatten {
  T S::*member;
};
template <typename S, typename T>
Flatten<S, T> flatten(T S::*member) {
  return {member};
}

/// A section of the file that another layer reads and describes (the robot
/// file's `physics` is quadtrack::physics'): allowed here, read there.
struct External {
  const char* key = nullptr;
  const char* doc = nullptr;
};
inline External external(const char* key, const char* doc) { return {key, doc}; }

/// A YAML mapping `key` holding some of S's fields (children: Field<S, ...>
/// and Flatten<S, ...>), e.g. a scenario's `steps: {r}`.
template <typename S, typename... C>
struct Group {
  using Owner = S;
  const char* key = nullptr;
  const char* doc = nullptr;
  std::tuple<C...> children;
  bool block_ = false;  // written as a block mapping (a file's one section), not in flow style
  bool optional_ = false;  // the file may leave the whole mapping out (its fields keep their values)
  Group& block() { block_ = true; return *this; }
  Group& optional() { optional_ = true; return *this; }
};
template <typename S, typename... C>
Group<S, C...> group(const char* key, const char* doc, C... children) {
  Group<S, C...> g;
  g.key = key;
  g.doc = doc;
  g.children = std::tuple<C...>(children...);
  return g;
}

/// One alternative of a variant: the tag's value that selects it and the
/// fields (Field<S, ...>) it has.
template <typename E, typename... C>
struct Alternative {
  E value;
  const char* doc = nullptr;
  std::tuple<C...> children;
};
template <typename E, typename... C>
Alternative<E, C...> alternative(E value, const char* doc, C... children) {
  return {value, doc, std::tuple<C...>(children...)};
}

/// A mapping whose key `tag` names one of the alternatives, whose fields are
/// the only other keys it may have (the palette's robot_marker:
/// `{type: discs, heading_offset_m}` or `{type: aruco, dictionary, id,
/// side_m}`): the tag is an enum member of S; the tag's messages quote its
/// names. A Variant is the whole of its struct's description.
template <typename S, typename E, typename... A>
struct Variant {
  using Owner = S;
  using Type = E;
  const char* tag = nullptr;
  E S::*member = nullptr;
  const char* doc_ = "";
  std::tuple<A...> alternatives;
  Variant& doc(const char* d) { doc_ = d; return *this; }
};
template <typename S, typename E, typename... A>
Variant<S, E, A...> variant(const char* tag, E S::*member, A... alternatives) {
  Variant<S, E, A...> v;
  v.tag = tag;
  v.member = member;
  v.alternatives = std::tuple<A...>(alternatives...);
  return v;
}

// ---------------------------------------------------------------- traits
namespace detail {
struct AnyArchive {
  template <typename D>
  void operator()(const D&) {}
};
template <typename T, typename = void>
struct IsDescribed : std::false_type {};
template <typename T>
struct IsDescribed<T, std::void_t<decltype(T::Describe(std::declval<AnyArchive&>()))>>
    : std::true_type {};
template <typename T>
struct IsStdVector : std::false_type {};
template <typename T, typename A>
struct IsStdVector<std::vector<T, A>> : std::true_type {};
template <typename T, typename = void>
struct IsEigen : std::false_type {};
template <typename T>
struct IsEigen<T, std::enable_if_t<std::is_base_of_v<Eigen::MatrixBase<T>, T>>> : std::true_type {};
template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <typename T>
struct IsField : std::false_type {};
template <typename S, typename T>
struct IsField<Field<S, T>> : std::true_type {};
template <typename T>
struct IsLimits : std::false_type {};
template <typename S, typename T>
struct IsLimits<Limits<S, T>> : std::true_type {};
template <typename T>
struct IsFlatten : std::false_type {};
template <typename S, typename T>
struct IsFlatten<Flatten<S, T>> : std::true_type {};
template <typename T>
struct IsExternal : std::is_same<T, External> {};
template <typename T>
struct IsPair : std::false_type {};
template <typename S, typename T>
struct IsPair<Pair<S, T>> : std::true_type {};
template <typename T>
struct IsOptionalFlatten : std::false_type {};
template <typename S, typename T>
struct IsOptionalFlatten<OptionalFlatten<S, T>> : std::true_type {};
template <typename T>
struct IsVariant : std::false_type {};
template <typename S, typename E, typename... A>
struct IsVariant<Variant<S, E, A...>> : std::true_type {};
template <typename T>
struct IsStdArray : std::false_type {};
template <typename T, std::size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};
}  // namespace detail

template <typename T>
constexpr bool kDescribed = detail::IsDescribed<T>::value;
template <typename T>
constexpr bool kIsList = detail::IsStdVector<T>::value;
template <typename T>
constexpr bool kIsEigen = detail::IsEigen<T>::value;
/// std::optional<T>: a key the file may leave out with no default (nullopt: not stated).
template <typename T>
constexpr bool kIsOptional = detail::IsOptional<T>::value;
template <typename T>
constexpr bool kIsInteger = std::is_integral_v<T> && !std::is_same_v<T, bool>;
/// std::array<double, N>: a list of up to N numbers (Field::sizes).
template <typename T>
constexpr bool kIsArray = detail::IsStdArray<T>::value;

/// Calls fn(descriptor) for every descriptor of S (Field, Flatten, Group).
template <typename S, typename Fn>
void forEach(Fn&& fn) {
  S::Describe(fn);
}

template <typename Tuple, typename Fn>
void forEachChild(const Tuple& children, Fn&& fn) {
  std::apply([&](const auto&... c) { (fn(c), ...); }, children);
}

namespace detail {
template <typename S, typename T, typename D>
void keyIn(const D& d, T S::*member, const char** key) {
  if constexpr (IsField<D>::value) {
    if constexpr (std::is_same_v<typename D::Type, T> && std::is_same_v<typename D::Owner, S>)
      if (d.member == member) *key = d.key;
  } else if constexpr (IsLimits<D>::value) {
    if constexpr (std::is_same_v<typename D::Type, T>)
      if (d.lo == member || d.hi == member) *key = d.key;
  } else if constexpr (IsPair<D>::value) {
    if constexpr (std::is_same_v<typename D::Type, T>)
      if (d.first == member || d.second == member) *key = d.key;
  } else if constexpr (IsVariant<D>::value) {
    if constexpr (std::is_same_v<typename D::Type, T>)
      if (d.member == member) *key = d.tag;
    forEachChild(d.alternatives, [&](const auto& alt) {
      forEachChild(alt.children, [&](const auto& c) { keyIn(c, member, key); });
    });
  }
}
}  // namespace detail

/// The YAML key of S's member `member` (as its description names it), for
/// messages about more than one field; nullptr for a member S does not list.
template <typename S, typename T>
const char* keyOf(T S::*member) {
  const char* key = nullptr;
  forEach<S>([&](const auto& d) { detail::keyIn(d, member, &key); });
  return key;
}

/// The YAML path of S's member `member` within S's file, through S's groups
/// (`camera.image_size` for CameraModel::width_px); empty for one S does not list.
template <typename S, typename T>
std::string pathOf(T S::*member);

/// "planner" + "eta" -> "planner.eta"; "" + "eta" -> "eta".
inline std::string join(std::string_view prefix, std::string_view key) {
  if (prefix.empty()) return std::string(key);
  std::string out(prefix);
  out += '.';
  out += key;
  return out;
}

/// A number as messages print it: integers exactly, doubles by formatNumber.
template <typename T>
std::string formatValue(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (kIsInteger<T>) {
    return std::to_string(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    return formatNumber(v);
  } else if constexpr (std::is_enum_v<T>) {
    return nameOf(v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v;
  } else if constexpr (kIsEigen<T>) {
    std::string out = "[";
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (i > 0) out += ", ";
      out += formatNumber(v.data()[i]);
    }
    return out + "]";
  } else if constexpr (kIsArray<T>) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i > 0 ? ", " : "") + formatNumber(v[i]);
    return out + "]";
  } else {
    return "(a structure)";
  }
}

namespace detail {
template <typename S, typename T, typename D>
void pathIn(const D& d, T S::*member, const std::string& prefix, std::string* out) {
  if constexpr (IsField<D>::value) {
    if constexpr (std::is_same_v<typename D::Type, T> && std::is_same_v<typename D::Owner, S>)
      if (d.member == member) *out = join(prefix, d.key);
  } else if constexpr (IsPair<D>::value || IsLimits<D>::value) {
    if constexpr (std::is_same_v<typename D::Type, T> && std::is_same_v<typename D::Owner, S>) {
      if constexpr (IsPair<D>::value) {
        if (d.first == member || d.second == member) *out = join(prefix, d.key);
      } else {
        if (d.lo == member || d.hi == member) *out = join(prefix, d.key);
      }
    }
  } else if constexpr (IsVariant<D>::value) {
    const char* key = nullptr;
    keyIn(d, member, &key);
    if (key != nullptr) *out = join(prefix, key);
  } else if constexpr (IsFlatten<D>::value || IsOptionalFlatten<D>::value || IsExternal<D>::value) {
  } else {
    const std::string inner = join(prefix, d.key);
    forEachChild(d.children, [&](const auto& c) { pathIn(c, member, inner, out); });
  }
}
}  // namespace detail

template <typename S, typename T>
std::string pathOf(T S::*member) {
  std::string out;
  forEach<S>([&](const auto& d) { detail::pathIn(d, member, "", &out); });
  return out;
}

// ---------------------------------------------------------------- validation
/// A YAML path (`planner.escape.max_escapes`, `hips[2].leg.home[1]`) held as a
/// chain of links to its parent's on the caller's stack: validation walks the
/// fields without allocating and builds the text only for a message.
class Path {
 public:
  explicit Path(std::string_view root) : text_(root) {}
  Path(const Path& parent, std::string_view key) : parent_(&parent), text_(key) {}
  Path(const Path& parent, std::size_t index)
      : parent_(&parent), index_(index), is_index_(true) {}
  std::string str() const {
    std::string out = parent_ != nullptr ? parent_->str() : std::string();
    if (is_index_) return out + "[" + std::to_string(index_) + "]";
    if (text_.empty()) return out;
    if (!out.empty()) out += '.';
    out += text_;
    return out;
  }

 private:
  const Path* parent_ = nullptr;
  std::string_view text_;
  std::size_t index_ = 0;
  bool is_index_ = false;
};

/// Throws ParamError keyed by the YAML path (prefix.key, prefix.key[i]) for the
/// first field of `s` outside its domain; nested structs and lists are checked
/// too (list items as key[i]). Allocates nothing unless it throws.
template <typename S>
void validate(const S& s, const Path& prefix);
template <typename S>
void validate(const S& s, std::string_view prefix) {
  validate(s, Path(prefix));
}

namespace detail {
template <typename T>
void checkValue(const Path& key, const T& v, const Domain& d, const char* unit) {
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    if (!d.contains(static_cast<double>(v)))
      throw ParamError(key.str(), d.expected(kIsInteger<T>, false, unit), formatValue(v));
  } else if constexpr (kIsEigen<T>) {
    // Element by element (row-major for a matrix: key[i][j]).
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      for (Eigen::Index j = 0; j < v.cols(); ++j) {
        if (d.contains(v(i, j))) continue;
        const Path row(key, static_cast<std::size_t>(i));
        const std::string at =
            v.cols() > 1 ? Path(row, static_cast<std::size_t>(j)).str() : row.str();
        throw ParamError(at, d.expected(false, false, unit), formatNumber(v(i, j)));
      }
    }
  } else if constexpr (kIsArray<T>) {
    // The list as a whole: "[first, last] within [0, 360]", found "[100, 400]".
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!d.contains(v[i])) throw ParamError(key.str(), d.expected(false, false, unit), formatValue(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (d.non_empty && v.empty())
      throw ParamError(key.str(), d.text != nullptr ? d.text : "a non-empty string", "''");
  } else if constexpr (std::is_enum_v<T>) {
    if (d.except != nullptr && std::string_view(nameOf(v)) == d.except)
      throw ParamError(key.str(), expectedName(namesOf<T>(d.except), d), std::string("'") + d.except + "'");
  } else if constexpr (kIsOptional<T>) {
    if (v) checkValue(key, *v, d, unit);
  } else if constexpr (kDescribed<T>) {
    fields::validate(v, key);
  } else if constexpr (kIsList<T>) {
    if (d.kind != Domain::Kind::kAny && !d.contains(static_cast<double>(v.size())))
      throw ParamError(key.str(), d.expected(true, false, unit), std::to_string(v.size()));
    if constexpr (kDescribed<typename T::value_type>)
      for (std::size_t i = 0; i < v.size(); ++i) fields::validate(v[i], Path(key, i));
  }
}

template <typename S, typename D>
void validateDescriptor(const S& s, const Path& prefix, const D& d) {
  if constexpr (IsField<D>::value) {
    checkValue(Path(prefix, d.key), s.*(d.member), d.domain, d.unit_);
  } else if constexpr (IsLimits<D>::value) {
    const Path key(prefix, d.key);
    const auto& lo = s.*(d.lo);
    const auto& hi = s.*(d.hi);
    for (Eigen::Index i = 0; i < lo.size(); ++i) {
      const Path at(key, static_cast<std::size_t>(i));
      if (!std::isfinite(lo(i))) requireFinite(Path(at, std::size_t{0}).str(), lo(i));
      if (!std::isfinite(hi(i))) requireFinite(Path(at, std::size_t{1}).str(), hi(i));
      if (!(lo(i) < hi(i)))
        throw ParamError(at.str(), "[min, max] with min < max",
                         "[" + formatNumber(lo(i)) + ", " + formatNumber(hi(i)) + "]");
    }
  } else if constexpr (IsFlatten<D>::value) {
    fields::validate(s.*(d.member), prefix);
  } else if constexpr (IsOptionalFlatten<D>::value) {
    if (const auto& v = s.*(d.member)) fields::validate(*v, prefix);
  } else if constexpr (IsPair<D>::value) {
    const auto& a = s.*(d.first);
    const auto& b = s.*(d.second);
    if (!d.domain.contains(static_cast<double>(a)) || !d.domain.contains(static_cast<double>(b)))
      throw ParamError(Path(prefix, d.key).str(),
                       d.domain.expected(kIsInteger<typename D::Type>, false, d.unit_),
                       "[" + formatValue(a) + ", " + formatValue(b) + "]");
  } else if constexpr (IsExternal<D>::value) {
    // Checked by the layer that reads it.
  } else if constexpr (IsVariant<D>::value) {
    forEachChild(d.alternatives, [&](const auto& alt) {
      if (alt.value != s.*(d.member)) return;
      forEachChild(alt.children, [&](const auto& c) { validateDescriptor(s, prefix, c); });
    });
  } else {
    const Path inner(prefix, d.key);
    forEachChild(d.children, [&](const auto& c) { validateDescriptor(s, inner, c); });
  }
}
}  // namespace detail

template <typename S>
void validate(const S& s, const Path& prefix) {
  forEach<S>([&](const auto& d) { detail::validateDescriptor(s, prefix, d); });
}

// ---------------------------------------------------------------- equality
/// The first field in which a and b differ: its YAML path and both values.
struct Difference {
  std::string key;
  std::string mine;
  std::string theirs;
};

template <typename S>
std::optional<Difference> firstDifference(const S& a, const S& b, std::string_view prefix);

namespace detail {
template <typename T>
std::optional<Difference> compareValue(const std::string& key, const T& a, const T& b) {
  if constexpr (kIsOptional<T>) {
    if (a && b) return compareValue(key, *a, *b);
    if (!a && !b) return std::nullopt;
    return Difference{key, a ? formatValue(*a) : "not stated", b ? formatValue(*b) : "not stated"};
  } else if constexpr (kDescribed<T>) {
    return firstDifference(a, b, key);
  } else if constexpr (kIsList<T>) {
    if (a.size() != b.size())
      return Difference{key, std::to_string(a.size()) + " items", std::to_string(b.size()) + " items"};
    for (std::size_t i = 0; i < a.size(); ++i)
      if (auto d = compareValue(key + "[" + std::to_string(i) + "]", a[i], b[i])) return d;
    return std::nullopt;
  } else {
    if (a == b) return std::nullopt;
    return Difference{key, formatValue(a), formatValue(b)};
  }
}

template <typename S, typename D>
std::optional<Difference> compareDescriptor(const S& a, const S& b, std::string_view prefix,
                                            const D& d) {
  if constexpr (IsField<D>::value) {
    return compareValue(join(prefix, d.key), a.*(d.member), b.*(d.member));
  } else if constexpr (IsLimits<D>::value) {
    if (auto diff = compareValue(join(prefix, d.key), a.*(d.lo), b.*(d.lo))) return diff;
    return compareValue(join(prefix, d.key), a.*(d.hi), b.*(d.hi));
  } else if constexpr (IsFlatten<D>::value) {
    return firstDifference(a.*(d.member), b.*(d.member), prefix);
  } else if constexpr (IsOptionalFlatten<D>::value) {
    const auto &x = a.*(d.member), &y = b.*(d.member);
    if (x && y) return firstDifference(*x, *y, prefix);
    if (!x && !y) return std::nullopt;
    using T = typename std::decay_t<decltype(x)>::value_type;
    const char* first = nullptr;  // the group's first key names it
    forEach<T>([&](const auto& c) {
      if constexpr (IsField<std::decay_t<decltype(c)>>::value)
        if (first == nullptr) first = c.key;
    });
    return Difference{join(prefix, first), x ? "given" : "not stated", y ? "given" : "not stated"};
  } else if constexpr (IsPair<D>::value) {
    if (auto diff = compareValue(join(prefix, d.key) + "[0]", a.*(d.first), b.*(d.first))) return diff;
    return compareValue(join(prefix, d.key) + "[1]", a.*(d.second), b.*(d.second));
  } else if constexpr (IsExternal<D>::value) {
    return std::nullopt;
  } else if constexpr (IsVariant<D>::value) {
    if (auto diff = compareValue(join(prefix, d.tag), a.*(d.member), b.*(d.member))) return diff;
    std::optional<Difference> out;  // the same alternative: its fields
    forEachChild(d.alternatives, [&](const auto& alt) {
      if (alt.value != a.*(d.member)) return;
      forEachChild(alt.children, [&](const auto& c) {
        if (!out) out = compareDescriptor(a, b, prefix, c);
      });
    });
    return out;
  } else {
    const std::string inner = join(prefix, d.key);
    std::optional<Difference> out;
    forEachChild(d.children, [&](const auto& c) {
      if (!out) out = compareDescriptor(a, b, inner, c);
    });
    return out;
  }
}
}  // namespace detail

template <typename S>
std::optional<Difference> firstDifference(const S& a, const S& b, std::string_view prefix) {
  std::optional<Difference> out;
  forEach<S>([&](const auto& d) {
    if (!out) out = detail::compareDescriptor(a, b, prefix, d);
  });
  return out;
}

template <typename S>
bool equal(const S& a, const S& b) {
  return !firstDifference(a, b, "").has_value();
}

// ---------------------------------------------------------------- the tree
/// A field as data, for the JSON Schema, the docs' key tables and the CLI's
/// flag mapping (io/, src/cli): built from the descriptions by describeTree.
struct FieldInfo {
  // kVariant: the tag of a Variant (key, names); its children are the
  // alternatives, each a kObject keyed by its tag name holding its fields.
  enum class Type { kNumber, kInteger, kBool, kString, kEnum, kVector, kMatrix, kObject, kList, kLimits,
                    kVariant };
  std::string key;
  Type type = Type::kNumber;
  std::string unit;
  std::string doc;
  std::string default_text;  // empty for objects and lists
  Domain domain;
  bool integer_items = false;  // kVector of integers
  bool optional = false;
  std::string flag;
  bool broadcast = false;          // kVector: one number may stand for all
  std::string empty_name;          // kList: this name may stand for the empty list
  bool external = false;           // kObject described by another layer (children empty)
  bool square = false;             // kMatrix: only as its rows (no diagonal form)
  std::vector<int> sizes;          // kVector of a std::array: the counts it may have
  std::vector<std::string> with;   // keys that must come with this one (OptionalFlatten)
  std::vector<std::string> names;  // kEnum
  int rows = 0, cols = 0;          // kVector (rows), kMatrix
  std::vector<FieldInfo> children;  // kObject, kList (the item's fields)
};

template <typename S>
std::vector<FieldInfo> describeTree();

namespace detail {
template <typename T>
FieldInfo infoOf(const T& def) {
  FieldInfo f;
  using FI = FieldInfo::Type;
  if constexpr (kIsOptional<T>) {
    f = infoOf(def ? *def : typename T::value_type{});
    if (!def) f.default_text.clear();
  } else if constexpr (std::is_same_v<T, bool>) {
    f.type = FI::kBool;
    f.default_text = formatValue(def);
  } else if constexpr (kIsInteger<T>) {
    f.type = FI::kInteger;
    f.default_text = formatValue(def);
  } else if constexpr (std::is_floating_point_v<T>) {
    f.type = FI::kNumber;
    f.default_text = formatValue(def);
  } else if constexpr (std::is_enum_v<T>) {
    f.type = FI::kEnum;
    f.names = namesOf<T>();
    f.default_text = nameOf(def);
  } else if constexpr (std::is_same_v<T, std::string>) {
    f.type = FI::kString;
    f.default_text = def;
  } else if constexpr (kIsArray<T>) {
    f.type = FI::kVector;
    f.rows = static_cast<int>(std::tuple_size_v<T>);
    f.default_text = formatValue(def);
  } else if constexpr (kIsEigen<T>) {
    f.type = T::ColsAtCompileTime == 1 ? FI::kVector : FI::kMatrix;
    f.rows = static_cast<int>(T::RowsAtCompileTime);
    f.cols = static_cast<int>(T::ColsAtCompileTime);
    f.default_text = formatValue(def);
  } else if constexpr (kDescribed<T>) {
    f.type = FI::kObject;
    f.children = describeTree<T>();
  } else if constexpr (kIsList<T>) {
    f.type = FI::kList;
    if constexpr (kDescribed<typename T::value_type>) {
      f.children = describeTree<typename T::value_type>();
    } else if constexpr (std::is_same_v<typename T::value_type, std::string>) {
      f.names = {};  // a list of strings
    }
  } else {
    // A value a flag gives as text (a "MIN:MAX" range, an algorithm name):
    // settings of a command, not of a file.
    f.type = FI::kString;
  }
  return f;
}

template <typename S, typename D>
void treeDescriptor(const S& def, const D& d, std::vector<FieldInfo>* out) {
  if constexpr (IsField<D>::value) {
    FieldInfo f = infoOf(def.*(d.member));
    f.key = d.key;
    f.unit = d.unit_;
    f.doc = d.doc_;
    f.domain = d.domain;
    f.optional = d.optional_;
    if (d.flag_ != nullptr) f.flag = d.flag_;
    if (d.domain.except != nullptr)
      f.names.erase(std::remove(f.names.begin(), f.names.end(), d.domain.except), f.names.end());
    f.broadcast = d.broadcast_;
    if constexpr (kIsEigen<typename D::Type>) {
      const auto& v = def.*(d.member);
      if (d.broadcast_ && (v.array() == v(0)).all()) f.default_text = formatNumber(v(0));
    }
    if (d.empty_name_ != nullptr) f.empty_name = d.empty_name_;
    f.square = d.square_;
    f.sizes.assign(d.sizes_.begin(), d.sizes_.begin() + d.size_count_);
    if (d.without_ != nullptr)
      f.children.erase(std::remove_if(f.children.begin(), f.children.end(),
                                      [&](const FieldInfo& c) { return c.key == d.without_; }),
                       f.children.end());
    out->push_back(std::move(f));
  } else if constexpr (IsLimits<D>::value) {
    FieldInfo f;
    f.type = FieldInfo::Type::kLimits;
    const auto& lo = def.*(d.lo);
    const auto& hi = def.*(d.hi);
    f.rows = static_cast<int>(lo.size());
    f.cols = 2;
    for (Eigen::Index i = 0; i < lo.size(); ++i)
      f.default_text += (i > 0 ? ", [" : "[[") + formatNumber(lo(i)) + ", " + formatNumber(hi(i)) + "]";
    f.default_text += "]";
    f.key = d.key;
    f.unit = d.unit_;
    f.doc = d.doc_;
    f.optional = d.optional_;
    out->push_back(std::move(f));
  } else if constexpr (IsFlatten<D>::value) {
    using T = std::decay_t<decltype(def.*(d.member))>;
    for (FieldInfo& f : describeTree<T>()) out->push_back(std::move(f));
  } else if constexpr (IsOptionalFlatten<D>::value) {
    using T = typename std::decay_t<decltype(def.*(d.member))>::value_type;
    std::vector<FieldInfo> children = describeTree<T>();
    std::vector<std::string> keys;
    for (const FieldInfo& f : children) keys.push_back(f.key);
    for (FieldInfo& f : children) {
      f.optional = true;
      f.default_text.clear();  // not stated: none of them
      for (const std::string& other : keys)
        if (other != f.key) f.with.push_back(other);
      if (d.doc != nullptr) f.doc += std::string(f.doc.empty() ? "" : "; ") + d.doc;
      out->push_back(std::move(f));
    }
  } else if constexpr (IsPair<D>::value) {
    FieldInfo f = infoOf(def.*(d.first));
    f.type = FieldInfo::Type::kVector;
    f.integer_items = kIsInteger<typename D::Type>;
    f.rows = 2;
    f.cols = 1;
    f.default_text = "[" + formatValue(def.*(d.first)) + ", " + formatValue(def.*(d.second)) + "]";
    f.key = d.key;
    f.unit = d.unit_;
    f.doc = d.doc_;
    f.domain = d.domain;
    out->push_back(std::move(f));
  } else if constexpr (IsExternal<D>::value) {
    FieldInfo f;
    f.key = d.key;
    f.doc = d.doc;
    f.type = FieldInfo::Type::kObject;
    f.optional = true;
    f.external = true;
    out->push_back(std::move(f));
  } else if constexpr (IsVariant<D>::value) {
    FieldInfo v;
    v.type = FieldInfo::Type::kVariant;
    v.key = d.tag;
    v.doc = d.doc_;
    v.default_text = nameOf(def.*(d.member));
    v.domain.quoted = true;
    forEachChild(d.alternatives, [&](const auto& alt) {
      FieldInfo a;
      a.type = FieldInfo::Type::kObject;
      a.key = nameOf(alt.value);
      if (alt.doc != nullptr) a.doc = alt.doc;
      forEachChild(alt.children, [&](const auto& c) { treeDescriptor(def, c, &a.children); });
      v.names.push_back(a.key);
      v.children.push_back(std::move(a));
    });
    out->push_back(std::move(v));
  } else {
    FieldInfo g;
    g.key = d.key;
    g.doc = d.doc;
    g.optional = d.optional_;
    g.type = FieldInfo::Type::kObject;
    forEachChild(d.children, [&](const auto& c) { treeDescriptor(def, c, &g.children); });
    out->push_back(std::move(g));
  }
}
}  // namespace detail

/// S's fields as data (defaults from a default-constructed S).
template <typename S>
std::vector<FieldInfo> describeTree() {
  const S def{};
  std::vector<FieldInfo> out;
  forEach<S>([&](const auto& d) { detail::treeDescriptor(def, d, &out); });
  return out;
}

/// Puts `children` (another layer's description) into the external section
/// `key` of `tree`; false when the tree has no such section.
bool fillExternal(std::vector<FieldInfo>* tree, const std::string& key,
                  std::vector<FieldInfo> children);

/// Every leaf of a tree with its YAML path (prefix.key), depth first.
void flattenPaths(const std::vector<FieldInfo>& tree, const std::string& prefix,
                  std::vector<std::pair<std::string, const FieldInfo*>>* out);

/// The flag that sets the field at `path` (a YAML path, list indices
/// ignored), or nothing when no flag does.
std::optional<std::string> flagOf(const std::vector<FieldInfo>& tree, const std::string& path);

/// A markdown table of the keys: key, type, unit, default, allowed, description.
std::string keyTable(const std::vector<FieldInfo>& tree, const std::string& prefix);

}  // namespace quadtrack::fields
