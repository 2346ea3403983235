// Bounds on flags and inputs, and names as data (docs/commands/outputs.md,
// docs/formats.md "Names" and "Limits"): a work budget checked before the
// work, integers that do not fit refused rather than clamped, bounded reads
// of every input file, and hip names that cannot break the files they go in.

#include <doctest/doctest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/cli_runner.hpp"
#include "support/process.hpp"
#include "support/test_data.hpp"

using quadtrack::test::checkBadInput;
using quadtrack::test::cli;
using Outcome = quadtrack::test::CliOutcome;
namespace fs = std::filesystem;
using quadtrack::test::kData;
using quadtrack::test::kExamples;
using quadtrack::test::madeDir;
using quadtrack::test::slurpFile;

namespace {

using quadtrack::test::writeFile;

// examples/config/robot.yaml with hip `from`'s name replaced by `to` (YAML text).
std::string robotWithName(const std::string& from, const std::string& to) {
  std::string text = slurpFile(kExamples + "/robot.yaml");
  const std::string key = "name: " + from + ",";
  const std::size_t at = text.find(key);
  REQUIRE(at != std::string::npos);
  text.replace(at, key.size(), "name: " + to + ",");
  return text;
}

// The cells of one CSV row as RFC 4180 reads them.
std::vector<std::string> csvCells(const std::string& row) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < row.size(); ++i) {
    const char c = row[i];
    if (quoted) {
      if (c == '"' && i + 1 < row.size() && row[i + 1] == '"') cells.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else cells.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

}  // namespace

TEST_CASE("a walk longer than --max-duration is refused before a step is walked") {
  const fs::path dir = madeDir("input_bounds_max_duration");
  // 1414 m to the goal: 70 711 crab steps, hours of walking.
  const std::string far = writeFile(dir / "far.yaml",
                                "start: [0, 0]\ngoal: [1000, 1000]\nobstacles: []\n"
                                "planner: {eta: 0.1, zeta: 1.0, q_star: 1.5, d_goal_star: 10.0, "
                                "alpha: 0.01, epsilon: 1.0e-3, max_iterations: 200000, "
                                "goal_tolerance: 0.01, max_step: 0.5}\nsteps: {r: 0.02}\n");
  checkBadInput(cli({"walk", "--scenario", far, "--no-figures", "--out", (dir / "W").string()}),
                "key '--max-duration': expected a walk of at most 7200 s of simulated time, found a "
                "plan of ");
  CHECK_FALSE(fs::exists(dir / "W"));
  const std::string short_walk = kExamples + "/short_walk.yaml";
  checkBadInput(cli({"walk", "--scenario", short_walk, "--no-figures", "--max-duration", "1",
                     "--out", (dir / "W").string()}),
                "expected a walk of at most 1 s of simulated time");
  checkBadInput(cli({"walk", "--scenario", short_walk, "--max-duration", "-1"}),
                "key '--max-duration': expected a finite number > 0, found -1");
  const Outcome ok = cli({"walk", "--scenario", short_walk, "--no-figures", "--max-duration", "100",
                          "--out", (dir / "W").string()});
  CHECK_MESSAGE(ok.code == 0, ok.err);
}

#ifdef QUADTRACK_WITH_TUNE
TEST_CASE("an integer flag that does not fit is refused, not clamped") {
  const fs::path dir = madeDir("input_bounds_seed");
  checkBadInput(cli({"scenarios", "generate", "--count", "1", "--seed", "18446744073709551616",
                     "--out", (dir / "w").string()}),
                "option '--seed': expected an integer in [0, 2^64 - 1], found '18446744073709551616'");
  CHECK_FALSE(fs::exists(dir / "w"));
  const Outcome largest = cli({"scenarios", "generate", "--count", "1", "--seed",
                               "18446744073709551615", "--out", (dir / "w").string()});
  CHECK_MESSAGE(largest.code == 0, largest.err);
}

#endif

#ifdef QUADTRACK_WITH_VERIFY
TEST_CASE("check-certificate reads a regular file of bounded size: a FIFO, /dev/zero and 200 MB are refused at once") {
  const fs::path dir = madeDir("input_bounds_certificate");
  const std::string leg = kData + "/verify/leg_patch.yaml";
  const fs::path fifo = dir / "fifo.cert";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  checkBadInput(cli({"verify", "check-certificate", "--leg", leg, "--certificate", fifo.string()}),
                "expected a certificate file, found a FIFO");
  checkBadInput(cli({"verify", "check-certificate", "--leg", leg, "--certificate", "/dev/zero"}),
                "expected a certificate file, found a character device");
  const fs::path huge = dir / "huge.cert";
  { std::ofstream(huge) << "quadtrack-certificate 1\n"; }
  fs::resize_file(huge, std::uintmax_t{200} << 20);  // sparse
  checkBadInput(cli({"verify", "check-certificate", "--leg", leg, "--certificate", huge.string()}),
                "expected a certificate file of at most 64.0 MiB, found 200.0 MiB");
  // A NUL in a line is written as an escape, not the end of the message.
  const fs::path cert = dir / "patch.cert";
  const Outcome certified = cli({"verify", "lyapunov", "--leg", leg, "--certify", "--sigma-min", "0.01",
                                 "--exclude-clamped", "--margin", "0.009", "--certificate", cert.string()});
  REQUIRE_MESSAGE(certified.code == 0, certified.err);
  std::string text = slurpFile(cert);
  const std::size_t third = text.find('\n', text.find('\n') + 1) + 1;
  text.insert(third, std::string("q\0x\n", 4));
  const Outcome o = cli({"verify", "check-certificate", "--leg", leg, "--certificate",
                         writeFile(dir / "nul.cert", text)});
  checkBadInput(o, "found 'q\\x00x'");
}

#endif

TEST_CASE("hip names are data: a comma or a quote stays one CSV cell, a byte that is not UTF-8 is bad input") {
  const fs::path dir = madeDir("input_bounds_names");
  const std::string robot =
      writeFile(dir / "robot.yaml", robotWithName("front_right", "'front,\"right\"'"));
  const fs::path W = dir / "W";
  const Outcome ok = cli({"walk", "--scenario", kExamples + "/short_walk.yaml", "--robot", robot,
                          "--no-figures", "--out", W.string()});
  REQUIRE_MESSAGE(ok.code == 0, ok.err);
  std::ifstream body(W / "body.csv");
  std::string header, row;
  std::getline(body, header);
  std::getline(body, row);
  CHECK(csvCells(header).size() == csvCells(row).size());
  std::ifstream feet(W / "feet.csv");
  std::getline(feet, header);
  const std::vector<std::string> names = csvCells(header);
  CHECK(std::find(names.begin(), names.end(), "front,\"right\"_error") != names.end());
  std::ifstream footholds(W / "footholds.csv");
  std::getline(footholds, header);
  std::getline(footholds, row);
  const std::size_t width = csvCells(header).size();
  for (; std::getline(footholds, row);) CHECK(csvCells(row).size() == width);

  // Not UTF-8: refused naming the key, and the earlier result left whole.
  const std::string before = slurpFile(W / "summary.json");
  const std::string bad = writeFile(dir / "bad.yaml", robotWithName("front_right", "fr\xFF"));
  checkBadInput(cli({"walk", "--scenario", kExamples + "/short_walk.yaml", "--robot", bad,
                     "--no-figures", "--out", W.string()}),
                "expected UTF-8 text, found byte 0xFF at offset 2");
  CHECK(slurpFile(W / "summary.json") == before);
}

TEST_CASE("a command-line path that is not UTF-8 is bad input naming its flag, before any work") {
  const fs::path dir = madeDir("input_bounds_utf8_paths");
  const std::string bad = "w\xFF.yaml";
  checkBadInput(cli({"plan", "--scenario", (dir / bad).string()}), "option '--scenario': expected a path or text in UTF-8, found byte 0xFF");
  // An output: nothing is made under the name, or beside it.
  const Outcome o = cli({"run", "--no-figures", "--out", (dir / "R\xC3").string()});
  checkBadInput(o, "option '--out': expected a path or text in UTF-8, found byte 0xC3");
  CHECK(fs::is_empty(dir));
  // A truncated or overlong sequence, and a surrogate, are not UTF-8 either.
  for (const std::string& text : {std::string("a\xE2\x82"), std::string("\xC0\xAF"), std::string("\xED\xA0\x80")})
    checkBadInput(cli({"track", "--leg", kData + "/leg_ok.yaml", "--out", (dir / text).string()}), "'--out'");
  CHECK(fs::is_empty(dir));
  // Valid UTF-8 beyond ASCII is a path like any other.
  CHECK(cli({"track", "--leg", kData + "/leg_ok.yaml", "--out", (dir / "r\xC3\xA9sultat").string()}).code == 0);
}

#ifdef QUADTRACK_WITH_NET
TEST_CASE("a video input that is a FIFO is refused at once, never opened (OpenCV would block)") {
  const fs::path dir = madeDir("input_bounds_video_fifo");
  const fs::path fifo = dir / "camera.mp4";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  checkBadInput(cli({"serve", "--video", fifo.string(), "--camera", kExamples + "/ceiling_camera.yaml",
                     "--dry-run", "--as-fast-as-possible"}),
                "--video");
  // A serve log whose frames.mkv is a FIFO: replay refuses it naming the file.
  const fs::path log = dir / "log";
  fs::create_directories(log);
  writeFile(log / "frames.csv", "t,frame\n");
  REQUIRE(::mkfifo((log / "frames.mkv").c_str(), 0644) == 0);
  checkBadInput(cli({"replay", log.string(), "--camera", kExamples + "/ceiling_camera.yaml",
                     "--commands", (dir / "commands.csv").string()}),
                "frames.mkv: ");
}
#endif
