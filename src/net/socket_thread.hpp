#pragma once
// A socket (a Port or a Link, net/transport.hpp) on a thread of its own: both
// ends of the robot link (serve's, sim's) are one of these (docs/commands/serve.md
// "Timing"). The thread owns the socket (a ZeroMQ socket is one thread's), takes
// what arrives off it as it arrives, stamped then (Received::arrived), whatever
// the owner is doing (a frame's work, a simulation step, a pacing sleep), and
// queues it for the owner; the owner hands it work (sends) as functions run on
// it in order. It waits on the socket and on a Wakeup (a new task ends the
// wait), under SCHED_FIFO at the priority it is given when the process may
// (src/net/realtime.hpp). What an end does besides (serve's commands at their
// due times) is its `beforeWait`: run on the thread before each wait, it says
// how long the wait may be.
//
// Internal to src/net (a plain C++ header; no ZeroMQ here).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "quadtrack/net/transport.hpp"
#include "quadtrack/net/wire.hpp"
#include "src/net/realtime.hpp"

namespace quadtrack::net {

/// How many received messages wait for the owner: past `messages` the oldest
/// goes; of them at most `frames` camera frames (a frame is 3.7 MB at
/// 1280 x 960), past which the oldest frame goes for the newest (counted:
/// framesReplaced). frames == 0: frames are not counted apart.
struct InboxLimits {
  std::size_t messages = 1000;
  std::size_t frames = 0;
};

/// What the link's threads have taken off their sockets, for the owner: one
/// inbox may be shared by the threads of a link's two connections (control
/// and frames, net/transport.hpp), so that the owner waits on one queue.
class Inbox {
 public:
  explicit Inbox(InboxLimits limits) : limits_(limits) {}
  Inbox(const Inbox&) = delete;
  Inbox& operator=(const Inbox&) = delete;

  /// The next message that has arrived, waiting up to timeout_ms for one;
  /// nullopt early after notify().
  std::optional<Received> receive(int timeout_ms) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (inbox_.empty() && !notified_ && timeout_ms > 0)
      event_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [this] { return !inbox_.empty() || notified_; });
    notified_ = false;
    if (inbox_.empty()) return std::nullopt;
    Received r = std::move(inbox_.front());
    inbox_.pop_front();
    if (countsFrames(r)) --frames_queued_;
    return r;
  }
  /// Ends the owner's receive() wait early (another of its threads has news).
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      notified_ = true;
    }
    event_.notify_one();
  }
  /// Frames let go for a newer one before the owner took them (InboxLimits::frames).
  std::uint64_t framesReplaced() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_replaced_;
  }
  /// A socket thread's: queues what it took off its socket.
  void queue(Received r) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (countsFrames(r)) {
        if (frames_queued_ >= limits_.frames) {
          inbox_.erase(std::find_if(inbox_.begin(), inbox_.end(), isFrame));
          --frames_queued_;
          ++frames_replaced_;
        }
        ++frames_queued_;
      }
      if (inbox_.size() >= limits_.messages) {
        if (countsFrames(inbox_.front())) --frames_queued_;
        inbox_.pop_front();
      }
      inbox_.push_back(std::move(r));
    }
    event_.notify_one();
  }

 private:
  static bool isFrame(const Received& r) { return r.kind == kindName(MessageKind::kCameraFrame); }
  bool countsFrames(const Received& r) const { return limits_.frames > 0 && isFrame(r); }
  const InboxLimits limits_;
  std::mutex mutex_;
  std::condition_variable event_;
  std::deque<Received> inbox_;
  std::size_t frames_queued_ = 0;
  std::uint64_t frames_replaced_ = 0;
  bool notified_ = false;
};

template <class Socket>
class SocketThread {
 public:
  /// Run on the thread before each wait on the socket, once the tasks handed
  /// over are done: the end's own timed work; returns how long the thread may
  /// wait on the socket (ms), or nullopt to look again at once without waiting.
  using BeforeWait = std::function<std::optional<int>(Socket&)>;
  /// Run on the thread after each wait on the socket (a message or not).
  using AfterWait = std::function<void(Socket&)>;
  /// How long the thread waits on the socket when no BeforeWait says: the
  /// bound on noticing stop() with nothing arriving (stop() wakes it anyway).
  static constexpr int kIdleWaitMs = 50;

