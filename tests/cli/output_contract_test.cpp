// The output contract over the command registry (docs/commands/outputs.md):
// every output flag a registered command declares (cli::registeredOutputs,
// so a new command is covered without a line here) is given the hostile
// outputs of the matrix below, and is killed with SIGKILL at random instants
// while it writes. The quick runs are the registry's own (OutputFlag::example).
// QUADTRACK_KILL_COUNT sets the kills per output (20; 5 under AddressSanitizer).

#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "quadtrack/io/files.hpp"
#include "src/cli/cli.hpp"
#include "support/kill_loop.hpp"
#include "support/scratch.hpp"

namespace fs = std::filesystem;
using quadtrack::cli::OutputFlag;
using quadtrack::cli::OutputKind;
using quadtrack::test::KillCount;

namespace {

const fs::path kSource = fs::path(QUADTRACK_TEST_DATA_DIR).parent_path().parent_path();
constexpr double kTimeoutS = 60.0;  // a run that blocks (a FIFO opened) ends the case
constexpr unsigned kSeed = 20261220;

int killCount() {
  if (const char* env = std::getenv("QUADTRACK_KILL_COUNT")) return std::max(1, std::atoi(env));
#if defined(__SANITIZE_ADDRESS__)
  return 5;  // AddressSanitizer's processes start and run several times slower
#else
  return 20;
#endif
}

std::string name(const OutputFlag& f) {
  return f.command + " " + f.flag + (f.label.empty() ? "" : " (" + f.label + ")");
}

fs::path contractDir(const std::string& tag) {
  std::string safe;
  for (char c : tag) safe += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  const fs::path dir = quadtrack::test::scratchPath("contract_" + safe);
  fs::remove_all(dir);
  fs::create_directories(dir / "in");
  return dir;
}

struct Run {
  int code = -1;  // exit code; -1 killed, -2 still running at the deadline (killed then)
  std::string err;
};

// `quadtrack args...` in its own process, started in `cwd` (stdin /dev/null).
quadtrack::test::SpawnOptions in(const fs::path& cwd, const fs::path& err_file) {
  quadtrack::test::SpawnOptions options;
  options.cwd = cwd.string();
  options.err_file = err_file.string();
  return options;
}

Run runIn(const fs::path& cwd, const std::vector<std::string>& args) {
  const fs::path err = cwd.parent_path() / (cwd.filename().string() + ".stderr");
  const pid_t pid = quadtrack::test::spawnQuadtrack(args, in(cwd, err));
  REQUIRE(pid > 0);
  Run r;
  r.code = quadtrack::test::waitQuadtrack(pid, kTimeoutS);
  r.err = quadtrack::test::slurpFile(err.string());
  return r;
}

// `quadtrack args...` in this process, started in `cwd` (the matrix's runs:
// a process each would cost its start-up, 0.3 s, a few hundred times).
Run runHere(const fs::path& cwd, const std::vector<std::string>& args) {
  const fs::path back = fs::current_path();
  fs::current_path(cwd);
  std::vector<std::string> all = args;
  all.insert(all.begin(), "quadtrack");
  std::vector<const char*> argv;
  for (const std::string& a : all) argv.push_back(a.c_str());
  std::ostringstream out, err;
  Run r;
  r.code = quadtrack::cli::runCli(static_cast<int>(argv.size()), argv.data(), out, err);
  r.err = err.str();
  fs::current_path(back);
  return r;
}

// A new ipc:// endpoint for a run (sim binds one).
std::string ipcEndpoint() {
  static int n = 0;
  return "ipc://" + quadtrack::test::scratchPath("contract_" + std::to_string(++n) + ".ipc").string();
}

std::string substituted(std::string a, const fs::path& prep) {
  for (std::size_t p; (p = a.find("{prep}")) != std::string::npos;) a.replace(p, 6, prep.string());
  for (std::size_t p; (p = a.find("{ipc}")) != std::string::npos;) a.replace(p, 5, ipcEndpoint());
  return a;
}

// The example's arguments: "{out}" -> out, "@path" -> a copy of the
// repository's file or folder (or of one `prepare` made) in dir/in, made
// once; "{prep}" -> prep, "{ipc}" -> a new endpoint.
std::vector<std::string> arguments(const OutputFlag& f, const std::vector<std::string>& tail,
                                   const fs::path& dir, const std::string& out,
                                   const fs::path& prep, std::vector<fs::path>* inputs = nullptr) {
  std::vector<std::string> args;
  std::istringstream words(f.command);
  for (std::string w; words >> w;) args.push_back(w);
  std::vector<std::string> example = f.example;
  example.insert(example.end(), tail.begin(), tail.end());
  for (const std::string& a : example) {
    if (a == "{out}") {
      args.push_back(out);
      continue;
    }
    if (a.size() > 1 && a[0] == '@') {
      const std::string rest = a.substr(1);
      const fs::path source =
          rest.rfind("{prep}", 0) == 0 ? fs::path(substituted(rest, prep)) : kSource / rest;
      const fs::path copy = dir / "in" / source.filename();
      if (!fs::exists(copy)) fs::copy(source, copy, fs::copy_options::recursive);
      if (inputs != nullptr && std::find(inputs->begin(), inputs->end(), copy) == inputs->end())
        inputs->push_back(copy);
      args.push_back(copy.string());
      continue;
    }
    args.push_back(substituted(a, prep));
  }
  return args;
}

// What `prepare` makes, once per output (shared by its cases).
fs::path prepared(const OutputFlag& f) {
  if (f.prepare.empty()) return {};
  static std::map<std::string, fs::path> made;
  const std::string key = name(f);
  if (made.count(key)) return made[key];
  const fs::path dir = contractDir("prep " + key);
  const fs::path prep = dir / "prep";
  fs::create_directories(prep);
  for (const std::vector<std::string>& run : f.prepare) {
    std::vector<std::string> args;
    for (const std::string& a : run)
      args.push_back(a.size() > 1 && a[0] == '@' ? (kSource / a.substr(1)).string()
                                                 : substituted(a, prep));
    // 0, or 1 for a serve whose recording ends (camera_ended) with its log whole.
    const Run r = runIn(dir, args);
    REQUIRE_MESSAGE((r.code == 0 || (r.code == 1 && args.front() == "serve")),
                    key << ": prepare failed: " << r.err);
  }
  return made[key] = prep;
}

using quadtrack::test::Snapshot;
using quadtrack::test::snapshot;

std::set<std::string> entries(const fs::path& dir) { return quadtrack::test::entryNames(dir); }

bool oneLine(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

// A result of this command, as a results folder or a file must be.
void checkComplete(const OutputFlag& f, const fs::path& out) {
  if (f.kind != OutputKind::kFolder) {
    CHECK_MESSAGE(fs::is_regular_file(out), name(f) << ": " << out << " not written");
    return;
  }
  REQUIRE_MESSAGE(fs::is_directory(out), name(f) << ": " << out << " not written");
  std::ifstream marker(out / quadtrack::io::kResultMarker);
  std::string first;
  std::getline(marker, first);
  CHECK_MESSAGE(first == "quadtrack " + f.command, name(f) << ": marker names '" << first << "'");
}

// --- the matrix --------------------------------------------------------------

struct Tally {
  std::map<std::string, std::map<std::string, std::pair<int, int>>> cells;  // output -> case -> (pass, run)
  void add(const std::string& output, const std::string& c, bool pass) {
    auto& cell = cells[output][c];
    cell.first += pass ? 1 : 0;
    cell.second += 1;
  }
};

// One refused output: exit 2 with one line on stderr that names `path` (or
// `names`), nothing left beside it, and `unchanged` still true.
bool refused(const OutputFlag& f, const std::string& what, const fs::path& dir,
             const std::vector<std::string>& args, const std::string& names_part,
             const std::function<bool()>& unchanged, bool own_process = false) {
  const std::set<std::string> before = entries(dir);
  const Run r = own_process ? runIn(dir, args) : runHere(dir, args);
  const std::set<std::string> after = entries(dir);
  const bool ok = r.code == 2 && oneLine(r.err) && r.err.find(names_part) != std::string::npos &&
                  before == after && unchanged();
  CHECK_MESSAGE(ok, name(f) << " [" << what << "]: exit " << r.code << ", stderr: " << r.err
                            << std::string(before == after ? "" : " (the folder changed)")
                            << std::string(unchanged() ? "" : " (the output was changed)"));
  return ok;
}

std::optional<fs::path> deviceNode(const fs::path& dir) {
  const fs::path node = dir / "null_device";
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) return node;
  return std::nullopt;  // no CAP_MKNOD: /dev/null is the device
}

void matrix(const OutputFlag& f, Tally& tally) {
  const std::string key = name(f);
  const fs::path dir = contractDir("matrix " + key);
  const fs::path prep = prepared(f);
  const bool folder = f.kind == OutputKind::kFolder;
  const auto args = [&](const std::string& out, std::vector<fs::path>* inputs = nullptr) {
    return arguments(f, {}, dir, out, prep, inputs);
  };

  // A new output, then the same command over its own earlier result: written.
  std::vector<fs::path> inputs;
  const fs::path R = dir / (folder ? "R" : "result" + f.extension);
  {
    const Run first = runHere(dir, args(R.string(), &inputs));
    const Run again = first.code == f.exit_code ? runHere(dir, args(R.string())) : first;
    const bool ok = first.code == f.exit_code && again.code == f.exit_code;
    CHECK_MESSAGE(ok, key << ": the quick run failed: exit " << first.code << "/" << again.code
                          << ": " << first.err << again.err);
    if (ok) checkComplete(f, R);
    tally.add(key, "new, then its own result", ok);
  }
  const Snapshot result = snapshot(R);

  // A symbolic link to what it could write (a folder, a file): not followed.
  {
    const fs::path target = dir / "link_target", link = dir / "link";
    if (folder) fs::create_directories(target);
    else std::ofstream(target) << "keep\n";
    fs::create_symlink(target, link);
    tally.add(key, "symlink", refused(f, "symlink", dir, args(link.string()), "symbolic link", [&] {
                return fs::is_symlink(link) && (folder ? fs::is_empty(target)
                                                       : quadtrack::test::slurpFile(target.string()) == "keep\n");
              }));
  }
  // A dangling link: nothing is made at its target.
  {
    const fs::path link = dir / "dangling";
    fs::create_symlink(dir / "nowhere", link);
    tally.add(key, "dangling link",
              refused(f, "dangling link", dir, args(link.string()), "symbolic link",
                      [&] { return fs::is_symlink(link) && !fs::exists(dir / "nowhere"); }));
  }
  // A FIFO: refused at once, never opened (a write would block).
  {
    const fs::path fifo = dir / "fifo";
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    // In a process of its own, ended after kTimeoutS if it blocks.
    tally.add(key, "FIFO", refused(f, "FIFO", dir, args(fifo.string()), "FIFO",
                                   [&] { return fs::is_fifo(fifo); }, true));
  }
  // A device node (made here when the test may, else /dev/null).
  {
    const std::optional<fs::path> made = deviceNode(dir);
    const fs::path device = made ? *made : fs::path("/dev/null");
    tally.add(key, "device node", refused(f, "device", dir, args(device.string()),
                                          folder ? "not a folder" : "character device",
                                          [&] { return fs::is_character_file(device); }));
  }
  // A folder of someone else's files (for a single file: any folder).
  {
    const fs::path mine = dir / "mine";
    fs::create_directories(mine);
    std::ofstream(mine / "notes.txt") << "mine\n";
    tally.add(key, "non-empty foreign folder",
              refused(f, "foreign folder", dir, args(mine.string()), "mine", [&] {
                return entries(mine) == std::set<std::string>{"notes.txt"} &&
                       quadtrack::test::slurpFile((mine / "notes.txt").string()) == "mine\n";
              }));
  }
  // Another command's result (results folders only).
  if (folder) {
    const fs::path other = dir / "other";
    fs::create_directories(other);
    std::ofstream(other / quadtrack::io::kResultMarker) << "quadtrack contract-test\n";
    tally.add(key, "another command's result",
              refused(f, "another command's result", dir, args(other.string()),
                      "holds the result of 'quadtrack contract-test'",
                      [&] { return entries(other).size() == 1; }));
  }
  // Each input as the output: by its path, as ./in/<name>, through a hard link;
  // a results folder also as the folder holding the inputs.
  {
    const auto same = [&](const fs::path& input, const std::string& spelled, const std::string& what) {
      const Snapshot before = snapshot(input);
      const std::set<std::string> in_before = entries(dir / "in");
      tally.add(key, "an input as output",
                refused(f, what, dir, args(spelled), "", [&] {
                  return snapshot(input) == before && entries(dir / "in") == in_before;
                }));
    };
    for (const fs::path& input : inputs) {
      same(input, input.string(), "input " + input.filename().string());
      same(input, "./in/" + input.filename().string(), "./in/" + input.filename().string());
      if (fs::is_directory(input)) continue;  // folders have no hard links
      const fs::path hard = dir / ("hard_" + input.filename().string());
      fs::create_hard_link(input, hard);
      same(input, hard.string(), "hard link to " + input.filename().string());
      fs::remove(hard);
    }
    if (folder && !inputs.empty()) same(inputs.front(), (dir / "in").string(), "the inputs' folder");
    if (inputs.empty()) MESSAGE(key << ": its quick run reads no input file: no input-as-output case");
  }
  // The current folder.
  tally.add(key, "'.'", refused(f, ".", dir, args("."), "", [&] { return true; }));
  // A second job while one writes: the test holds the output's lock as a job does.
  {
    const std::string lock = quadtrack::io::outputLockPath(R.string());
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
    REQUIRE(fd >= 0);
    REQUIRE(::flock(fd, LOCK_EX) == 0);
    const std::string line = std::to_string(::getpid()) + " quadtrack contract-test\n";
    REQUIRE(::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size()));
    tally.add(key, "concurrent second run",
              refused(f, "concurrent", dir, args(R.string()),
                      "in use by another quadtrack job (pid " + std::to_string(::getpid()),
                      [&] { return snapshot(R) == result; }));
    ::unlink(lock.c_str());
    ::close(fd);
  }
  CHECK(snapshot(R) == result);
}

