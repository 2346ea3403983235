#pragma once
// Runs the quadtrack command line in-process and captures what it prints.

#include <sstream>
#include <string>
#include <vector>

#include "quadtrack/cli/cli.hpp"

namespace quadtrack::test {

struct CliOutcome {
  int code;
  std::string out, err;
};

/// `quadtrack <args...>`.
inline CliOutcome cli(std::vector<std::string> args) {
  args.insert(args.begin(), "quadtrack");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = cli::runCli(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

/// Exactly one line (what bad input must print on stderr).
inline bool oneLine(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

}  // namespace quadtrack::test
