#include "quadtrack/net/link_config.hpp"

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"

namespace quadtrack::net {
namespace {

// The `link` keys, in one place: name, member, unit (docs/commands/serve.md).
struct LinkField {
  const char* key;
  double LinkParams::*member;
  const char* unit;
};
constexpr LinkField kLinkFields[] = {
    {"control_rate", &LinkParams::control_rate_hz, "Hz"},
    {"watchdog", &LinkParams::watchdog_s, "s"},
    {"pose_timeout", &LinkParams::pose_timeout_s, "s"},
};

LinkParams readLink(const io::YamlNode& root) {
  LinkParams p;
  const std::optional<io::YamlNode> section = root.optionalChild("link");
  if (!section) return p;
  section->requireMap({"control_rate", "watchdog", "pose_timeout"});
  for (const LinkField& f : kLinkFields)
    if (auto n = section->optionalChild(f.key)) p.*f.member = n->asPositiveDouble();
  return p;
}

}  // namespace

void validate(const LinkParams& p) {
  for (const LinkField& f : kLinkFields) requirePositive(f.key, p.*f.member);
}

LinkParams loadLinkParams(const std::string& robot_path) { return readLink(io::YamlNode::loadFile(robot_path)); }

LinkParams parseLinkParams(const std::string& yaml_text, const std::string& source) {
  return readLink(io::YamlNode::parse(yaml_text, source));
}

}  // namespace quadtrack::net
