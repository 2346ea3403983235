#include "quadtrack/io/files.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "quadtrack/io/input_error.hpp"

namespace quadtrack::io {

namespace fs = std::filesystem;

namespace {

// What a stat mode is, for "expected ..., found <kind>".
std::string kindName(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string mebibytes(double bytes) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f MiB", bytes / (1 << 20));
  return buffer;
}

fs::path folderOf(const fs::path& target) {
  return target.has_parent_path() ? target.parent_path() : fs::path(".");
}

// "R/" and "R" name the same folder; the name is what renames act on.
fs::path withoutTrailingSlash(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

// Refuses an existing output that a rename would destroy without writing to it.
void checkOutputKind(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;  // new
  if (S_ISREG(st.st_mode)) return;
  if (S_ISDIR(st.st_mode)) throw InputError(path, "cannot write file: it is a folder");
  if (S_ISLNK(st.st_mode))
    throw InputError(path,
                     "cannot write file: it is a symbolic link (outputs are replaced by rename "
                     "and links are not followed; give the link's target)");
  throw InputError(path, "cannot write file: it is " + kindName(st.st_mode) +
                             " (outputs are regular files or new paths)");
}

mode_t currentUmask() {
  // umask can only be read by setting it: done once (thread-safe static).
  static const mode_t mask = [] {
    const mode_t m = ::umask(0);
    ::umask(m);
    return m;
  }();
  return mask;
}

struct FileId {
  dev_t dev;
  ino_t ino;
  bool operator==(const FileId& o) const { return dev == o.dev && ino == o.ino; }
};

std::optional<FileId> fileId(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return FileId{st.st_dev, st.st_ino};
}

bool isFolder(const fs::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// The folders that hold `path` (by identity), from its own folder to the root.
std::vector<FileId> enclosingFolders(const std::string& path) {
  std::vector<FileId> out;
  fs::path p = fs::absolute(withoutTrailingSlash(path)).lexically_normal();
  while (p.has_parent_path() && p.parent_path() != p) {
    p = p.parent_path();
    if (const auto id = fileId(p)) out.push_back(*id);
  }
  return out;
}

bool inside(const std::vector<FileId>& folders, const FileId& folder) {
  return std::find(folders.begin(), folders.end(), folder) != folders.end();
}

std::string named(const PathArg& a) { return a.flag + " (" + a.path + ")"; }

// A results folder's marker: the command on the first line, then every file
// of the result (relative paths, sorted), so that a file someone added later
// is found before the folder is replaced.
struct Marker {
  std::string command;
  std::vector<std::string> files;
};

// An empty marker when there is none. A marker that is not a regular file (a
// FIFO would block the read, a link to /dev/zero never end) or larger than an
// input file is no result of ours: refused, not read.
Marker readMarker(const fs::path& dir) {
  const fs::path path = dir / kResultMarker;
  Marker m;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return m;
  if (!S_ISREG(st.st_mode))
    throw InputError(dir.string(), std::string("cannot use as results folder: its ") + kResultMarker +
                                       " is " + kindName(st.st_mode) + ", not a quadtrack result's marker");
  std::istringstream in(readInputFile(path.string(), "a result marker"));
  std::getline(in, m.command);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) m.files.push_back(line);
  return m;
}

// The files below `dir` (relative, sorted); folders by their files.
std::vector<std::string> filesBelow(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_directory(ec) && !it->is_symlink(ec)) {
      if (fs::is_empty(it->path(), ec)) out.push_back(it->path().lexically_relative(dir).string() + "/");
      continue;
    }
    out.push_back(it->path().lexically_relative(dir).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void fsyncPath(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Every file of a staging folder reaches the disk before the folder is swapped
// in (gnuplot's PNGs and tables were written without fsync).
void fsyncTree(const fs::path& dir) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_regular_file(ec)) fsyncPath(it->path(), O_RDONLY);
    else if (it->is_directory(ec)) fsyncPath(it->path(), O_RDONLY | O_DIRECTORY);
  }
  fsyncPath(dir, O_RDONLY | O_DIRECTORY);
}

constexpr const char* kStagingTag = ".quadtrack-";

constexpr const char* kTempTag = ".tmp-";

// Staging folders are ".<name>.quadtrack-<pid>-XXXXXX" beside the result, and
// temporary files ".<name>.tmp-<pid>-XXXXXX" beside the file; those of a
// process that no longer runs are leftovers of a killed job.
void removeLeftovers(const fs::path& parent, const std::string& prefix) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
    const std::string entry = e.path().filename().string();
    if (entry.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(entry.c_str() + prefix.size(), nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      fs::remove_all(e.path(), rm);
    }
  }
}

}  // namespace

