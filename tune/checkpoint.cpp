#include "quadtrack/tune/checkpoint.hpp"

#include <filesystem>

#include "quadtrack/mpi/mpi.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::tune {

namespace {

constexpr const char* kMagic = "quadtrack tune checkpoint 1";

std::string hexFloat(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%a", v);
  return buffer;
}

std::string header(const std::string& job) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "job %016" PRIx64, EvaluationJournal::fingerprint(job));
  return std::string(kMagic) + "\n" + buffer + "\n";
}

bool parseNumbers(std::istringstream& in, std::vector<double>* out) {
  std::string token;
  while (in >> token) {
    if (token == "=") return true;
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') return false;
    out->push_back(v);
  }
  return true;
}

// A found record quoted in a one-line message.
std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) out += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  return out;
}

}  // namespace

std::uint64_t EvaluationJournal::fingerprint(const std::string& job) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : job) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

namespace {

// The pid of the process holding the journal's lock, or 0 when unknown.
long lockHolder(int fd) {
  struct flock query {};
  query.l_type = F_WRLCK;
  query.l_whence = SEEK_SET;
  if (::fcntl(fd, F_GETLK, &query) == 0 && query.l_type != F_UNLCK) return query.l_pid;
  return ::getpid();  // POSIX locks of this process never conflict with it: ours
}

// Opens, locks and reads the journal at `path`: a regular file (created when
// missing) that no other job has open. Returns the fd; `content` gets the file.
int openLocked(const std::string& path, std::string* content) {
  // New or a regular file, as every output (docs/commands/outputs.md): a link
  // is not followed (a dangling one would be created at its target), a
  // device, FIFO or folder refused with the same words as any output's.
  io::requireOutputFile(path);
  // O_NONBLOCK: a FIFO at the path is refused instead of blocking the open.
  const int fd =
      ::open(path.c_str(), O_RDWR | O_CREAT | O_NONBLOCK | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0)
    throw io::InputError(path, std::string("cannot write checkpoint: ") + std::strerror(errno));
  const auto fail = [fd, &path](const std::string& message) {
    ::close(fd);
    throw io::InputError(path, message);
  };
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
    fail("expected a quadtrack tune checkpoint (a regular file), found another kind of file");
  // flock excludes every other open of the file (another job, or this process
  // opening it twice); the POSIX lock beside it only lets a refused job name
  // the holder's pid (F_GETLK), which flock cannot tell.
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) fail(std::string("cannot lock checkpoint: ") + std::strerror(errno));
    const long holder = lockHolder(fd);
    fail("in use by another tune job (pid " + std::to_string(holder) +
         "): wait for it to end or choose another --checkpoint file");
  }
  struct flock mine {};
  mine.l_type = F_WRLCK;
  mine.l_whence = SEEK_SET;
  ::fcntl(fd, F_SETLK, &mine);
  if (static_cast<std::size_t>(st.st_size) > io::kMaxInputFileBytes)
    fail("expected a checkpoint of at most 64 MiB, found " + std::to_string(st.st_size) +
         " bytes (delete it to start afresh)");
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(std::string("cannot read checkpoint: ") + std::strerror(errno));
    }
    if (n == 0) break;
    content->append(buffer, static_cast<std::size_t>(n));
    if (content->size() > io::kMaxInputFileBytes)
      fail("expected a checkpoint of at most 64 MiB (delete it to start afresh)");
  }
  return fd;
}

}  // namespace

