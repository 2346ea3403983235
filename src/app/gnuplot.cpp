#include "quadtrack/app/gnuplot.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "quadtrack/io/files.hpp"

namespace quadtrack::app {

namespace fs = std::filesystem;

namespace {

// Runs `gnuplot script` with stdout and stderr to `log`; returns an error text or "".
std::string runGnuplot(const std::string& script_path, const std::string& log_path,
                       const std::string& shown_log_path) {
  std::string prog = "gnuplot", e = "-e", suffix = "sfx = '.partial'";
  std::string arg = script_path;
  char* argv[] = {prog.data(), e.data(), suffix.data(), arg.data(), nullptr};
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0)
    return "gnuplot could not be started (" + std::string(std::strerror(errno)) + ")";
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec. gnuplot dies with
    // quadtrack (PR_SET_PDEATHSIG): a killed job must leave no process drawing
    // into its staging folder, which the next job removes as a leftover.
    if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || ::getppid() != parent) ::_exit(126);
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0 || ::dup2(fd, STDOUT_FILENO) < 0 || ::dup2(fd, STDERR_FILENO) < 0) ::_exit(126);
    ::execvp("gnuplot", argv);
    ::_exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return "waiting for gnuplot failed";
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
    return "gnuplot not found on PATH; install it with: apt-get install gnuplot-nox";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 126)
    return "gnuplot could not be started (its log " + shown_log_path + " could not be opened)";
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream log(log_path);
    std::string first;
    std::getline(log, first);
    return "gnuplot failed (see " + shown_log_path + ")" + (first.empty() ? "" : ": " + first);
  }
  return "";
}

std::string partialPath(const std::string& dir, const std::string& name) {
  return io::joinPath(dir, name + ".partial");
}

}  // namespace

std::string gnuplotQuoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string gnuplotPreamble() {
  // ARG0 is the script's path; `dir` is the folder above the script's folder.
  return "# dir: the results folder (by default the parent of this script's folder);\n"
         "# sfx: appended to every figure's name (quadtrack draws to .partial, then renames).\n"
         "if (!exists(\"dir\")) {\n"
         "  i = strlen(ARG0); while (i > 0 && ARG0[i:i] ne '/') { i = i - 1 }\n"
         "  dir = (i > 1 ? ARG0[1:i-1] : (i == 1 ? '' : '.')) . '/..'\n"
         "}\n"
         "if (!exists(\"sfx\")) sfx = ''\n";
}

std::string gnuplotPath(const std::string& name) {
  return "(dir . " + gnuplotQuoted("/" + name) + ")";
}

std::string gnuplotOutput(const std::string& name) {
  return "(dir . " + gnuplotQuoted("/" + name) + " . sfx)";
}

FigureReport runGnuplotScript(const std::string& dir, const std::string& display_dir,
                              const std::string& script_name, const std::string& script,
                              const std::vector<std::string>& names) {
  const std::string plot_dir = io::joinPath(dir, "plot");
  io::ensureDirectory(plot_dir);
  const std::string script_path = io::joinPath(plot_dir, script_name);
  io::writeFileAtomic(script_path, gnuplotPreamble() + script);
  FigureReport report;
  for (const std::string& name : names) fs::remove(partialPath(dir, name));
  report.error = runGnuplot(script_path, script_path + ".log",
                            io::joinPath(io::joinPath(display_dir, "plot"), script_name + ".log"));
  if (report.error.empty()) {
    for (const std::string& name : names) {
      std::error_code ec;
      if (!fs::exists(partialPath(dir, name), ec) ||
          fs::file_size(partialPath(dir, name), ec) == 0) {
        report.error = "gnuplot did not write " + name;
        break;
      }
    }
  }
  if (!report.error.empty()) {
    for (const std::string& name : names) fs::remove(partialPath(dir, name));
    return report;
  }
  for (const std::string& name : names) {
    fs::rename(partialPath(dir, name), io::joinPath(dir, name));
    report.files.push_back(io::joinPath(display_dir, name));
  }
  report.drawn = true;
  return report;
}

}  // namespace quadtrack::app
