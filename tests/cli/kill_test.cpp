// The kill test (docs/commands/outputs.md): `run` with its figures and `tune planner
// --checkpoint` killed with SIGKILL at seeded random instants, the two cases the
// output contract's matrix (output_contract_test.cpp) does not kill: its `run`
// is a quick run without figures, and it kills no journal. After every kill
// the output holds the earlier result whole or the new one whole (nothing
// half-written under a final name), and a rerun ends with the result of an
// uninterrupted run. QUADTRACK_KILL_COUNT sets the kills per command (`run`
// 20, as the matrix kills each output, and the checkpoint 50; 12 under
// AddressSanitizer, whose processes are slower).

#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "support/cli_runner.hpp"
#include "support/kill_loop.hpp"
#include "support/test_data.hpp"

namespace fs = std::filesystem;
using quadtrack::test::madeDir;
using quadtrack::test::cli;
using quadtrack::test::Snapshot;
using quadtrack::test::snapshot;

namespace {

constexpr unsigned kSeed = 20261216;

int killCount(int release_count) {
  if (const char* env = std::getenv("QUADTRACK_KILL_COUNT")) return std::max(1, std::atoi(env));
#if defined(__SANITIZE_ADDRESS__)
  (void)release_count;
  return 12;
#else
  return release_count;
#endif
}

// `run` is killed as often as the matrix kills every output; the checkpoint,
// whose resume is what is checked, more.
constexpr int kRunKills = 20;
constexpr int kCheckpointKills = 50;

double secondsOf(const std::vector<std::string>& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const quadtrack::test::ProcessOutcome o = quadtrack::test::runQuadtrack(args);
  REQUIRE_MESSAGE(o.code == 0, o.err);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Starts the command and kills it after `delay_s`; true when the kill met a
// running process (false: it had ended first, with `*code`).
bool killAfter(const std::vector<std::string>& args, double delay_s, int* code) {
  const pid_t pid = quadtrack::test::spawnQuadtrack(args, quadtrack::test::SpawnOptions{});
  REQUIRE(pid > 0);
  std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  ::kill(pid, SIGKILL);
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

// What is beside a results folder after the kills: the folder, and staging
// folders of killed jobs (".<name>.quadtrack-<pid>-*", removed by the next job).
std::vector<std::string> strays(const fs::path& dir, const std::string& name) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("." + name + ".quadtrack-", 0) == 0 || n.find(".tmp-") != std::string::npos)
      out.push_back(n);
  }
  return out;
}

// The two runs' uninterrupted results (they must differ), the target left
// holding the first's; then `args` killed alternately kRunKills times (killCount) into
// `target` (the shared loop, support/kill_loop.hpp), and a rerun that ends
// with the uninterrupted result and removes what killed jobs left. Returns
// the uninterrupted results.
std::vector<Snapshot> killAlternating(const std::vector<std::vector<std::string>>& args, const fs::path& target) {
  quadtrack::test::KillJob job;
  job.name = target.filename().string();
  job.args = args;
  job.target = target;
  job.max_delay_s = 0.0;  // the longer run's time
  for (const auto& a : args) {
    job.max_delay_s = std::max(job.max_delay_s, secondsOf(a));
    job.results.push_back(snapshot(target));
  }
  REQUIRE(job.results[0] != job.results[1]);
  REQUIRE(secondsOf(args[0]) > 0.0);  // the target holds result 0 again
  const std::vector<Snapshot>& results = job.results;
  job.seed = kSeed;
  job.kills = killCount(kRunKills);
  const quadtrack::test::KillCount c = quadtrack::test::killAlternating(job);
  MESSAGE(job.name << ": " << c.killed << " kills survived, " << c.ended << " runs ended before their kill");
  const std::size_t last = 1 - c.holds;
  REQUIRE(quadtrack::test::runQuadtrack(args[last]).code == 0);
  CHECK(snapshot(target) == results[last]);
  CHECK(strays(target.parent_path(), target.filename().string()).empty());
  return results;
}

}  // namespace