EvaluationJournal::EvaluationJournal(const std::string& path, const std::string& job,
                                     Access access)
    : path_(path) {
  const std::string expected = header(job);
  std::string content;
  if (access == Access::kReadOnly) {
    // Rank 0 holds the lock and writes; this rank reads what it kept (bounded
    // and a regular file, as rank 0 found it).
    load(io::readInputFile(path, "a checkpoint"), expected);
    return;
  }
  fd_ = openLocked(path, &content);
  try {
    lock_ = std::make_unique<io::OutputLock>(path, "quadtrack tune");
    load(content, expected);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

void EvaluationJournal::load(const std::string& content, const std::string& expected) {
  const std::string& path = path_;
  std::size_t keep = 0;  // bytes of the file that are whole records
  if (!content.empty()) {
    if (content.compare(0, std::strlen(kMagic), kMagic) != 0)
      throw io::InputError(path,
                           "expected a quadtrack tune checkpoint, found another file "
                           "(choose another --checkpoint file)");
    if (content.compare(0, expected.size(), expected) != 0)
      throw io::InputError(path,
                           "checkpoint of a different job (other arguments or input "
                           "files): delete it or choose another --checkpoint file");
    keep = expected.size();
    int line_no = 2;
    while (keep < content.size()) {
      const std::size_t end = content.find('\n', keep);
      if (end == std::string::npos) break;  // torn last record of a killed job
      ++line_no;
      std::istringstream line(content.substr(keep, end - keep));
      std::string tag;
      std::vector<double> x, values;
      if (!(line >> tag) || tag != "x" || !parseNumbers(line, &x) || !parseNumbers(line, &values) ||
          x.empty() || values.empty()) {
        throw io::InputError(path, "line " + std::to_string(line_no) +
                                       ": expected an evaluation record 'x ... = ...', found '" +
                                       printable(content.substr(keep, std::min<std::size_t>(end - keep, 60))) +
                                       "' (delete the checkpoint to start afresh)");
      }
      records_[x] = values;
      keep = end + 1;
    }
    loaded_ = records_.size();
  }
  if (fd_ < 0) return;  // read-only (an MPI rank other than 0)
  if (content.empty()) {
    if (::ftruncate(fd_, 0) != 0 || ::lseek(fd_, 0, SEEK_SET) != 0 ||
        ::write(fd_, expected.data(), expected.size()) != static_cast<ssize_t>(expected.size()))
      throw io::InputError(path, std::string("cannot write checkpoint: ") + std::strerror(errno));
  } else if (::ftruncate(fd_, static_cast<off_t>(keep)) != 0) {
    throw io::InputError(path, std::string("cannot write checkpoint: ") + std::strerror(errno));
  }
  ::lseek(fd_, 0, SEEK_END);
}

EvaluationJournal::~EvaluationJournal() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::vector<double>> EvaluationJournal::find(const std::vector<double>& x) const {
  const auto it = records_.find(x);
  if (it == records_.end()) return std::nullopt;
  return it->second;
}

void EvaluationJournal::record(const std::vector<double>& x, const std::vector<double>& values) {
  std::string line = "x";
  for (double v : x) line += " " + hexFloat(v);
  line += " =";
  for (double v : values) line += " " + hexFloat(v);
  line += "\n";
  if (fd_ >= 0 && ::write(fd_, line.data(), line.size()) != static_cast<ssize_t>(line.size()))
    throw io::InputError(path_, std::string("cannot write checkpoint: ") + std::strerror(errno));
  records_[x] = values;
}

std::unique_ptr<EvaluationJournal> openJournal(const std::string& path, const std::string& job,
                                               bool* created) {
  std::unique_ptr<EvaluationJournal> journal;
  std::string error;
  if (mpi::isRoot()) {
    *created = !std::filesystem::exists(path);
    try {
      journal = std::make_unique<EvaluationJournal>(path, job);
    } catch (const std::exception& e) {
      error = e.what();
      if (mpi::size() == 1) throw;
      mpi::broadcast(error);
      throw;
    }
  }
  error = mpi::broadcast(error);  // also: rank 0 has written the file before the others read it
  if (!error.empty()) throw io::InputError(path, "refused on rank 0: " + error);
  if (!mpi::isRoot()) {
    *created = false;
    journal = std::make_unique<EvaluationJournal>(path, job, EvaluationJournal::Access::kReadOnly);
  }
  return journal;
}

void discardUnusedJournal(std::unique_ptr<EvaluationJournal>* journal, bool created) {
  if (!*journal || !created || (*journal)->size() != 0 || !mpi::isRoot()) return;
  const std::string path = (*journal)->path();
  journal->reset();
  std::error_code ec;
  std::filesystem::remove(path, ec);
}

}  // namespace quadtrack::tune
