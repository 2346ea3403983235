// The output layer (docs/commands/outputs.md): an output is held by one job
// (OutputLock), a single output file is staged beside its target and renamed
// over it (OutputFile), a results folder refuses its inputs and a second job.

#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "support/scratch.hpp"

using namespace quadtrack;
namespace fs = std::filesystem;
using quadtrack::test::madeDir;
using quadtrack::test::slurpFile;

namespace {

int entries(const fs::path& dir) { return static_cast<int>(quadtrack::test::entryNames(dir).size()); }

// Another process holding the lock file of `output` the way a job does
// ("<pid> <command>"), until `release` is written to.
struct ForeignHolder {
  pid_t pid = -1;
  int release[2] = {-1, -1};
  ForeignHolder(const std::string& output, const std::string& command) {
    int ready[2];
    REQUIRE(::pipe(ready) == 0);
    REQUIRE(::pipe(release) == 0);
    pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      const std::string lock = io::outputLockPath(output);
      const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
      if (fd < 0 || ::flock(fd, LOCK_EX) != 0) ::_exit(1);
      const std::string line = std::to_string(::getpid()) + " " + command + "\n";
      if (::write(fd, line.data(), line.size()) < 0) ::_exit(1);
      char c = 'r';
      if (::write(ready[1], &c, 1) != 1) ::_exit(1);
      if (::read(release[0], &c, 1) < 0) ::_exit(1);
      ::_exit(0);  // the kernel drops the lock; the file stays, as after a kill
    }
    ::close(ready[1]);
    char c = 0;
    REQUIRE(::read(ready[0], &c, 1) == 1);
    ::close(ready[0]);
  }
  void end() {
    if (pid < 0) return;
    char c = 'x';
    CHECK(::write(release[1], &c, 1) == 1);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(release[0]);
    ::close(release[1]);
    pid = -1;
  }
  ~ForeignHolder() { end(); }
};

}  // namespace

TEST_CASE("a results folder held by another job is refused naming its pid and command, and taken over once that job is gone") {
  const fs::path dir = madeDir("outputs_test_folder_lock");
  const std::string R = (dir / "R").string();
  {
    ForeignHolder holder(R, "quadtrack walk");
    const std::string held = "R: in use by another quadtrack job (pid " +
                             std::to_string(holder.pid) + ", quadtrack walk): wait for it to end";
    CHECK_THROWS_WITH_AS(io::ResultFolder(R, "quadtrack walk"), doctest::Contains(held.c_str()),
                         io::InputError);
    CHECK_FALSE(fs::exists(dir / "R"));
    holder.end();  // its lock file stays behind, as a killed job's does
  }
  CHECK(fs::exists(io::outputLockPath(R)));
  {
    io::ResultFolder folder(R, "quadtrack walk");
    io::writeFileAtomic(folder.file("a.csv"), "a\n");
    // While it is held, a second job of the same command is refused.
    const std::string mine =
        "in use by another quadtrack job (pid " + std::to_string(::getpid()) + ", quadtrack walk)";
    CHECK_THROWS_WITH_AS(io::ResultFolder(R, "quadtrack walk"), doctest::Contains(mine.c_str()),
                         io::InputError);
    folder.commit();
  }
  CHECK(slurpFile(dir / "R" / "a.csv") == "a\n");
  CHECK(entries(dir) == 1);  // the lock file went with the job
}

TEST_CASE("a results folder refuses an input inside it and an output inside an input folder") {
  const fs::path dir = madeDir("outputs_test_folder_apart");
  fs::create_directories(dir / "W");
  std::ofstream(dir / "W" / "world.yaml") << "start: [0, 0]\n";
  CHECK_THROWS_WITH_AS(
      io::ResultFolder({"--out", (dir / "W").string()}, "quadtrack bench planners",
                       {{"--scenarios", (dir / "W").string()}}),
      doctest::Contains("--out is the same file as the input --scenarios"), io::InputError);
  CHECK_THROWS_WITH_AS(io::ResultFolder({"--out", (dir / "W" / "R").string()}, "quadtrack walk",
                                        {{"--scenarios", (dir / "W").string()}}),
                       doctest::Contains("inside the input folder --scenarios"), io::InputError);
  CHECK(entries(dir / "W") == 1);
  CHECK(entries(dir) == 1);  // no lock file and no staging folder were made
}

TEST_CASE("an output file is written beside its target with the target's extension and renamed over it") {
  const fs::path dir = madeDir("outputs_test_file");
  const fs::path target = dir / "model.xml";
  std::ofstream(target) << "old\n";
  ::chmod(target.c_str(), 0640);
  {
    io::OutputFile out({"--out", target.string()}, "quadtrack export mjcf");
    CHECK(fs::path(out.stagingPath()).parent_path() == dir);
    CHECK(fs::path(out.stagingPath()).extension() == ".xml");
    out.write("<mujoco");
    out.write("/>\n");
    CHECK(slurpFile(target) == "old\n");  // untouched until the commit
    out.commit();
  }
  CHECK(slurpFile(target) == "<mujoco/>\n");
  CHECK((fs::status(target).permissions() & fs::perms::all) ==
        (fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read));
  CHECK(entries(dir) == 1);
  {
    io::OutputFile abandoned({"--out", target.string()}, "quadtrack export mjcf");
    abandoned.write("torn");
  }  // an error on the way
  CHECK(slurpFile(target) == "<mujoco/>\n");
  CHECK(entries(dir) == 1);
  {
    // Written by a library through the temporary's name.
    io::OutputFile byName({"--out", target.string()}, "quadtrack export mjcf");
    std::ofstream(byName.stagingPath()) << "by name\n";
    byName.commit();
  }
  CHECK(slurpFile(target) == "by name\n");
}

