// How results are written (docs/commands/outputs.md): outputs never destroy data. Output paths
// that are links, devices, FIFOs or folders are refused; an output that is an
// input is refused before any work; a tune checkpoint is held by one job;
// input files are regular and bounded.

#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "support/cli_runner.hpp"
#include "support/process.hpp"
#include "support/test_data.hpp"

using quadtrack::test::cli;
using quadtrack::test::checkBadInput;
using quadtrack::test::contains;
using Outcome = quadtrack::test::CliOutcome;
namespace fs = std::filesystem;
using quadtrack::test::kData;
using quadtrack::test::kLeg;
using quadtrack::test::kScenario;
using quadtrack::test::madeDir;
using quadtrack::test::slurpFile;

TEST_CASE("an output path that is a FIFO, a folder, a device or a symbolic link is refused and left as it was") {
  const fs::path dir = madeDir("outputs_kinds");
  const fs::path fifo = dir / "fifo", folder = dir / "folder", target = dir / "target.csv",
                 link = dir / "link.csv";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  fs::create_directories(folder);
  std::ofstream(target) << "keep\n";
  fs::create_symlink(target, link);
  const auto simulate = [](const fs::path& out) {
    return cli({"simulate", "measurements", "--leg", kLeg, "--count", "5", "--out", out.string()});
  };
  checkBadInput(simulate(fifo), "is a FIFO");
  checkBadInput(simulate(folder), "it is a folder");
  checkBadInput(simulate("/dev/null"), "is a character device");
  checkBadInput(simulate(link), "symbolic link");
  CHECK(fs::is_fifo(fifo));
  CHECK(fs::is_symlink(link));
  CHECK(slurpFile(target) == "keep\n");
  // Results folders too: a link to a folder is not replaced by the folder.
  fs::create_directory_symlink(folder, dir / "folder_link");
  checkBadInput(cli({"plan", "--scenario", kScenario, "--out", (dir / "folder_link").string()}),
                "symbolic link");
  checkBadInput(cli({"plan", "--scenario", kScenario, "--out", fifo.string()}), "not a folder");
  CHECK(fs::is_symlink(dir / "folder_link"));
}

TEST_CASE("an output that is also an input is refused before any work, by device and inode") {
  const fs::path dir = madeDir("outputs_same");
  const fs::path m = dir / "m.csv", alias = dir / "alias.csv";
  REQUIRE(cli({"simulate", "measurements", "--leg", kLeg, "--count", "40", "--out", m.string()})
              .code == 0);
  fs::create_hard_link(m, alias);  // another name, the same file
  const std::string before = slurpFile(m);
  checkBadInput(cli({"calibrate", "leg", "--measurements", m.string(), "--init", kLeg, "--out",
                     alias.string()}),
                "the same file as the input --measurements");
  CHECK(slurpFile(m) == before);

  // tune planner: --out equal to --checkpoint, a checkpoint inside --scenarios.
  REQUIRE(cli({"scenarios", "generate", "--count", "3", "--out", (dir / "worlds").string()}).code ==
          0);
  const std::vector<std::string> tune = {"tune", "planner", "--scenarios", (dir / "worlds").string(),
                                         "--min-clearance", "0.1", "--max-evals", "3"};
  std::vector<std::string> args = tune;
  args.insert(args.end(), {"--out", (dir / "x.yaml").string(), "--checkpoint",
                           (dir / "x.yaml").string()});
  checkBadInput(cli(args), "--checkpoint is the same path as the output --out");
  args = tune;
  args.insert(args.end(), {"--checkpoint", (dir / "worlds" / "job.ck").string()});
  checkBadInput(cli(args), "inside the input folder --scenarios");
  CHECK_FALSE(fs::exists(dir / "worlds" / "job.ck"));
  CHECK_FALSE(fs::exists(dir / "x.yaml"));

  // run: an input inside the results folder that the run would replace.
  REQUIRE(cli({"plan", "--scenario", kScenario, "--out", (dir / "R").string()}).code == 0);
  fs::copy_file(kScenario, dir / "mine.yaml");
  fs::create_directories(dir / "R2");
  fs::copy_file(kScenario, dir / "R2" / "s.yaml");
  checkBadInput(cli({"run", "--no-figures", "--scenario", (dir / "R2" / "s.yaml").string(), "--out",
                     (dir / "R2").string()}),
                "inside the output folder --out");
  CHECK(fs::exists(dir / "R2" / "s.yaml"));
}

TEST_CASE("a second tune job on a checkpoint in use is refused, naming the holder's pid") {
  const fs::path dir = madeDir("outputs_lock");
  REQUIRE(cli({"scenarios", "generate", "--count", "6", "--out", (dir / "worlds").string()}).code ==
          0);
  const fs::path ck = dir / "job.ck";
  const std::vector<std::string> job = {"tune",     "planner",     (std::string) "--scenarios",
                                        (dir / "worlds").string(), "--min-clearance",
                                        "0.1",      "--max-evals", "100000",
                                        "--checkpoint", ck.string()};
  const pid_t holder = quadtrack::test::spawnQuadtrack(job, "/dev/null", "/dev/null");
  REQUIRE(holder > 0);
  // The holder locks the file before it writes the header.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while ((!fs::exists(ck) || fs::file_size(ck) == 0) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const Outcome second = cli(job);
  ::kill(holder, SIGKILL);
  int status = 0;
  ::waitpid(holder, &status, 0);
  checkBadInput(second, "in use by another tune job (pid " + std::to_string(holder) + ")");
  // Once the holder is gone, so is its lock.
  const int fd = ::open(ck.c_str(), O_RDWR);
  REQUIRE(fd >= 0);
  CHECK(::flock(fd, LOCK_EX | LOCK_NB) == 0);
  ::close(fd);
}

TEST_CASE("input files are regular files of bounded size: /dev/zero, a FIFO and a huge file are refused at once") {
  const fs::path dir = madeDir("outputs_inputs");
  checkBadInput(cli({"plan", "--scenario", "/dev/zero"}), "expected a YAML file, found a character device");
  const fs::path fifo = dir / "fifo.yaml";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);  // no writer: a read would block forever
  checkBadInput(cli({"plan", "--scenario", fifo.string()}), "found a FIFO");
  checkBadInput(cli({"calibrate", "leg", "--measurements", fifo.string(), "--init", kLeg}),
                "found a FIFO");
  const fs::path huge = dir / "huge.yaml";
  { std::ofstream(huge) << "start: [0, 0]\n"; }
  fs::resize_file(huge, (std::uintmax_t{65} << 20));  // sparse: no disk used
  checkBadInput(cli({"plan", "--scenario", huge.string()}), "of at most 4.0 MiB, found 65.0 MiB");
  const fs::path huge_csv = dir / "huge.csv";
  { std::ofstream(huge_csv) << "q1,q2,q3,x,y,z\n"; }
  fs::resize_file(huge_csv, (std::uintmax_t{65} << 20));
  checkBadInput(cli({"calibrate", "leg", "--measurements", huge_csv.string(), "--init", kLeg}),
                "of at most 64.0 MiB, found 65.0 MiB");
}