  /// `priority`: the thread's SCHED_FIFO priority (nullopt: it runs as the
  /// process does). The socket is made here, from socket_args (its flag and
  /// endpoint: a ParamError if it cannot be bound or connected); the thread
  /// starts at once.
  template <class... SocketArgs>
  SocketThread(std::optional<int> priority, InboxLimits limits, BeforeWait before_wait, AfterWait after_wait,
               SocketArgs&&... socket_args)
      : SocketThread(priority, std::make_shared<Inbox>(limits), std::move(before_wait), std::move(after_wait),
                     std::forward<SocketArgs>(socket_args)...) {}
  /// The same, queueing what arrives in `inbox` (shared with another thread's).
  template <class... SocketArgs>
  SocketThread(std::optional<int> priority, std::shared_ptr<Inbox> inbox, BeforeWait before_wait,
               AfterWait after_wait, SocketArgs&&... socket_args)
      : socket_(std::forward<SocketArgs>(socket_args)...),
        priority_(priority),
        inbox_(std::move(inbox)),
        before_wait_(std::move(before_wait)),
        after_wait_(std::move(after_wait)) {
    thread_ = std::thread([this] { run(); });
  }
  ~SocketThread() { stop(); }
  SocketThread(const SocketThread&) = delete;
  SocketThread& operator=(const SocketThread&) = delete;

  /// The next message that has arrived (on this thread's socket or another
  /// sharing its inbox), waiting up to timeout_ms for one; nullopt early
  /// after notify().
  std::optional<Received> receive(int timeout_ms) { return inbox_->receive(timeout_ms); }
  /// Ends the owner's receive() wait early (another of its threads has news).
  void notify() { inbox_->notify(); }
  /// Why the thread is not under SCHED_FIFO at the priority it was given, in
  /// the system's words; nullopt when it is (or was given none). Waits for the
  /// thread to have asked.
  std::optional<std::string> realtimeRefused() {
    return call([this](Socket&) { return realtime_refused_; });
  }
  /// Frames let go for a newer one before the owner took them (InboxLimits::frames).
  std::uint64_t framesReplaced() { return inbox_->framesReplaced(); }
  /// To share with another socket's thread.
  const std::shared_ptr<Inbox>& inbox() const { return inbox_; }
  /// Runs `task` on the thread, after those handed over before it.
  void post(std::function<void(Socket&)> task) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      tasks_.push_back(std::move(task));
    }
    wake_.signal();
  }
  /// Runs `f` on the thread (after what was handed over before) and waits for
  /// its result; what `f` throws is thrown here, not on the thread (where it
  /// would end the process).
  template <class F>
  auto call(F f) -> decltype(f(std::declval<Socket&>())) {
    using Result = decltype(f(std::declval<Socket&>()));
    std::promise<Result> result;
    std::future<Result> answer = result.get_future();
    post([&result, &f](Socket& s) {
      try {
        result.set_value(f(s));
      } catch (...) {
        result.set_exception(std::current_exception());
      }
    });
    return answer.get();
  }
  /// Ends the thread (what was handed over and not yet run is not run); the
  /// thread's state may be read after.
  void stop() {
    stop_ = true;
    wake_.signal();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run() {
    if (priority_) realtime_refused_ = requestRealtime(*priority_);
    // Under SCHED_FIFO the control connection's thread shares a CPU with its
    // ZeroMQ I/O thread (commandCpu: a command's wake-ups on one CPU).
    if (priority_ && !realtime_refused_ && socket_.connection() == Connection::kControl)
      if (const std::optional<int> cpu = commandCpu()) holdThisThreadTo(*cpu);
    while (!stop_) {
      wake_.clear();
      std::deque<std::function<void(Socket&)>> tasks;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        tasks.swap(tasks_);
      }
      for (auto& task : tasks) task(socket_);
      const std::optional<int> wait = before_wait_ ? before_wait_(socket_) : std::optional<int>(kIdleWaitMs);
      if (!wait) continue;
      for (int wait_ms = *wait;; wait_ms = 0) {
        std::optional<Received> r = socket_.receive(wait_ms, wake_.fd());
        if (after_wait_) after_wait_(socket_);
        if (!r) break;
        inbox_->queue(std::move(*r));
      }
    }
  }

  Socket socket_;  // the thread's
  const std::optional<int> priority_;
  std::optional<std::string> realtime_refused_;  // the thread's
  const std::shared_ptr<Inbox> inbox_;
  const BeforeWait before_wait_;
  const AfterWait after_wait_;
  Wakeup wake_;
  std::mutex mutex_;  // guards tasks_
  std::deque<std::function<void(Socket&)>> tasks_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace quadtrack::net
