// The robot file -> MJCF path of `export mjcf` and `walk --physics`: the robot
// YAML (io::parseRobotConfig, validateStance), its physics section
// (physics::parsePhysicsParams), the rigid-body robot (physics::physicsRobot)
// and its MJCF (physics::mjcfModel). Beyond the contract of every target, a
// model that is made must be XML whose markup is the generator's alone:
// elements nested and closed, every attribute quoted with markup only as
// entities, and names unique per element (a hip name that broke out of its
// attribute, the injection of docs/formats.md#names, fails the target).

#include <cctype>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/physics/model.hpp"
#include "quadtrack/physics/physics_config.hpp"

namespace {

[[noreturn]] void malformed(const std::string& why, const std::string& xml, std::size_t at) {
  std::fprintf(stderr, "MJCF not well formed (%s) at offset %zu: %.80s\n", why.c_str(), at,
               xml.c_str() + std::min(at, xml.size()));
  std::abort();
}

bool nameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ':';
}

// An attribute value's text: '<' never, '&' only as an entity.
void checkValue(const std::string& xml, std::size_t begin, std::size_t end) {
  static const std::vector<std::string> kEntities = {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"};
  for (std::size_t i = begin; i < end; ++i) {
    if (xml[i] == '<') malformed("'<' in an attribute", xml, i);
    if (xml[i] != '&') continue;
    bool entity = false;
    for (const std::string& e : kEntities) entity = entity || xml.compare(i, e.size(), e) == 0;
    if (!entity) malformed("'&' that is no entity", xml, i);
  }
}

void checkXml(const std::string& xml) {
  std::vector<std::string> open;
  std::map<std::string, std::set<std::string>> names;  // element -> its name attributes
  std::size_t i = 0;
  while ((i = xml.find('<', i)) != std::string::npos) {
    if (xml.compare(i, 4, "<!--") == 0) {
      const std::size_t end = xml.find("-->", i);
      if (end == std::string::npos) malformed("comment not closed", xml, i);
      i = end + 3;
      continue;
    }
    if (xml.compare(i, 2, "<?") == 0) {
      const std::size_t end = xml.find("?>", i);
      if (end == std::string::npos) malformed("declaration not closed", xml, i);
      i = end + 2;
      continue;
    }
    const bool closing = xml.compare(i, 2, "</") == 0;
    std::size_t p = i + (closing ? 2 : 1);
    const std::size_t name_begin = p;
    while (p < xml.size() && nameChar(xml[p])) ++p;
    const std::string element = xml.substr(name_begin, p - name_begin);
    if (element.empty()) malformed("an element without a name", xml, i);
    if (closing) {
      if (open.empty() || open.back() != element) malformed("</" + element + "> closes nothing open", xml, i);
      open.pop_back();
      if (p >= xml.size() || xml[p] != '>') malformed("closing tag not ended", xml, p);
      i = p + 1;
      continue;
    }
    std::set<std::string> attributes;
    for (;;) {
      while (p < xml.size() && std::isspace(static_cast<unsigned char>(xml[p]))) ++p;
      if (p >= xml.size()) malformed("tag not ended", xml, i);
      if (xml[p] == '>' || xml.compare(p, 2, "/>") == 0) break;
      const std::size_t attr_begin = p;
      while (p < xml.size() && nameChar(xml[p])) ++p;
      const std::string attribute = xml.substr(attr_begin, p - attr_begin);
      if (attribute.empty()) malformed("a character that begins no attribute", xml, p);
      if (!attributes.insert(attribute).second) malformed("attribute '" + attribute + "' twice", xml, attr_begin);
      if (xml.compare(p, 2, "=\"") != 0) malformed("attribute '" + attribute + "' not quoted", xml, p);
      const std::size_t value_begin = p + 2, value_end = xml.find('"', value_begin);
      if (value_end == std::string::npos) malformed("attribute value not closed", xml, value_begin);
      checkValue(xml, value_begin, value_end);
      if (attribute == "name" &&
          !names[element].insert(xml.substr(value_begin, value_end - value_begin)).second)
        malformed("a second " + element + " named the same", xml, value_begin);
      p = value_end + 1;
    }
    if (xml[p] == '>') {
      open.push_back(element);
      i = p + 1;
    } else {
      i = p + 2;
    }
  }
  if (!open.empty()) malformed("<" + open.back() + "> not closed", xml, xml.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  const std::string yaml = fuzz::text(data, size);
  fuzz::expectContract([&] {
    const RobotParams robot = io::parseRobotConfig(yaml, "fuzz.yaml");
    validateStance(robot);
    const physics::PhysicsParams params = physics::parsePhysicsParams(yaml, "fuzz.yaml");
    checkXml(physics::mjcfModel(physics::physicsRobot(robot, params)));
  });
  return 0;
}