// --- the kill test -----------------------------------------------------------

KillCount kills(const OutputFlag& f) {
  const std::string key = name(f);
  const fs::path dir = contractDir("kill " + key);
  const fs::path prep = prepared(f);
  quadtrack::test::KillJob job;
  job.name = key;
  job.target = dir / (f.kind == OutputKind::kFolder ? "R" : "result" + f.extension);
  job.args = {arguments(f, {}, dir, job.target.string(), prep),
              arguments(f, f.variant, dir, job.target.string(), prep)};
  // The two uninterrupted results, and whether a run repeats its own.
  double t = 0.0;
  for (const auto& a : job.args) {
    const auto t0 = std::chrono::steady_clock::now();
    const Run r = runIn(dir, a);
    REQUIRE_MESSAGE(r.code == f.exit_code, key << ": " << r.err);
    t = std::max(t, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    job.results.push_back(snapshot(job.target));
  }
  REQUIRE(runIn(dir, job.args[0]).code == f.exit_code);
  job.exact = snapshot(job.target) == job.results[0];  // deterministic: compare bytes, else names
  const std::set<std::string> beside = entries(dir);
  job.spawn = in(dir, dir.parent_path() / (dir.filename().string() + ".kill.stderr"));
  job.exit_code = f.exit_code;
  job.max_delay_s = t;
  job.seed = kSeed;
  job.kills = killCount();
  const KillCount count = quadtrack::test::killAlternating(job);
  // The next run ends with the uninterrupted result and removes what the
  // killed jobs left beside it.
  const std::size_t last = 1 - count.holds;
  REQUIRE(runIn(dir, job.args[last]).code == f.exit_code);
  const Snapshot now = snapshot(job.target);
  CHECK((job.exact ? now == job.results[last]
                   : quadtrack::test::fileNames(now) == quadtrack::test::fileNames(job.results[last])));
  CHECK_MESSAGE(entries(dir) == beside, key << ": strays beside the output after the rerun");
  return count;
}

}  // namespace