TEST_CASE("quadtrack run killed at random instants leaves the earlier results folder whole or the new one complete") {
  const fs::path dir = madeDir("kill_run");
  const fs::path out = dir / "R";
  const std::vector<std::vector<std::string>> args = {
      {"run", "--no-walk", "--out", out.string(), "--r", "0.02"},
      {"run", "--no-walk", "--out", out.string(), "--r", "0.03"}};
  const std::vector<Snapshot> results = killAlternating(args, out);
  CHECK(results[0].count("fig10_error.png") == 1);  // with figures: kills landed while gnuplot drew too
}

TEST_CASE("a run killed while gnuplot draws leaves no gnuplot drawing into its staging folder") {
  // The flaky leftover of the kill test above: a gnuplot orphan went on writing
  // figures into the killed job's staging folder while the next job removed it.
  const fs::path dir = madeDir("kill_gnuplot");
  const std::vector<std::string> args = {"run", "--no-walk", "--out", (dir / "R").string()};
  bool seen = false;
  for (int attempt = 0; attempt < 5 && !seen; ++attempt) {
    const pid_t pid = quadtrack::test::spawnQuadtrack(args, quadtrack::test::SpawnOptions{});
    REQUIRE(pid > 0);
    std::vector<pid_t> children;
    int status = 0;
    // Until gnuplot starts (or the run ends without our seeing it).
    while (children.empty() && ::waitpid(pid, &status, WNOHANG) == 0) {
      children = quadtrack::test::childrenOf(pid, "gnuplot");
      if (children.empty()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (children.empty()) continue;  // ended first: try again
    seen = true;
    ::kill(pid, SIGKILL);
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    CHECK_MESSAGE(quadtrack::test::allGoneWithin(children, 2.0), "gnuplot outlived the killed run");
  }
  REQUIRE_MESSAGE(seen, "no run was caught while gnuplot drew");
  // The next run removes the killed one's staging folder, and nothing writes it again.
  REQUIRE(quadtrack::test::runQuadtrack(args).code == 0);
  CHECK(strays(dir, "R").empty());
}

TEST_CASE("tune planner --checkpoint killed at random instants resumes to the uninterrupted result") {
  const fs::path dir = madeDir("kill_tune");
  REQUIRE(cli({"scenarios", "generate", "--count", "6", "--seed", "9", "--out",
               (dir / "worlds").string()})
              .code == 0);
  const fs::path ck = dir / "job.ck", out = dir / "tuned.yaml", ref = dir / "ref.yaml";
  std::vector<std::string> job = {"tune", "planner", "--scenarios", (dir / "worlds").string(),
                                  "--min-clearance", "0.1", "--max-evals", "40", "--jobs", "1"};
  std::vector<std::string> reference = job;
  reference.insert(reference.end(), {"--out", ref.string()});
  const double t = secondsOf(reference);
  const Snapshot expected = snapshot(ref);
  job.insert(job.end(), {"--out", out.string(), "--checkpoint", ck.string()});

  std::mt19937 random(kSeed);
  std::uniform_real_distribution<double> instant(0.0, t);
  int killed = 0, ended = 0;
  // A resumed run has less left to do than the reference's t, so some runs end
  // before their kill (more of them on a loaded machine, where t was long):
  // runs go on until that many kills have landed, up to three times as many.
  const int kills = killCount(kCheckpointKills);
  for (int k = 0; k < 3 * kills && killed < kills; ++k) {
    int code = 0;
    if (killAfter(job, instant(random), &code)) {
      ++killed;
    } else {
      ++ended;
      REQUIRE(code == 0);
    }
    // --out is absent until a run completes, then always the uninterrupted result.
    const Snapshot now = snapshot(out);
    CHECK_MESSAGE((now.empty() || now == expected), "kill " << k << " left a partial " << out);
    if (!now.empty()) {
      // Start afresh after a completed run, so that kills keep meeting evaluations.
      fs::remove(ck);
      fs::remove(out);
    }
  }
  MESSAGE("tune planner: " << killed << " kills survived, " << ended << " runs ended first");
  CHECK(killed >= kills / 2);
  REQUIRE(quadtrack::test::runQuadtrack(job).code == 0);
  CHECK(snapshot(out) == expected);
}
