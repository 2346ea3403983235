#include "quadtrack/tune/checkpoint.hpp"

#include <filesystem>

#include "quadtrack/mpi/mpi.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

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

}  // namespace

std::uint64_t EvaluationJournal::fingerprint(const std::string& job) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : job) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

EvaluationJournal::EvaluationJournal(const std::string& path, const std::string& job,
                                     Access access)
    : path_(path) {
  const std::string expected = header(job);
  std::string content;
  {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      std::ostringstream s;
      s << in.rdbuf();
      content = s.str();
    }
  }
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
                                       content.substr(keep, std::min<std::size_t>(end - keep, 60)) +
                                       "' (delete the checkpoint to start afresh)");
      }
      records_[x] = values;
      keep = end + 1;
    }
    loaded_ = records_.size();
  }
  if (access == Access::kReadOnly) return;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd_ < 0)
    throw io::InputError(path, std::string("cannot write checkpoint: ") + std::strerror(errno));
  if (content.empty()) {
    keep = 0;
    if (::ftruncate(fd_, 0) != 0 ||
        ::write(fd_, expected.data(), expected.size()) != static_cast<ssize_t>(expected.size())) {
      const std::string reason = std::strerror(errno);
      ::close(fd_);
      throw io::InputError(path, "cannot write checkpoint: " + reason);
    }
  } else if (::ftruncate(fd_, static_cast<off_t>(keep)) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd_);
    throw io::InputError(path, "cannot write checkpoint: " + reason);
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
