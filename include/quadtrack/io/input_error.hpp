#pragma once
// Bad user input, with the file it came from (STYLE.md §9). The CLI prints
// what() as one line and exits with code 2.

#include <stdexcept>
#include <string>

namespace quadtrack::io {

class InputError : public std::runtime_error {
 public:
  /// "<file>[:<line>]: key '<key>': expected <expected>, found <found>"; line <= 0 omits it.
  InputError(const std::string& file, const std::string& key, const std::string& expected,
             const std::string& found, int line = 0);
  /// "<file>: <message>" for errors that are not about one key (unreadable file, ...).
  InputError(const std::string& file, const std::string& message);

  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  std::string key_;
};

}  // namespace quadtrack::io
