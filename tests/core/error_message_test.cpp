// Error messages are one line whatever the input they quote (the CLI's
// bad-input contract): control characters are written as escapes.

#include <doctest/doctest.h>

#include <string>

#include "quadtrack/common/printable.hpp"

using quadtrack::printable;

TEST_CASE("printable writes control characters as escapes and keeps every other byte") {
  CHECK(printable("plan\ner") == "plan\\ner");
  CHECK(printable(std::string("a\r\tb\x07\x7f", 6)) == "a\\r\\tb\\x07\\x7f");
  CHECK(printable(std::string("nul\0here", 8)) == "nul\\x00here");
  // Bytes of UTF-8 (and stray high bytes) do not break a line: kept.
  CHECK(printable("\xce\xb7 = 0.1 \xff") == "\xce\xb7 = 0.1 \xff");
  CHECK(printable("") == "");
}

TEST_CASE("printable is idempotent: an escaped message escapes to itself") {
  const std::string once = printable(std::string("k\ne\0y\x1b", 6));
  CHECK(printable(once) == once);
  CHECK(once.find('\n') == std::string::npos);
}
