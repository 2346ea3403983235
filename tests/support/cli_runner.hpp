#pragma once
// Runs the `quadtrack` command line in-process for the CLI tests.

#include <doctest/doctest.h>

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

/// Exactly one line (the CLI's error contract).
inline bool oneLine(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// The bad-input contract: exit 2 and one line on stderr that contains `part`
/// (the file, key or flag it names).
inline void checkBadInput(const CliOutcome& o, const std::string& part) {
  CHECK_MESSAGE(o.code == 2, o.err);
  CHECK_MESSAGE(oneLine(o.err), o.err);
  CHECK_MESSAGE(contains(o.err, part), o.err);
}

}  // namespace quadtrack::test
