#pragma once
// What every fuzz target checks: a parser given any bytes either returns or
// throws the error of bad input (io::InputError, ParamError) with a message of
// one line, as the CLI prints it. Anything else (a crash, a sanitizer report,
// another exception, a message of several lines) fails the target.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::fuzz {

inline void requireOneLine(const char* message) {
  if (std::strchr(message, '\n') != nullptr) {
    std::fprintf(stderr, "bad-input message of more than one line: %s\n", message);
    std::abort();
  }
}

/// Runs `parse()`, accepting a result or a one-line bad-input error.
template <typename Parse>
void expectContract(const Parse& parse) {
  try {
    parse();
  } catch (const io::InputError& e) {
    requireOneLine(e.what());
  } catch (const ParamError& e) {
    requireOneLine(e.what());
  }
}

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// The bytes as a file of this process (loaders that read paths are fuzzed
/// through the path a user gives them).
inline std::string scratchFile(const std::string& content, const char* extension) {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    return std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp");
  }();
  const std::string path =
      dir + "/quadtrack_fuzz_" + std::to_string(::getpid()) + extension;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
  return path;
}

}  // namespace quadtrack::fuzz
