#include "quadtrack/io/yaml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/text.hpp"

namespace quadtrack::io {

namespace {

std::string joinKeys(const std::vector<std::string>& keys) {
  std::string out;
  for (const std::string& k : keys) {
    if (!out.empty()) out += ", ";
    out += k;
  }
  return out;
}

// Found values are quoted in one-line messages: control characters (a block
// scalar's newlines) are escaped and long values cut.
std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) out += '?';
    else out += c;
    if (out.size() > 60) return out.substr(0, 57) + "...";
  }
  return out;
}

}  // namespace

YamlNode::YamlNode(YAML::Node node, std::string key, std::shared_ptr<const std::string> file,
                   int fallback_line)
    : node_(std::move(node)), key_(std::move(key)), file_(std::move(file)),
      fallback_line_(fallback_line) {}

YamlNode YamlNode::loadFile(const std::string& path) {
  return parse(readInputFile(path, "a YAML file", kMaxYamlFileBytes), path);
}

YamlNode YamlNode::parse(const std::string& text, const std::string& source) {
  auto file = std::make_shared<const std::string>(source);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ":" + std::to_string(e.mark.line + 1),
                     "malformed YAML: " + printable(e.msg));
  }
  if (!root || root.IsNull())
    throw InputError(source, "expected a YAML mapping, found an empty document");
  return YamlNode(root, "", file, 1);
}

int YamlNode::line() const {
  if (node_ && !node_.Mark().is_null()) return node_.Mark().line + 1;
  return fallback_line_;
}


std::string YamlNode::childKey(const std::string& name) const {
  return key_.empty() ? name : key_ + "." + name;
}

void YamlNode::fail(const std::string& expected, const std::string& found) const {
  throw InputError(*file_, key_.empty() ? "(document)" : key_, expected, found, line());
}

std::string YamlNode::describe() const {
  if (!node_ || !node_.IsDefined()) return "nothing (the key is missing)";
  if (node_.IsNull()) return "an empty value";
  if (node_.IsScalar()) return "'" + printable(node_.Scalar()) + "'";
  YAML::Emitter out;
  out << YAML::Flow << node_;
  return printable(out.c_str());
}

void YamlNode::requireMap(std::initializer_list<const char*> allowed) const {
  requireMap(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void YamlNode::requireMap(const std::vector<std::string>& allowed) const {
  if (!node_.IsMap()) fail("a mapping with keys {" + joinKeys(allowed) + "}");
  std::set<std::string> seen;
  for (const auto& item : node_) {
    const std::string name = item.first.IsScalar() ? item.first.Scalar() : "?";
    bool known = false;
    for (const std::string& k : allowed) known = known || name == k;
    if (!known) {
      throw InputError(*file_, childKey(name), "one of the keys {" + joinKeys(allowed) + "}",
                       "unknown key '" + name + "'", item.first.Mark().line + 1);
    }
    // yaml-cpp keeps the first of repeated keys; a repeat is a typo or a merge
    // accident, never a setting to drop silently.
    if (!seen.insert(name).second) {
      throw InputError(*file_, childKey(name), "each key given once",
                       "'" + name + "' again", item.first.Mark().line + 1);
    }
  }
}

bool YamlNode::has(const char* name) const { return node_.IsMap() && node_[name]; }

YamlNode YamlNode::child(const char* name) const {
  if (!node_.IsMap()) fail("a mapping containing '" + std::string(name) + "'");
  const YAML::Node c = node_[name];
  YamlNode result(c, childKey(name), file_, line());
  if (!c) result.fail("a value (the key is required)", "nothing (the key is missing)");
  return result;
}

std::optional<YamlNode> YamlNode::optionalChild(const char* name) const {
  if (!has(name)) return std::nullopt;
  return child(name);
}

void YamlNode::requireSequence(long count) const {
  if (!node_.IsSequence()) {
    fail(count >= 0 ? "a list of " + std::to_string(count) + " items" : std::string("a list"));
  }
  if (count >= 0 && static_cast<long>(node_.size()) != count) {
    fail("a list of " + std::to_string(count) + " items",
         "a list of " + std::to_string(node_.size()) + " items " + describe());
  }
}

std::size_t YamlNode::size() const { return node_.size(); }

YamlNode YamlNode::at(std::size_t index) const {
  requireSequence();
  if (index >= node_.size()) fail("at least " + std::to_string(index + 1) + " items");
  return YamlNode(node_[index], key_ + "[" + std::to_string(index) + "]", file_, line());
}

double YamlNode::asDouble() const {
  if (!node_.IsScalar()) fail("a number");
  double value = 0.0;
  if (!YAML::convert<double>::decode(node_, value)) fail("a number");
  if (!std::isfinite(value)) fail("a finite number");
  return value;
}

double YamlNode::asPositiveDouble() const {
  const double value = asDouble();
  if (!(value > 0.0)) fail("a number > 0");
  return value;
}

long YamlNode::asInteger() const {
  if (!node_.IsScalar()) fail("an integer");
  long value = 0;
  if (!YAML::convert<long>::decode(node_, value)) fail("an integer");
  return value;
}

std::string YamlNode::asString() const {
  if (!node_.IsScalar()) fail("a string");
  // Text goes on into JSON, which holds only UTF-8 (docs/formats.md#names).
  if (const auto bad = invalidUtf8Offset(node_.Scalar()))
    fail("UTF-8 text", byteAt(node_.Scalar(), *bad));
  return node_.Scalar();
}

void rethrowWithLine(const YamlNode& root, const ParamError& e) {
  // Keys look like "planner.eta" or "obstacles[1].radius"; walk them to find a line.
  YAML::Node node;
  node.reset(root.raw());  // reset() rebinds; assignment would copy values into the tree
  int line = root.line();
  const std::string& key = e.key();
  std::size_t pos = 0;
  while (pos < key.size()) {
    const std::size_t end = key.find_first_of(".[", pos);
    const std::string part = key.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    if (!part.empty()) {
      const YAML::Node& current = node;
      if (!current.IsMap() || !current[part]) break;
      node.reset(current[part]);
    }
    if (end != std::string::npos && key[end] == '[') {
      const std::size_t close = key.find(']', end);
      if (close == std::string::npos || !node.IsSequence()) break;
      const std::size_t index = std::stoul(key.substr(end + 1, close - end - 1));
      if (index >= node.size()) break;
      const YAML::Node& current = node;
      node.reset(current[index]);
      pos = close + 1;
      if (pos < key.size() && key[pos] == '.') ++pos;
    } else {
      pos = end == std::string::npos ? key.size() : end + 1;
    }
    if (!node.Mark().is_null()) line = node.Mark().line + 1;
  }
  throw InputError(root.file(), e.key(), e.expected(), e.found(), line);
}

}  // namespace quadtrack::io
