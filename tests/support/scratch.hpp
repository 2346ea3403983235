#pragma once
// Scratch files of the tests. Each test process gets names of its own, so that
// test binaries running at the same time (ctest -j, a sanitizer build beside a
// release one, another checkout's suite) never write each other's files.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

namespace quadtrack::test {

/// temp/quadtrack_<pid>_<name>; nothing is created or removed.
inline std::filesystem::path scratchPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("quadtrack_" + std::to_string(::getpid()) + "_" + name);
}

/// An empty temporary folder path (removed if it existed), unique per `name`.
inline std::filesystem::path freshDir(const std::string& name) {
  const std::filesystem::path dir = scratchPath("cli_test_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

/// freshDir(name), created empty.
inline std::filesystem::path madeDir(const std::string& name) {
  const std::filesystem::path dir = freshDir(name);
  std::filesystem::create_directories(dir);
  return dir;
}

/// The bytes of a file ("" when it cannot be read).
inline std::string slurpFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Writes `text` to `path` (replacing it); returns the path.
inline std::string writeFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path.string();
}

/// The names in a folder (links not followed).
inline std::set<std::string> entryNames(const std::filesystem::path& dir) {
  std::set<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

}  // namespace quadtrack::test