TEST_CASE("every output flag declared in the registry is a named output option, and every output option is declared") {
  const std::vector<std::string> undeclared = quadtrack::cli::undeclaredOutputOptions();
  for (const std::string& u : undeclared) CHECK_MESSAGE(false, u << " is an output option that addOutput did not declare");
  CHECK(!quadtrack::cli::registeredOutputs().empty());
}

TEST_CASE("every registered output refuses links, FIFOs, devices, foreign folders, its inputs, '.' and a second job") {
  Tally tally;
  for (const OutputFlag& f : quadtrack::cli::registeredOutputs()) matrix(f, tally);
  std::ostringstream report;
  report << "output contract matrix (pass/run):\n";
  for (const auto& [output, cases] : tally.cells) {
    report << "  " << output << ":";
    for (const auto& [c, cell] : cases) report << " " << c << " " << cell.first << "/" << cell.second << ";";
    report << "\n";
  }
  MESSAGE(report.str());
}

namespace {

// The outputs to kill, every other one from `first`: two test cases that CTest
// runs side by side (-j2).
void killEvery(std::size_t first) {
  std::ostringstream report;
  std::size_t k = 0;
  for (const OutputFlag& f : quadtrack::cli::registeredOutputs()) {
    // A journal is appended and resumed from, not replaced: tests/cli/kill_test.cpp
    // kills tune planner --checkpoint and checks the resumed result.
    if (f.kind == OutputKind::kJournal || !f.kill_test) continue;
    if (k++ % 2 != first) continue;
    const KillCount c = kills(f);
    report << "  " << name(f) << ": " << c.killed << " kills, " << c.ended << " runs ended first, "
           << c.children_seen << " children seen\n";
  }
  MESSAGE("kill test:\n" << report.str());
}

}  // namespace

TEST_CASE("registered outputs killed with SIGKILL at random instants leave the earlier result whole or the new one complete, no strays and no children (1 of 2)") {
  killEvery(0);
}

TEST_CASE("registered outputs killed with SIGKILL at random instants leave the earlier result whole or the new one complete, no strays and no children (2 of 2)") {
  killEvery(1);
}
