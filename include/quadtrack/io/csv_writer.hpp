#pragma once
// The one CSV writer of quadtrack's results (RFC 4180): fields separated by
// commas, rows ended by '\n', a text field quoted (its quotes doubled) when it
// holds a comma, a quote or a line break. Numbers are written as the caller
// asks (significant digits, or exactly: io::exactNumber); an empty field is a
// value that does not exist (a failed solve's r_max), never a sentinel.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace quadtrack::io {

/// A text field as RFC 4180 writes it.
std::string csvField(std::string_view text);

class CsvWriter {
 public:
  /// The header row (its names quoted like any text field).
  explicit CsvWriter(const std::vector<std::string>& header);

  CsvWriter& text(std::string_view value);
  /// `significant` digits (printf's %.*g).
  CsvWriter& number(double value, int significant);
  /// The shortest text that reads back as the same double (io::exactNumber).
  CsvWriter& exact(double value);
  CsvWriter& integer(long long value);
  /// Each component, `significant` digits.
  CsvWriter& numbers(const Eigen::Vector3d& value, int significant);
  /// An empty field: the value does not exist.
  CsvWriter& none();
  /// Ends the row.
  void endRow();

  /// The text so far (rows ended); take() moves it out.
  const std::string& str() const { return out_; }
  std::string take() { return std::move(out_); }

 private:
  void separate();
  std::string out_;
  bool row_started_ = false;
};

}  // namespace quadtrack::io
