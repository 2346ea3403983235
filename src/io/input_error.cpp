#include "quadtrack/io/input_error.hpp"

#include "quadtrack/common/printable.hpp"

namespace quadtrack::io {

namespace {
std::string location(const std::string& file, int line) {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}
}  // namespace

InputError::InputError(const std::string& file, const std::string& key,
                       const std::string& expected, const std::string& found, int line)
    : std::runtime_error(printable(location(file, line) + ": key '" + key + "': expected " +
                                   expected + ", found " + found)),
      file_(file),
      key_(key) {}

InputError::InputError(const std::string& file, const std::string& message)
    : std::runtime_error(printable(file + ": " + message)), file_(file) {}

}  // namespace quadtrack::io