std::string readInputFile(const std::string& path, const std::string& what,
                          std::size_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(path, std::string("cannot read file: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw InputError(path, "expected " + what + ", found " + kindName(st.st_mode));
  // O_NONBLOCK: a FIFO swapped in after the stat must not block the open.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(path, std::string("cannot read file: ") + std::strerror(errno));
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(path, "expected " + what + ", found " + kindName(st.st_mode));
  }
  const auto too_large = [&](double bytes) {
    return InputError(path, "expected " + what + " of at most " +
                                mebibytes(static_cast<double>(max_bytes)) + ", found " +
                                mebibytes(bytes));
  };
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw too_large(static_cast<double>(st.st_size));
  }
  std::string content;
  content.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      ::close(fd);
      throw InputError(path, "cannot read file: " + reason);
    }
    if (n == 0) break;
    content.append(buffer, static_cast<std::size_t>(n));
    if (content.size() > max_bytes) {  // a file that grows while read
      ::close(fd);
      throw too_large(static_cast<double>(content.size()));
    }
  }
  ::close(fd);
  return content;
}

void ensureDirectory(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(dir, "cannot use as output folder: it exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create output folder: " + ec.message());
}

std::string joinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return (fs::path(dir) / name).string();
}

void requireOutputFile(const std::string& path) {
  checkOutputKind(path);
  const fs::path folder = folderOf(fs::path(path));
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw InputError(path, "cannot write file: " + folder.string() +
                               (fs::exists(folder, ec) ? " is not a folder" : " does not exist"));
  }
  if (::access(folder.c_str(), W_OK) != 0)
    throw InputError(path, "cannot write file: " + std::string(std::strerror(errno)));
}

void requireWritableFile(const std::string& path) { requireOutputFile(path); }

void requireApart(const std::vector<PathArg>& inputs, const std::vector<PathArg>& outputs) {
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const PathArg& out = outputs[k];
    if (out.path.empty()) continue;
    const std::optional<FileId> out_id = fileId(out.path);
    const std::vector<FileId> out_folders = enclosingFolders(out.path);
    const auto check = [&](const PathArg& other, const char* role) {
      if (other.path.empty()) return;
      const std::optional<FileId> other_id = fileId(other.path);
      if (out_id && other_id && *out_id == *other_id)
        throw InputError(out.path, out.flag + " is the same file as the " + role + " " +
                                       named(other) + ": choose another " + out.flag);
      if ((!out_id || !other_id) &&
          fs::absolute(withoutTrailingSlash(out.path)).lexically_normal() ==
              fs::absolute(withoutTrailingSlash(other.path)).lexically_normal())
        throw InputError(out.path, out.flag + " is the same path as the " + role + " " +
                                       named(other) + ": choose another " + out.flag);
      if (other_id && isFolder(other.path) && inside(out_folders, *other_id))
        throw InputError(out.path, out.flag + " is inside the " + role + " folder " +
                                       named(other) + ": choose a path outside it");
      if (out_id && isFolder(out.path) && inside(enclosingFolders(other.path), *out_id))
        throw InputError(other.path, std::string("the ") + role + " " + other.flag +
                                         " is inside the output folder " + named(out) +
                                         ", which is replaced whole: choose another " + out.flag);
    };
    for (const PathArg& in : inputs) check(in, "input");
    for (std::size_t j = 0; j < k; ++j) check(outputs[j], "output");
  }
}

