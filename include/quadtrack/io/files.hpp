#pragma once
// How quadtrack reads its inputs and writes its results (docs/commands/outputs.md).
//
// Output files are written whole or not at all: content goes to a temporary
// file in the same folder that is renamed over the target, so a crash or an
// error never leaves a partial file that looks complete. An output path must
// be new or an existing regular file; a symbolic link, folder, device, FIFO or
// socket there is refused (links are not followed: the rename would replace
// the link, not its target).
//
// A results folder is transactional (ResultFolder): the new result is written
// into a folder beside it, which is swapped with the old one in one
// renameat2(RENAME_EXCHANGE), so at every instant the folder holds the
// complete earlier result or the complete new one. A marker file names the
// command whose result a folder holds and its files; another command, or a
// folder holding files the command did not write, is refused.
//
// Input files must be regular files (not a FIFO or a device, which could block
// or never end) of at most kMaxInputFileBytes (kMaxYamlFileBytes for YAML).

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace quadtrack::io {

/// The largest input file read (YAML, CSV, checkpoint, image): 64 MiB.
constexpr std::size_t kMaxInputFileBytes = std::size_t{64} << 20;

/// The largest YAML file read: 4 MiB (10 000 obstacles take 0.4 MiB; yaml-cpp
/// holds about 100 bytes per byte of text, so 64 MiB would need 6 GB).
constexpr std::size_t kMaxYamlFileBytes = std::size_t{4} << 20;

/// The marker file of a results folder: its first line names the command, the
/// others list the files of the result.
constexpr const char* kResultMarker = ".quadtrack-result";

/// The content of the regular file `path` (a symlink to one is followed).
/// Throws InputError naming the file when it is missing, not a regular file
/// (`what` says what was expected, e.g. "a YAML file"), larger than
/// `max_bytes`, or unreadable. Never blocks on a FIFO.
std::string readInputFile(const std::string& path, const std::string& what,
                          std::size_t max_bytes = kMaxInputFileBytes);

/// An input or output path of a command, with the flag that named it.
struct PathArg {
  std::string flag;
  std::string path;
};

/// Throws InputError (naming both flags) when an output would overwrite or
/// replace an input: the same file (by device and inode, not by name), an
/// input inside an output folder, or an output inside an input folder.
/// Paths that do not exist yet are compared through their folders.
void requireApart(const std::vector<PathArg>& inputs, const std::vector<PathArg>& outputs);

/// Throws InputError unless `path` can be a results folder of `command`: new
/// (its parents are created), or an existing folder (not a link, not the
/// current folder or one holding it) that is empty or holds a result of
/// `command` and nothing else (its marker says so).
void requireOutputFolder(const std::string& path, const std::string& command);

/// The lock file of an output: ".<name>.quadtrack-lock" beside it, holding
/// "<pid> <command>" of the job that writes the output.
std::string outputLockPath(const std::string& output);

/// An output held by one job: an flock(LOCK_EX) on outputLockPath(output),
/// taken without waiting and released (the lock file removed) when destroyed.
/// The kernel drops the lock of a killed job, so a stale lock file never
/// blocks; the next job takes it over.
class OutputLock {
 public:
  /// Throws InputError naming `output`, the holder's pid and command when
  /// another job holds it, or why the lock file cannot be made.
  OutputLock(const std::string& output, const std::string& command);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

/// A results folder written as one transaction. Files are written into dir()
/// (a folder beside `path`), streams (videos, logs) as they go; commit() puts
/// the whole folder in place of `path`. Destroyed without commit(), it
/// removes what was written and leaves `path` as it was. Leftovers of a
/// killed job are removed by the next ResultFolder on the same path. The
/// folder is locked (OutputLock) from construction to destruction.
class ResultFolder {
 public:
  /// Checks requireOutputFolder(path, command) and creates the staging folder
  /// with its marker. Throws InputError.
  ResultFolder(std::string path, std::string command);
  /// The same, and first requireApart(inputs, {out}): the folder holds no
  /// input and is inside none.
  ResultFolder(const PathArg& out, std::string command, const std::vector<PathArg>& inputs);
  ~ResultFolder();
  ResultFolder(const ResultFolder&) = delete;
  ResultFolder& operator=(const ResultFolder&) = delete;

  /// The folder to write into now.
  const std::string& dir() const { return staging_; }
  /// `name` inside dir().
  std::string file(const std::string& name) const;
  /// The folder path the user gave.
  const std::string& path() const { return path_; }
  /// `name` inside path(), for messages.
  std::string finalFile(const std::string& name) const;
  /// A path below dir() as it is named after commit() (below path()); other
  /// paths unchanged. For the lists of files a command prints.
  std::string finalName(const std::string& staged_path) const;
  /// Puts dir() in place of path() (fsynced), then removes the old result.
  void commit();

 private:
  std::string path_, command_, staging_;
  std::unique_ptr<OutputLock> lock_;
  bool committed_ = false;
};

/// A single output file written as one transaction: the content goes to
/// stagingPath(), a temporary file beside the target with the target's
/// extension (so that a library choosing its encoder by the name, such as
/// OpenCV, can write it), either through write() as it is made or by the
/// library itself; commit() fsyncs it and renames it over the target.
/// Destroyed without commit(), it removes the temporary and leaves the target
/// as it was. The target is locked (OutputLock) meanwhile.
class OutputFile {
 public:
  /// Checks requireOutputFile(out.path) and requireApart(inputs, {out}),
  /// locks the target and creates the temporary. Throws InputError.
  OutputFile(const PathArg& out, const std::string& command,
             const std::vector<PathArg>& inputs = {});
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// The target the user gave.
  const std::string& path() const { return path_; }
  /// The temporary file to write now.
  const std::string& stagingPath() const { return staging_; }
  /// Appends to the temporary. Throws InputError naming path() on failure.
  void write(std::string_view bytes);
  /// Puts the temporary in place of path() (fsynced, with the mode an
  /// ordinary open() would give, or the replaced file's).
  void commit();

 private:
  std::string path_, staging_;
  std::unique_ptr<OutputLock> lock_;
  int fd_ = -1;
  bool committed_ = false;
};

/// Creates `dir` (and parents). Throws InputError when it exists as a file or
/// cannot be created.
void ensureDirectory(const std::string& dir);

/// Writes `content` to `path` atomically (temporary + rename, fsynced). Throws
/// InputError naming the path on failure, or when `path` exists and is not a
/// regular file (see requireOutputFile).
void writeFileAtomic(const std::string& path, const std::string& content);

/// `dir/name`, or `name` when dir is empty.
std::string joinPath(const std::string& dir, const std::string& name);

/// Throws InputError (naming `path`) unless a file could be written there now:
/// its folder exists and is writable, and `path` is new or a regular file (not
/// a symbolic link, folder, device, FIFO or socket). For jobs that run long,
/// so that a typo in --out is found before the work, not after it.
void requireOutputFile(const std::string& path);
/// The same as requireOutputFile (its earlier name).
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
