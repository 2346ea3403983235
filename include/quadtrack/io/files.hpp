#pragma once
// Output files are written whole or not at all: content goes to a temporary
// file in the same folder that is renamed over the target, so a crash or an
// error never leaves a partial file that looks complete.

#include <string>
#include <vector>

namespace quadtrack::io {

/// Creates `dir` (and parents). Throws InputError when it exists as a file or
/// cannot be created.
void ensureDirectory(const std::string& dir);

/// Writes `content` to `path` atomically (temporary + rename). Throws InputError
/// naming the path on failure.
void writeFileAtomic(const std::string& path, const std::string& content);

/// `dir/name`, or `name` when dir is empty.
std::string joinPath(const std::string& dir, const std::string& name);

/// Throws InputError (naming `path`) unless a file could be written there now:
/// its folder exists and `path` is not a folder. For jobs that run long, so
/// that a typo in --out is found before the work, not after it.
void requireWritableFile(const std::string& path);

/// A CSV file of numbers with a header row, as read by readNumericCsv.
struct NumericCsv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;  // 1-based file line of each row
};

/// Reads a comma-separated file whose first row names exactly `columns` (in
/// order, spaces around names ignored) and whose other rows hold finite
/// numbers, one per column. Blank lines are skipped. Throws InputError naming
/// file, line and column for a missing file, a wrong header, a short or long
/// row, a non-number, NaN or inf, or no data rows.
NumericCsv readNumericCsv(const std::string& path, const std::vector<std::string>& columns);

/// "%.17g": doubles printed so that they read back exactly.
std::string exactNumber(double value);

}  // namespace quadtrack::io