void requireOutputFolder(const std::string& path, const std::string& command) {
  const fs::path p = withoutTrailingSlash(path);
  const std::string name = p.filename().string();
  if (name.empty() || name == "." || name == ".." || p == p.root_path())
    throw InputError(path, "cannot use as results folder: name a folder below the current one "
                           "(a results folder is replaced whole)");
  struct stat st {};
  if (::lstat(p.c_str(), &st) != 0) {
    if (errno != ENOENT)
      throw InputError(path, std::string("cannot use as results folder: ") + std::strerror(errno));
    return;  // new; its parents are created
  }
  if (S_ISLNK(st.st_mode))
    throw InputError(path, "cannot use as results folder: it is a symbolic link (a results "
                           "folder is replaced whole and links are not followed; give the "
                           "link's target)");
  if (!S_ISDIR(st.st_mode))
    throw InputError(path, "cannot use as output folder: it exists and is not a folder (it is " +
                               kindName(st.st_mode) + ")");
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (!ec) {
    const std::optional<FileId> here = fileId(p);
    if (here && (fileId(cwd) == here || inside(enclosingFolders(cwd.string()), *here)))
      throw InputError(path, "cannot use as results folder: it holds the current folder "
                             "(a results folder is replaced whole)");
  }
  const Marker marker = readMarker(p);
  if (!marker.command.empty()) {
    if (marker.command != command)
      throw InputError(path, "holds the result of '" + marker.command + "' (see its " +
                                 kResultMarker + "); '" + command +
                                 "' does not replace it: remove the folder or choose another one");
    for (const std::string& f : filesBelow(p)) {
      if (f != kResultMarker && !std::binary_search(marker.files.begin(), marker.files.end(), f))
        throw InputError(path, "holds " + f + ", which '" + command +
                                   "' did not write (a results folder is replaced whole): move "
                                   "it out or choose another folder");
    }
    return;
  }
  if (!fs::is_empty(p, ec) || ec)
    throw InputError(path, std::string("cannot use as results folder: it is not empty and holds "
                                       "no quadtrack result (no ") +
                               kResultMarker +
                               "); a results folder is replaced whole, so give a new or empty "
                               "folder");
}

std::string outputLockPath(const std::string& output) {
  const fs::path p = withoutTrailingSlash(output);
  return (folderOf(p) / ("." + p.filename().string() + kStagingTag + "lock")).string();
}

OutputLock::OutputLock(const std::string& output, const std::string& command)
    : path_(outputLockPath(output)) {
  const auto fail = [&](const std::string& why) {
    return InputError(output, "cannot lock the output (" + path_ + "): " + why);
  };
  // A holder removes the lock file when it ends: a lock taken on a file that
  // is no longer the one at path_ is no lock, so take it again.
  for (int attempt = 0; attempt < 64; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK,
                          0666 & ~currentUmask());
    if (fd < 0) throw fail(std::strerror(errno));
    struct stat held {};
    if (::fstat(fd, &held) != 0 || !S_ISREG(held.st_mode)) {
      ::close(fd);
      throw fail("it is " + kindName(held.st_mode) + ", not a lock file");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int why = errno;
      std::string holder;
      if (why == EWOULDBLOCK) {
        char buffer[256];
        const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
        if (n > 0) holder.assign(buffer, static_cast<std::size_t>(n));
      }
      ::close(fd);
      if (why != EWOULDBLOCK) throw fail(std::strerror(why));
      while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\r')) holder.pop_back();
      const std::size_t space = holder.find(' ');
      std::string who = "another quadtrack job";
      if (!holder.empty() && space != std::string::npos)
        who += " (pid " + holder.substr(0, space) + ", " + holder.substr(space + 1) + ")";
      else if (!holder.empty())
        who += " (pid " + holder + ")";
      throw InputError(output, "in use by " + who +
                                   ": wait for it to end or choose another output");
    }
    struct stat now {};
    if (::stat(path_.c_str(), &now) != 0 || now.st_dev != held.st_dev ||
        now.st_ino != held.st_ino) {
      ::close(fd);
      continue;
    }
    const std::string line = std::to_string(::getpid()) + " " + command + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, line.data(), line.size(), 0) < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw fail(why);
    }
    fd_ = fd;
    return;
  }
  throw fail("it kept being replaced");
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  // Removed while still held, so that nobody takes the lock on a file that is
  // about to go.
  struct stat held {}, now {};
  if (::fstat(fd_, &held) == 0 && ::stat(path_.c_str(), &now) == 0 &&
      held.st_dev == now.st_dev && held.st_ino == now.st_ino)
    ::unlink(path_.c_str());
  ::close(fd_);
}

ResultFolder::ResultFolder(std::string path, std::string command)
    : ResultFolder(PathArg{"--out", std::move(path)}, std::move(command), {}) {}

