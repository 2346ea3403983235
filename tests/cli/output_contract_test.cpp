// The output contract over the command registry (docs/commands/outputs.md):
// every output flag a registered command declares (cli::registeredOutputs,
// so a new command is covered without a line here) is given the hostile
// outputs of the matrix below, and is killed with SIGKILL at random instants
// while it writes. The quick runs are the registry's own (OutputFlag::example).
// QUADTRACK_KILL_COUNT sets the kills per output (20; 5 under AddressSanitizer).

#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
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
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "quadtrack/io/files.hpp"
#include "src/cli/cli.hpp"
#include "support/process.hpp"
#include "support/scratch.hpp"

extern char** environ;

namespace fs = std::filesystem;
using quadtrack::cli::OutputFlag;
using quadtrack::cli::OutputKind;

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

fs::path freshDir(const std::string& tag) {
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

// `quadtrack args...` started in `cwd`.
pid_t start(const fs::path& cwd, const std::vector<std::string>& args, const fs::path& err_file) {
  std::vector<std::string> argv_s = args;
  argv_s.insert(argv_s.begin(), QUADTRACK_BINARY);
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, QUADTRACK_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

Run runIn(const fs::path& cwd, const std::vector<std::string>& args) {
  const fs::path err = cwd.parent_path() / (cwd.filename().string() + ".stderr");
  const pid_t pid = start(cwd, args, err);
  REQUIRE(pid > 0);
  Run r;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(kTimeoutS);
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      r.code = -2;
      r.err = quadtrack::test::slurpFile(err.string());
      return r;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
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
  const fs::path dir = freshDir("prep " + key);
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

// Every regular file below `p` (relative path -> bytes), or p itself as "";
// empty when it does not exist.
using Snapshot = std::map<std::string, std::string>;
Snapshot snapshot(const fs::path& p) {
  Snapshot s;
  std::error_code ec;
  if (fs::is_symlink(p, ec)) return s;
  if (fs::is_regular_file(p, ec)) {
    s[""] = quadtrack::test::slurpFile(p.string());
  } else if (fs::is_directory(p, ec)) {
    for (const auto& e : fs::recursive_directory_iterator(p))
      if (e.is_regular_file()) s[fs::relative(e.path(), p).string()] = quadtrack::test::slurpFile(e.path().string());
  }
  return s;
}
std::set<std::string> names(const Snapshot& s) {
  std::set<std::string> out;
  for (const auto& [n, bytes] : s) out.insert(n);
  return out;
}

std::set<std::string> entries(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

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
  const fs::path dir = freshDir("matrix " + key);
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

struct ProcStat {
  std::string comm;
  char state = 0;
  long ppid = 0;
};
std::optional<ProcStat> procStat(pid_t pid) {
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
std::vector<pid_t> childrenOf(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string n = e.path().filename().string();
    if (n.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(n));
    const std::optional<ProcStat> p = procStat(pid);
    if (p && p->ppid == parent) out.push_back(pid);
  }
  return out;
}
bool alive(pid_t pid) {
  const std::optional<ProcStat> p = procStat(pid);
  return p && p->state != 'Z';
}

struct KillCount {
  int killed = 0, ended = 0, children_seen = 0;
};

KillCount kills(const OutputFlag& f) {
  const std::string key = name(f);
  const fs::path dir = freshDir("kill " + key);
  const fs::path prep = prepared(f);
  const fs::path R = dir / (f.kind == OutputKind::kFolder ? "R" : "result" + f.extension);
  const std::vector<std::vector<std::string>> args = {
      arguments(f, {}, dir, R.string(), prep), arguments(f, f.variant, dir, R.string(), prep)};
  // The two uninterrupted results, and whether a run repeats its own.
  std::vector<Snapshot> results;
  double t = 0.0;
  for (const auto& a : args) {
    const auto t0 = std::chrono::steady_clock::now();
    const Run r = runIn(dir, a);
    REQUIRE_MESSAGE(r.code == f.exit_code, key << ": " << r.err);
    t = std::max(t, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    results.push_back(snapshot(R));
  }
  REQUIRE(runIn(dir, args[0]).code == f.exit_code);
  const bool exact = snapshot(R) == results[0];  // deterministic: compare bytes, else names
  const auto matches = [&](const Snapshot& now, std::size_t which) {
    return exact ? now == results[which] : names(now) == names(results[which]);
  };
  const std::set<std::string> beside = entries(dir);

  std::mt19937 random(kSeed);
  std::uniform_real_distribution<double> instant(0.0, t);
  KillCount count;
  std::size_t holds = 0;
  for (int k = 0; k < 3 * killCount() && count.killed < killCount(); ++k) {
    const std::size_t next = 1 - holds;
    const double delay = instant(random);
    const pid_t pid = start(dir, args[next], dir.parent_path() / (dir.filename().string() + ".kill.stderr"));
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
      REQUIRE_MESSAGE((WIFEXITED(status) && WEXITSTATUS(status) == f.exit_code), key << ": a run failed");
    }
    // No child outlives the job (gnuplot, encoders): dead within 2 s.
    count.children_seen += static_cast<int>(children.size());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    bool gone = false;
    while (!gone && std::chrono::steady_clock::now() < deadline) {
      gone = std::none_of(children.begin(), children.end(), alive);
      if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    CHECK_MESSAGE(gone, key << ": a child of the killed job outlived it");
    const Snapshot now = snapshot(R);
    const bool earlier = matches(now, holds), complete = matches(now, next);
    CHECK_MESSAGE((earlier || complete),
                  key << ": kill " << k << " after " << delay << " s left " << R.string()
                      << " neither the earlier result nor the new one");
    if (complete && !earlier) holds = next;
    if (complete && earlier && exact) holds = (now == results[next]) ? next : holds;
  }
  // The next run ends with the uninterrupted result and removes what the
  // killed jobs left beside it.
  const std::size_t last = 1 - holds;
  REQUIRE(runIn(dir, args[last]).code == f.exit_code);
  CHECK(matches(snapshot(R), last));
  CHECK_MESSAGE(entries(dir) == beside, key << ": strays beside the output after the rerun");
  CHECK(count.killed >= killCount() / 2);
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