TEST_CASE("an output file refuses links, dangling links, FIFOs, devices, folders, its inputs and a second job") {
  const fs::path dir = madeDir("outputs_test_file_refusals");
  const fs::path in = dir / "robot.yaml";
  std::ofstream(in) << "body: {}\n";
  std::ofstream(dir / "other.yaml") << "mine\n";
  fs::create_symlink(dir / "other.yaml", dir / "link.yaml");
  fs::create_symlink(in, dir / "link_to_input.yaml");
  fs::create_symlink(dir / "gone.yaml", dir / "dangling.yaml");
  REQUIRE(::mkfifo((dir / "fifo").c_str(), 0644) == 0);
  fs::create_directories(dir / "folder");
  const auto refuses = [&](const std::string& path, const std::string& why) {
    CHECK_THROWS_WITH_AS(io::OutputFile({"--out", path}, "quadtrack export mjcf",
                                        {{"--robot", in.string()}}),
                         doctest::Contains(why.c_str()), io::InputError);
  };
  refuses((dir / "link.yaml").string(), "symbolic link");
  refuses((dir / "link_to_input.yaml").string(), "--out is the same file as the input --robot");
  refuses((dir / "dangling.yaml").string(), "symbolic link");
  refuses((dir / "fifo").string(), "a FIFO");
  refuses("/dev/null", "a character device");
  refuses((dir / "folder").string(), "it is a folder");
  refuses(in.string(), "--out is the same file as the input --robot");
  refuses((dir / "." / "robot.yaml").string(), "--out is the same file as the input --robot");
  fs::create_hard_link(in, dir / "hard.yaml");
  refuses((dir / "hard.yaml").string(), "--out is the same file as the input --robot");
  {
    const std::string target = (dir / "model.xml").string();
    ForeignHolder holder(target, "quadtrack export mjcf");
    refuses(target, "in use by another quadtrack job (pid " + std::to_string(holder.pid));
  }
  CHECK(slurpFile(in) == "body: {}\n");
  CHECK(slurpFile(dir / "other.yaml") == "mine\n");
  CHECK(fs::is_symlink(dir / "dangling.yaml"));
  CHECK(fs::is_fifo(dir / "fifo"));
}

TEST_CASE("a lock file replaced by a link or a FIFO is refused, not followed") {
  const fs::path dir = madeDir("outputs_test_lock_kinds");
  const std::string target = (dir / "out.csv").string();
  fs::create_symlink(dir / "elsewhere", io::outputLockPath(target));
  CHECK_THROWS_WITH_AS(io::OutputLock(target, "quadtrack test"),
                       doctest::Contains("cannot lock the output"), io::InputError);
  CHECK_FALSE(fs::exists(dir / "elsewhere"));
  fs::remove(io::outputLockPath(target));
  REQUIRE(::mkfifo(io::outputLockPath(target).c_str(), 0644) == 0);
  CHECK_THROWS_WITH_AS(io::OutputLock(target, "quadtrack test"),
                       doctest::Contains("a FIFO, not a lock file"), io::InputError);
}

TEST_CASE("a staged path is named by its final path in messages") {
  const fs::path dir = madeDir("outputs_test_final_name");
  io::ResultFolder folder((dir / "R").string(), "quadtrack test");
  CHECK(folder.finalName(folder.file("plot/a.dat")) == (dir / "R" / "plot/a.dat").string());
  CHECK(folder.finalName("/elsewhere/b.csv") == "/elsewhere/b.csv");
}

TEST_CASE("a result marker that is a FIFO, a link or a device is refused, not read") {
  const fs::path dir = madeDir("outputs_test_marker_kinds");
  const fs::path fifo_folder = dir / "F", link_folder = dir / "L";
  fs::create_directories(fifo_folder);
  fs::create_directories(link_folder);
  // A FIFO would block the read; /dev/zero would never end.
  REQUIRE(::mkfifo((fifo_folder / io::kResultMarker).c_str(), 0644) == 0);
  fs::create_symlink("/dev/zero", link_folder / io::kResultMarker);
  CHECK_THROWS_WITH_AS(io::ResultFolder(fifo_folder.string(), "quadtrack test"),
                       doctest::Contains("its .quadtrack-result is a FIFO"), io::InputError);
  CHECK_THROWS_WITH_AS(io::ResultFolder(link_folder.string(), "quadtrack test"),
                       doctest::Contains("its .quadtrack-result is a symbolic link"), io::InputError);
  CHECK(entries(dir) == 2);  // no lock or staging folder left
  CHECK(fs::is_fifo(fifo_folder / io::kResultMarker));
}
