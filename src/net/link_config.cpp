#include "quadtrack/net/link_config.hpp"

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/fields_yaml.hpp"
#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::net {
namespace {

LinkParams readLink(const io::YamlNode& root) {
  LinkParams p;
  if (const std::optional<io::YamlNode> section = root.optionalChild(io::kLinkSection))
    io::readFields(*section, &p);
  return p;
}

}  // namespace

void validate(const LinkParams& p) { fields::validate(p, io::kLinkSection); }

LinkParams loadLinkParams(const std::string& robot_path) { return readLink(io::YamlNode::loadFile(robot_path)); }

LinkParams parseLinkParams(const std::string& yaml_text, const std::string& source) {
  return readLink(io::YamlNode::parse(yaml_text, source));
}

}  // namespace quadtrack::net
