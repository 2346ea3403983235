#pragma once
// The `quadtrack` binary in a process of its own: for what an in-process run
// cannot show (what the codecs print on the real stderr, a kill at any
// instant, the processes a job starts). The one place tests start it.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "support/scratch.hpp"

extern char** environ;

namespace quadtrack::test {

/// Where a started `quadtrack` reads and writes: files ("/dev/null" drops or
/// gives nothing) and the folder it starts in ("" : this process's).
struct SpawnOptions {
  std::string out_file = "/dev/null";
  std::string err_file = "/dev/null";
  std::string in_file = "/dev/null";
  std::string cwd;
};

/// Starts `quadtrack args...` as `options` say. Returns the pid (<= 0 when
/// it could not start).
inline pid_t spawnQuadtrack(const std::vector<std::string>& args, const SpawnOptions& options) {
  std::vector<std::string> argv_s = args;
  argv_s.insert(argv_s.begin(), QUADTRACK_BINARY);
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!options.cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, options.cwd.c_str());
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, options.in_file.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, options.out_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, options.err_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, QUADTRACK_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

/// Starts `quadtrack args...` with stdout and stderr to the given files.
inline pid_t spawnQuadtrack(const std::vector<std::string>& args, const std::string& out_file,
                            const std::string& err_file) {
  SpawnOptions options;
  options.out_file = out_file;
  options.err_file = err_file;
  return spawnQuadtrack(args, options);
}

/// What waitQuadtrack returns for a process killed by a signal, and for one
/// still running at its deadline (then killed).
constexpr int kKilledBySignal = -1;
constexpr int kPastDeadline = -2;

/// Waits for `pid`, killing it (SIGKILL) once `timeout_s` has passed. Its
/// exit code, kKilledBySignal or kPastDeadline.
inline int waitQuadtrack(pid_t pid, double timeout_s = std::numeric_limits<double>::infinity()) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::min(timeout_s, 1e6)));
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0) return kKilledBySignal;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return kPastDeadline;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : kKilledBySignal;
}

struct ProcessOutcome {
  int code = kKilledBySignal;  // exit code, or kKilledBySignal / kPastDeadline
  std::string out, err;
};

/// Runs `quadtrack args...` to its end (or `timeout_s`), with what it printed.
inline ProcessOutcome runQuadtrack(const std::vector<std::string>& args, SpawnOptions options = {},
                                   double timeout_s = std::numeric_limits<double>::infinity()) {
  static int runs = 0;
  const std::string tag = "process" + std::to_string(++runs);
  options.out_file = scratchPath(tag + ".out").string();
  options.err_file = scratchPath(tag + ".err").string();
  ProcessOutcome o;
  const pid_t pid = spawnQuadtrack(args, options);
  if (pid <= 0) return o;
  o.code = waitQuadtrack(pid, timeout_s);
  o.out = slurpFile(options.out_file);
  o.err = slurpFile(options.err_file);
  std::remove(options.out_file.c_str());
  std::remove(options.err_file.c_str());
  return o;
}

// --- processes in /proc ----------------------------------------------------

/// A process's command name, state and parent from /proc/PID/stat
/// ("pid (comm) state ppid ..."); nullopt once it is gone.
struct ProcStat {
  std::string comm;
  char state = 0;
  long ppid = 0;
};
inline std::optional<ProcStat> procStat(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return std::nullopt;
  const std::size_t open = line.find('('), close = line.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return std::nullopt;
  ProcStat p;
  p.comm = line.substr(open + 1, close - open - 1);
  if (std::sscanf(line.c_str() + close + 1, " %c %ld", &p.state, &p.ppid) != 2) return std::nullopt;
  return p;
}

/// The processes whose parent is `parent` (named `comm` when it is given).
inline std::vector<pid_t> childrenOf(pid_t parent, const std::string& comm = "") {
  std::vector<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string n = e.path().filename().string();
    if (n.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(n));
    const std::optional<ProcStat> p = procStat(pid);
    if (p && p->ppid == parent && (comm.empty() || p->comm == comm)) out.push_back(pid);
  }
  return out;
}

/// Alive: in /proc and not a zombie (a child killed with its parent waits for
/// init, which may be slow to reap it, as a zombie).
inline bool alive(pid_t pid) {
  const std::optional<ProcStat> p = procStat(pid);
  return p && p->state != 'Z';
}

/// True when none of `pids` is alive within `limit_s`.
inline bool allGoneWithin(const std::vector<pid_t>& pids, double limit_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
  for (;;) {
    bool gone = true;
    for (pid_t p : pids) gone = gone && !alive(p);
    if (gone) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace quadtrack::test
