#pragma once
// The `quadtrack` binary in a process of its own: for what an in-process run
// cannot show (what the codecs print on the real stderr, a kill at any instant).

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/scratch.hpp"

extern char** environ;

namespace quadtrack::test {

/// Starts `quadtrack args...` with stdout and stderr to the given files
/// ("/dev/null" to drop them). Returns the pid (<= 0 when it could not start).
inline pid_t spawnQuadtrack(const std::vector<std::string>& args, const std::string& out_file,
                            const std::string& err_file) {
  std::vector<std::string> argv_s = args;
  argv_s.insert(argv_s.begin(), QUADTRACK_BINARY);
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, QUADTRACK_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

struct ProcessOutcome {
  int code = -1;  // exit code, or -1 when killed by a signal
  std::string out, err;
};

inline std::string slurpFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Runs `quadtrack args...` to its end, with what it printed.
inline ProcessOutcome runQuadtrack(const std::vector<std::string>& args) {
  const std::string out = scratchPath("process.out").string();
  const std::string err = scratchPath("process.err").string();
  ProcessOutcome o;
  const pid_t pid = spawnQuadtrack(args, out, err);
  if (pid <= 0) return o;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
  }
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.out = slurpFile(out);
  o.err = slurpFile(err);
  return o;
}

}  // namespace quadtrack::test
