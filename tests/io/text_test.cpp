// Names as data (docs/formats.md#names): UTF-8 checked, control characters
// found, XML attribute values escaped.

#include "quadtrack/io/text.hpp"

#include <doctest/doctest.h>

#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"

using namespace quadtrack;

TEST_CASE("UTF-8 is checked byte by byte: overlong forms, surrogates and truncated sequences are found") {
  CHECK_FALSE(io::invalidUtf8Offset("fl"));
  CHECK_FALSE(io::invalidUtf8Offset("pied gauche \xC3\xA9 \xE2\x82\xAC \xF0\x9F\xA6\xBF"));
  CHECK(io::invalidUtf8Offset("fl\xFF") == 2u);
  CHECK(io::invalidUtf8Offset("\xC0\xAF") == 0u);          // overlong '/'
  CHECK(io::invalidUtf8Offset("a\xE0\x80\xAF") == 1u);     // overlong, 3 bytes
  CHECK(io::invalidUtf8Offset("\xED\xA0\x80") == 0u);      // a surrogate
  CHECK(io::invalidUtf8Offset("\xF4\x90\x80\x80") == 0u);  // above U+10FFFF
  CHECK(io::invalidUtf8Offset("ab\xE2\x82") == 2u);        // cut short
  CHECK(io::invalidUtf8Offset("\xE2\x28\xA1") == 0u);      // a bad continuation byte
  CHECK(io::byteAt("fl\xFF", 2) == "byte 0xFF at offset 2");
}

TEST_CASE("control characters are found and XML attribute values are escaped") {
  CHECK_FALSE(io::controlCharacterOffset("front right"));
  CHECK(io::controlCharacterOffset(std::string("f\0l", 3)) == 1u);
  CHECK(io::controlCharacterOffset("a\nb") == 1u);
  CHECK(io::controlCharacterOffset("a\x7f") == 1u);
  CHECK(io::xmlAttribute("fl\"/><body name=\"evil") == "fl&quot;/&gt;&lt;body name=&quot;evil");
  CHECK(io::xmlAttribute("a&b'c") == "a&amp;b&apos;c");
}

TEST_CASE("a YAML string that is not UTF-8 is bad input naming its key and the byte") {
  const io::YamlNode root = io::YamlNode::parse("name: fl\xFF\nok: fr\n", "robot.yaml");
  CHECK(root.child("ok").asString() == "fr");
  CHECK_THROWS_WITH_AS(root.child("name").asString(),
                       doctest::Contains("expected UTF-8 text, found byte 0xFF at offset 2"),
                       io::InputError);
}
