#pragma once
// Strict YAML reading: every value is checked for type, count and finiteness,
// unknown keys are errors, and every error names file, line, key, what was
// expected and what was found (an io::InputError).

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::io {

class YamlNode {
 public:
  /// Reads and parses a file. Throws InputError when it cannot be read, is not
  /// valid YAML, or is empty.
  static YamlNode loadFile(const std::string& path);
  /// Parses text; `source` names it in messages.
  static YamlNode parse(const std::string& text, const std::string& source);

  const std::string& key() const { return key_; }
  const std::string& file() const { return *file_; }
  int line() const;  // 1-based, 0 when unknown
  const YAML::Node& raw() const { return node_; }

  bool isSequence() const { return node_.IsSequence(); }

  /// Requires a mapping whose keys are all in `allowed`.
  void requireMap(std::initializer_list<const char*> allowed) const;
  void requireMap(const std::vector<std::string>& allowed) const;
  bool has(const char* name) const;
  /// Required child of a mapping.
  YamlNode child(const char* name) const;
  std::optional<YamlNode> optionalChild(const char* name) const;

  /// Requires a sequence (of `count` items when count >= 0).
  void requireSequence(long count = -1) const;
  std::size_t size() const;
  YamlNode at(std::size_t index) const;

  double asDouble() const;          // finite
  double asPositiveDouble() const;  // finite, > 0
  long asInteger() const;
  std::string asString() const;
  /// Exactly N finite numbers.
  template <int N>
  Eigen::Matrix<double, N, 1> asVector() const {
    requireSequence(N);
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = at(static_cast<std::size_t>(i)).asDouble();
    return v;
  }

  /// Throws InputError naming this node.
  [[noreturn]] void fail(const std::string& expected, const std::string& found) const;
  [[noreturn]] void fail(const std::string& expected) const { fail(expected, describe()); }
  /// A short rendering of the node for messages ("-1.5", "[1, 2]", "a mapping", ...).
  std::string describe() const;

 private:
  YamlNode(YAML::Node node, std::string key, std::shared_ptr<const std::string> file,
           int fallback_line);
  std::string childKey(const std::string& name) const;

  YAML::Node node_;
  std::string key_;
  std::shared_ptr<const std::string> file_;
  int fallback_line_ = 0;  // the parent's line, for missing children
};

/// Rethrows a core ParamError as an InputError naming root's file and, when the
/// key (YAML spelling, e.g. "planner.eta" or "obstacles[1].radius") is found
/// in the document, its line.
[[noreturn]] void rethrowWithLine(const YamlNode& root, const ParamError& e);

/// Runs `fn`, turning a core ParamError (whose key uses the YAML spelling) into
/// an InputError for `file`.
template <typename Fn>
auto withFile(const std::string& file, Fn&& fn) -> decltype(fn());

/// Runs `fn` (a document's validation), turning a core ParamError into
/// root's InputError with the key's line (rethrowWithLine).
template <typename Fn>
void withLines(const YamlNode& root, Fn&& fn);

}  // namespace quadtrack::io

namespace quadtrack::io {
template <typename Fn>
auto withFile(const std::string& file, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const ParamError& e) {
    throw InputError(file, e.key(), e.expected(), e.found());
  }
}

template <typename Fn>
void withLines(const YamlNode& root, Fn&& fn) {
  try {
    fn();
  } catch (const ParamError& e) {
    rethrowWithLine(root, e);
  }
}
}  // namespace quadtrack::io
