#pragma once
// Scratch files of the tests. Each test process gets names of its own, so that
// test binaries running at the same time (ctest -j, a sanitizer build beside a
// release one, another checkout's suite) never write each other's files.

#include <unistd.h>

#include <filesystem>
#include <string>

namespace quadtrack::test {

/// temp/quadtrack_<pid>_<name>; nothing is created or removed.
inline std::filesystem::path scratchPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("quadtrack_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace quadtrack::test
