#pragma once
// The checkpoint of a tuning job: a journal of every evaluation (point and
// values, printed exactly as hex floats), appended as it is computed. The
// objective is deterministic and so are the seeded optimizers, so a job killed
// (even with SIGKILL) and started again with the same arguments runs the same
// optimization: evaluations already in the journal are replayed instead of
// recomputed, and the job ends with the result of an uninterrupted run.
//
// The journal is locked (flock) while a job has it open: a second job on the
// same file is refused with the pid of the first. Each record is one write()
// of one line: a kill leaves at most a torn last line, which is dropped on
// reopening. Records are not fsync'ed: the journal survives the process, not a
// power cut.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace quadtrack::tune {

class EvaluationJournal {
 public:
  /// Opens the journal at `path`, creating it, for the job described by
  /// `job` (every argument and input that changes the result). Throws
  /// io::InputError when the file belongs to another job, is not a checkpoint
  /// (or not a regular file), is held by another job, or cannot be written.
  /// kReadOnly (the other MPI ranks: rank 0 writes the file) reads the
  /// records and never locks or writes; record() then only remembers.
  enum class Access { kWrite, kReadOnly };
  EvaluationJournal(const std::string& path, const std::string& job,
                    Access access = Access::kWrite);
  ~EvaluationJournal();
  EvaluationJournal(const EvaluationJournal&) = delete;
  EvaluationJournal& operator=(const EvaluationJournal&) = delete;

  /// The values recorded for exactly this point, if any.
  std::optional<std::vector<double>> find(const std::vector<double>& x) const;
  /// Appends a record (and remembers it).
  void record(const std::vector<double>& x, const std::vector<double>& values);

  /// Records read from the file when it was opened.
  std::size_t loaded() const { return loaded_; }
  /// Records held: loaded plus appended by this run.
  std::size_t size() const { return records_.size(); }
  const std::string& path() const { return path_; }

  /// FNV-1a 64 of a job description, as written in the header.
  static std::uint64_t fingerprint(const std::string& job);

 private:
  void load(const std::string& content, const std::string& expected);

  std::string path_;
  int fd_ = -1;
  std::size_t loaded_ = 0;
  std::map<std::vector<double>, std::vector<double>> records_;
};

/// The journal of a job under MPI: rank 0 opens it for writing (creating it
/// when `created` is not null, it says whether the file was new); the other
/// ranks read the records rank 0 kept, after it did. An error opening it
/// on rank 0 is thrown on every rank. Without MPI: the writing journal.
std::unique_ptr<EvaluationJournal> openJournal(const std::string& path, const std::string& job,
                                               bool* created);

/// Removes the checkpoint of a job refused before its first evaluation (so
/// that it does not refuse the corrected rerun); rank 0 only.
void discardUnusedJournal(std::unique_ptr<EvaluationJournal>* journal, bool created);

/// Runs `run(journal)` with the checkpoint at `path` (none when empty: journal
/// is null): opened (created) first, `resumed(n)` told when it holds n > 0
/// evaluations already; a run that throws before its first evaluation (bad
/// input found by the tuner) leaves no checkpoint that would refuse the
/// corrected rerun.
template <typename Run>
auto runWithCheckpoint(const std::string& path, const std::string& job,
                       const std::function<void(std::size_t)>& resumed, const Run& run)
    -> decltype(run(static_cast<EvaluationJournal*>(nullptr))) {
  std::unique_ptr<EvaluationJournal> journal;
  bool created = false;
  if (!path.empty()) {
    journal = openJournal(path, job, &created);
    if (journal->loaded() > 0 && resumed) resumed(journal->loaded());
  }
  try {
    return run(journal.get());
  } catch (...) {
    discardUnusedJournal(&journal, created);
    throw;
  }
}

}  // namespace quadtrack::tune
