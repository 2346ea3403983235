#include "quadtrack/io/files.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "quadtrack/io/input_error.hpp"

namespace quadtrack::io {

namespace fs = std::filesystem;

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

void requireWritableFile(const std::string& path) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (fs::is_directory(target, ec)) throw InputError(path, "cannot write file: it is a folder");
  if (!fs::is_directory(folder, ec)) {
    throw InputError(path, "cannot write file: " + folder.string() +
                               (fs::exists(folder, ec) ? " is not a folder" : " does not exist"));
  }
  if (::access(folder.c_str(), W_OK) != 0)
    throw InputError(path, "cannot write file: " + std::string(std::strerror(errno)));
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string tmpl = (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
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
    // umask can only be read by setting it: done once (thread-safe static),
    // on the first file written.
    static const mode_t mask = [] {
      const mode_t m = ::umask(0);
      ::umask(m);
      return m;
    }();
    ::chmod(tmpl.c_str(), 0666 & ~mask);
  }
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw InputError(path, "cannot write file: " + reason);
  }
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
  std::ifstream in(path);
  if (!in) throw InputError(path, std::string("cannot read file: ") + std::strerror(errno));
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