ResultFolder::ResultFolder(const PathArg& out, std::string command,
                           const std::vector<PathArg>& inputs)
    : path_(out.path), command_(std::move(command)) {
  requireApart(inputs, {out});  // first: the clearer message when the folder is an input
  requireOutputFolder(path_, command_);
  const fs::path target = fs::absolute(withoutTrailingSlash(path_)).lexically_normal();
  const fs::path parent = target.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError(path_, "cannot create results folder: " + ec.message());
  lock_ = std::make_unique<OutputLock>(path_, command_);
  requireOutputFolder(path_, command_);  // as it is now that no other job writes it
  const std::string name = target.filename().string();
  removeLeftovers(parent, "." + name + kStagingTag);
  std::string tmpl =
      (parent / ("." + name + kStagingTag + std::to_string(::getpid()) + "-XXXXXX")).string();
  if (::mkdtemp(tmpl.data()) == nullptr)
    throw InputError(path_, std::string("cannot create results folder: ") + std::strerror(errno));
  staging_ = tmpl;
  ::chmod(staging_.c_str(), 0777 & ~currentUmask());
}

ResultFolder::~ResultFolder() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::string ResultFolder::file(const std::string& name) const { return joinPath(staging_, name); }

std::string ResultFolder::finalFile(const std::string& name) const { return joinPath(path_, name); }

std::string ResultFolder::finalName(const std::string& staged_path) const {
  const fs::path rel = fs::path(staged_path).lexically_relative(staging_);
  if (rel.empty() || *rel.begin() == "..") return staged_path;
  return joinPath(path_, rel.string());
}

void ResultFolder::commit() {
  requireOutputFolder(path_, command_);  // still ours: nobody put another result there meanwhile
  const fs::path target = fs::absolute(withoutTrailingSlash(path_)).lexically_normal();
  std::string marker = command_ + "\n";
  for (const std::string& f : filesBelow(staging_)) marker += f + "\n";
  writeFileAtomic(file(kResultMarker), marker);
  fsyncTree(staging_);
  const auto fail = [this](const char* what) {
    throw InputError(path_, std::string("cannot ") + what + ": " + std::strerror(errno));
  };
  bool swapped = false;  // staging_ now holds the old result
  if (::rename(staging_.c_str(), target.c_str()) != 0) {
    if (errno != EEXIST && errno != ENOTEMPTY && errno != EISDIR) fail("put the results in place");
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      swapped = true;
    } else if (errno == EINVAL || errno == ENOSYS) {
      // No RENAME_EXCHANGE on this file system: the old result is moved aside
      // first, so for an instant the folder does not exist (never half-written).
      const std::string aside = staging_ + "-old";
      if (::rename(target.c_str(), aside.c_str()) != 0) fail("move the earlier results aside");
      if (::rename(staging_.c_str(), target.c_str()) != 0) {
        const int saved = errno;
        ::rename(aside.c_str(), target.c_str());
        errno = saved;
        fail("put the results in place");
      }
      staging_ = aside;
      swapped = true;
    } else {
      fail("swap the results into place");
    }
  }
  committed_ = true;
  fsyncPath(target.parent_path(), O_RDONLY | O_DIRECTORY);
  if (swapped) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  checkOutputKind(path);
  const fs::path target(path);
  const fs::path folder = folderOf(target);
  const std::string prefix = "." + target.filename().string() + kTempTag;
  // A staging folder is new: nothing of a killed job can be in it.
  if (folder.filename().string().find(kStagingTag) == std::string::npos)
    removeLeftovers(folder, prefix);
  std::string tmpl = (folder / (prefix + std::to_string(::getpid()) + "-XXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw InputError(path, std::string("cannot write file: ") + std::strerror(errno));
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      ::close(fd);
      ::unlink(tmpl.c_str());
      throw InputError(path, "cannot write file: " + reason);
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  const int sync_rc = ::fsync(fd);
  const int sync_errno = errno;
  const int close_rc = ::close(fd);  // always closed, whatever fsync said
  if (sync_rc != 0 || close_rc != 0) {
    const std::string reason = std::strerror(sync_rc != 0 ? sync_errno : errno);
    ::unlink(tmpl.c_str());
    throw InputError(path, "cannot write file: " + reason);
  }
  // mkstemp makes 0600; give the file the mode an ordinary open() would have
  // (0666 less the umask), or keep the mode of the file it replaces.
  struct stat existing {};
  if (::stat(path.c_str(), &existing) == 0) {
    ::chmod(tmpl.c_str(), existing.st_mode & 07777);
  } else {
    ::chmod(tmpl.c_str(), 0666 & ~currentUmask());
  }
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw InputError(path, "cannot write file: " + reason);
  }
}

