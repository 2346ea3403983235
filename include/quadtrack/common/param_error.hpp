#pragma once
// Errors in layers (STYLE.md §9): the core reports an invalid description as a
// ParamError naming the parameter; the I/O layer adds the file it came from.

#include <stdexcept>
#include <string>
#include <string_view>

namespace quadtrack {

/// A parameter of a description (params struct) is out of its domain.
/// `key` uses the YAML spelling (e.g. "planner.eta", "obstacles[1].radius") so the
/// I/O layer can report it unchanged.
class ParamError : public std::invalid_argument {
 public:
  ParamError(std::string key, std::string expected, std::string found)
      : std::invalid_argument("key '" + key + "': expected " + expected + ", found " + found),
        key_(std::move(key)),
        expected_(std::move(expected)),
        found_(std::move(found)) {}

  const std::string& key() const { return key_; }
  const std::string& expected() const { return expected_; }
  const std::string& found() const { return found_; }

 private:
  std::string key_;
  std::string expected_;
  std::string found_;
};

/// Formats a double for a message: the shortest text of up to 15 significant
/// digits that reads back as the same double (else those 15 digits).
std::string formatNumber(double value);

// Keys are string_views so that checks on the hot path allocate nothing.
/// Throws ParamError unless `value` is finite and > 0.
void requirePositive(std::string_view key, double value);
/// Throws ParamError unless `value` is finite and >= 0.
void requireNonNegative(std::string_view key, double value);
/// Throws ParamError unless `value` is finite.
void requireFinite(std::string_view key, double value);

}  // namespace quadtrack
