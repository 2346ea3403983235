#pragma once
// The kill test's loop (docs/commands/outputs.md): a results-writing command
// killed with SIGKILL at seeded random instants, its output checked after
// each kill against the two uninterrupted results it may hold, and the
// processes it started checked to die with it. tests/cli/kill_test.cpp and
// the registry's kill test (tests/cli/output_contract_test.cpp) run it.

#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "support/process.hpp"

namespace quadtrack::test {

/// Every regular file below `p` (relative path -> bytes), or p itself as "";
/// empty when it does not exist or is a link.
using Snapshot = std::map<std::string, std::string>;
inline Snapshot snapshot(const std::filesystem::path& p) {
  namespace fs = std::filesystem;
  Snapshot s;
  std::error_code ec;
  if (fs::is_symlink(p, ec)) return s;
  if (fs::is_regular_file(p, ec)) {
    s[""] = slurpFile(p.string());
  } else if (fs::is_directory(p, ec)) {
    for (const auto& e : fs::recursive_directory_iterator(p))
      if (e.is_regular_file()) s[fs::relative(e.path(), p).string()] = slurpFile(e.path().string());
  }
  return s;
}

inline std::set<std::string> fileNames(const Snapshot& s) {
  std::set<std::string> out;
  for (const auto& [n, bytes] : s) out.insert(n);
  return out;
}

/// A job to kill: two runs with different results into `target`, which
/// holds results[0] when the loop starts.
struct KillJob {
  std::string name;                             // for messages
  std::vector<std::vector<std::string>> args;   // the two runs
  std::filesystem::path target;                 // their output
  std::vector<Snapshot> results;                // each run's uninterrupted output
  SpawnOptions spawn;                           // where they start, their stderr
  int exit_code = 0;                            // what an uninterrupted run exits with
  double max_delay_s = 1.0;                     // kills fall in [0, max_delay_s)
  unsigned seed = 0;
  int kills = 20;                               // kills wanted (runs: at most 3x)
  /// Bytes compared when the runs repeat themselves to the byte; else the
  /// files' names (a result with times in it).
  bool exact = true;
};

struct KillCount {
  int killed = 0, ended = 0, children_seen = 0;
  std::size_t holds = 0;  // which result the target holds at the end
};

/// Runs job.args alternately (always the one the target does not hold),
/// each killed after a random delay unless it ended first, until job.kills
/// kills have landed (at most 3 x job.kills runs). After each: every process
/// the job started is gone within 2 s, and the target holds the earlier
/// result or the new one. The caller reruns and checks what is left beside.
inline KillCount killAlternating(const KillJob& job) {
  const auto matches = [&](const Snapshot& now, std::size_t which) {
    return job.exact ? now == job.results[which] : fileNames(now) == fileNames(job.results[which]);
  };
  REQUIRE(matches(snapshot(job.target), 0));
  std::mt19937 random(job.seed);
  std::uniform_real_distribution<double> instant(0.0, job.max_delay_s);
  KillCount count;
  for (int k = 0; k < 3 * job.kills && count.killed < job.kills; ++k) {
    const std::size_t next = 1 - count.holds;
    const double delay = instant(random);
    const pid_t pid = spawnQuadtrack(job.args[next], job.spawn);
    REQUIRE(pid > 0);
    std::vector<pid_t> children;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(delay);
    int status = 0;
    bool ended = false;
    while (std::chrono::steady_clock::now() < until) {
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        ended = true;
        break;
      }
      for (pid_t c : childrenOf(pid))
        if (std::find(children.begin(), children.end(), c) == children.end()) children.push_back(c);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!ended) {
      ::kill(pid, SIGKILL);
      REQUIRE(::waitpid(pid, &status, 0) == pid);
    }
    if (WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) {
      ++count.killed;
    } else {
      ++count.ended;
      REQUIRE_MESSAGE((WIFEXITED(status) && WEXITSTATUS(status) == job.exit_code),
                      job.name << ": a run failed");
    }
    // No child outlives the job (gnuplot, encoders).
    count.children_seen += static_cast<int>(children.size());
    CHECK_MESSAGE(allGoneWithin(children, 2.0), job.name << ": a child of the killed job outlived it");
    const Snapshot now = snapshot(job.target);
    const bool earlier = matches(now, count.holds), complete = matches(now, next);
    CHECK_MESSAGE((earlier || complete), job.name << ": kill " << k << " after " << delay << " s left "
                                                  << job.target.string()
                                                  << " neither the earlier result nor the new one");
    if (complete && !earlier) count.holds = next;  // both: the two results look alike (names only)
  }
  CHECK_MESSAGE(count.killed >= job.kills / 2,
                job.name << ": " << count.killed << " kills of " << job.kills << " wanted");
  return count;
}

}  // namespace quadtrack::test
