#include "quadtrack/io/csv_writer.hpp"

#include <cstdio>

#include "quadtrack/io/files.hpp"

namespace quadtrack::io {

std::string csvField(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + '"';
}

CsvWriter::CsvWriter(const std::vector<std::string>& header) {
  for (const std::string& name : header) text(name);
  endRow();
}

void CsvWriter::separate() {
  if (row_started_) out_ += ',';
  row_started_ = true;
}

CsvWriter& CsvWriter::text(std::string_view value) {
  separate();
  out_ += csvField(value);
  return *this;
}

CsvWriter& CsvWriter::number(double value, int significant) {
  separate();
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.*g", significant, value);
  out_ += buffer;
  return *this;
}

CsvWriter& CsvWriter::exact(double value) {
  separate();
  out_ += exactNumber(value);
  return *this;
}

CsvWriter& CsvWriter::integer(long long value) {
  separate();
  out_ += std::to_string(value);
  return *this;
}

CsvWriter& CsvWriter::numbers(const Eigen::Vector3d& value, int significant) {
  for (int k = 0; k < 3; ++k) number(value(k), significant);
  return *this;
}

CsvWriter& CsvWriter::none() {
  separate();
  return *this;
}

void CsvWriter::endRow() {
  out_ += '\n';
  row_started_ = false;
}

}  // namespace quadtrack::io