OutputFile::OutputFile(const PathArg& out, const std::string& command,
                       const std::vector<PathArg>& inputs)
    : path_(out.path) {
  requireApart(inputs, {out});
  requireOutputFile(path_);
  lock_ = std::make_unique<OutputLock>(path_, command);
  requireOutputFile(path_);  // as it is now that no other job writes it
  const fs::path target(path_);
  const fs::path folder = folderOf(target);
  const std::string prefix = "." + target.filename().string() + kTempTag;
  removeLeftovers(folder, prefix);
  const std::string ext = target.extension().string();
  std::string tmpl = (folder / (prefix + std::to_string(::getpid()) + "-XXXXXX" + ext)).string();
  fd_ = ::mkstemps(tmpl.data(), static_cast<int>(ext.size()));
  if (fd_ < 0) throw InputError(path_, std::string("cannot write file: ") + std::strerror(errno));
  ::fcntl(fd_, F_SETFD, FD_CLOEXEC);
  staging_ = tmpl;
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !staging_.empty()) ::unlink(staging_.c_str());
}

void OutputFile::write(std::string_view bytes) {
  if (fd_ < 0) throw InputError(path_, "cannot write file: already committed");
  const char* data = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path_, std::string("cannot write file: ") + std::strerror(errno));
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
}

void OutputFile::commit() {
  if (committed_) return;
  const auto fail = [this](int error) {
    throw InputError(path_, std::string("cannot write file: ") + std::strerror(error));
  };
  if (fd_ >= 0) {
    const int close_rc = ::close(fd_);
    fd_ = -1;
    if (close_rc != 0) fail(errno);
  }
  // Reopened: a library may have written the temporary by its name.
  struct stat st {};
  if (::lstat(staging_.c_str(), &st) != 0) fail(errno);
  if (!S_ISREG(st.st_mode))
    throw InputError(path_, "cannot write file: its temporary " + staging_ + " became " +
                                kindName(st.st_mode));
  const int fd = ::open(staging_.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) fail(errno);
  const int sync_rc = ::fsync(fd);
  const int sync_errno = errno;
  ::close(fd);
  if (sync_rc != 0) fail(sync_errno);
  checkOutputKind(path_);
  struct stat existing {};
  if (::stat(path_.c_str(), &existing) == 0)
    ::chmod(staging_.c_str(), existing.st_mode & 07777);
  else
    ::chmod(staging_.c_str(), 0666 & ~currentUmask());
  if (std::rename(staging_.c_str(), path_.c_str()) != 0) fail(errno);
  committed_ = true;
  fsyncPath(folderOf(fs::path(path_)), O_RDONLY | O_DIRECTORY);
}

std::string exactNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

namespace {

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

std::vector<std::string> splitComma(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ",") + n;
  return out;
}

}  // namespace

NumericCsv readNumericCsv(const std::string& path, const std::vector<std::string>& columns) {
  std::istringstream in(readInputFile(path, "a CSV file"));
  NumericCsv table;
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> cells = splitComma(line);
    if (!have_header) {
      if (cells != columns) {
        throw InputError(path, "header", "the header row '" + joined(columns) + "'",
                         "'" + trim(line) + "'", line_no);
      }
      table.columns = cells;
      have_header = true;
      continue;
    }
    if (cells.size() != columns.size()) {
      throw InputError(path, "row", std::to_string(columns.size()) + " comma-separated numbers",
                       std::to_string(cells.size()) + " cells", line_no);
    }
    std::vector<double> row(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const char* text = cells[c].c_str();
      char* end = nullptr;
      errno = 0;
      const double value = std::strtod(text, &end);
      if (cells[c].empty() || end == text || *end != '\0' || !std::isfinite(value) ||
          errno == ERANGE) {
        throw InputError(path, columns[c], "a finite number",
                         "'" + cells[c] + "'", line_no);
      }
      row[c] = value;
    }
    table.rows.push_back(std::move(row));
    table.lines.push_back(line_no);
  }
  if (!have_header) throw InputError(path, "expected a CSV header '" + joined(columns) + "', found an empty file");
  if (table.rows.empty()) throw InputError(path, "expected data rows after the header, found none");
  return table;
}

}  // namespace quadtrack::io
