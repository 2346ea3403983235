#pragma once
// Error messages quote user input (keys, names, file contents) and must stay
// one line: the CLI's bad-input contract.

#include <string>
#include <string_view>

namespace quadtrack {

/// `text` with its control characters (bytes below 0x20, and 0x7f) written as
/// escapes (\n, \r, \t, \xHH), so that a message quoting a YAML key with an
/// escaped newline, say, stays one line. Other bytes are kept. Idempotent.
std::string printable(std::string_view text);

}  // namespace quadtrack
