#pragma once
// Runs the `quadtrack` command line in-process for the CLI tests.

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "src/cli/cli.hpp"
#include "support/scratch.hpp"

namespace quadtrack::test {

struct CliOutcome {
  int code;
  std::string out, err;
};

/// `quadtrack args...`, with stdout and stderr captured.
inline CliOutcome cli(std::vector<std::string> args) {
  args.insert(args.begin(), "quadtrack");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = cli::runCli(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

/// An empty temporary folder path (removed if it existed), unique per `name`.
inline std::filesystem::path freshDir(const std::string& name) {
  const std::filesystem::path dir = scratchPath("cli_test_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

/// Exactly one line (the CLI's error contract).
inline bool oneLine(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

}  // namespace quadtrack::test
