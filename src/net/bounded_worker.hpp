#pragma once
// One worker thread with a bounded queue: the owner hands it tasks, which run
// on it in the order handed over, at most `capacity` of them handed over and
// not finished at a time (a task holds what it works on: serve's log a copy
// of a frame, 3.7 MB at 1280 x 960; sim's camera the state it draws), so a
// worker slower than its owner holds the owner back instead of letting
// memory grow. What a task throws reaches the owner: the next post() or
// drain() throws it, and the tasks handed over after the one that threw are
// dropped (they were to follow it). serve's log of the frames and sim's
// camera are each one of these (docs/commands/serve.md "Timing").
//
// Internal to src/net (a plain C++ header).

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace quadtrack::net {

class BoundedWorker {
 public:
  /// At most `capacity` (at least 1) tasks handed over and not finished; the
  /// thread starts at once.
  explicit BoundedWorker(std::size_t capacity);
  /// stop(): what was handed over runs first.
  ~BoundedWorker();
  BoundedWorker(const BoundedWorker&) = delete;
  BoundedWorker& operator=(const BoundedWorker&) = delete;

  /// Hands `task` over, once fewer than `capacity` tasks are unfinished
  /// (waiting for room until then); first throws what an earlier task threw
  /// (and then `task` is not handed over). After stop(): std::logic_error.
  void post(std::function<void()> task);
  /// Waits until every task handed over has finished (or been dropped behind
  /// one that threw); throws what one threw, once.
  void drain();
  /// The tasks handed over run, then the thread ends; what one threw is kept
  /// for a drain(). Stopping again is nothing.
  void stop();

 private:
  void run();
  void rethrowPending(std::unique_lock<std::mutex>& lock);

  const std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable work_, room_;  // a task or the stop for the thread; a task finished for the owner
  std::deque<std::function<void()>> queue_;
  std::size_t unfinished_ = 0;  // queued and running
  std::exception_ptr error_;    // the first a task threw, not yet thrown to the owner
  bool stopping_ = false;
  std::thread thread_;  // last: it sees the members above made
};

}  // namespace quadtrack::net
