#include "quadtrack/common/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace quadtrack {

namespace {

// Waiting threads poll this long (yielding the CPU between polls) before they
// block: one tuning evaluation follows another within microseconds, and a
// blocked thread takes tens of microseconds to wake on this virtual machine,
// a few percent of a one-millisecond evaluation each way.
constexpr std::chrono::microseconds kPoll{200};

template <typename Ready>
bool pollFor(const Ready& ready) {
  const auto until = std::chrono::steady_clock::now() + kPoll;
  while (!ready()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::yield();
  }
  return true;
}

// One parallelFor call. Workers hold it by shared_ptr: one that wakes after the
// call returned finds every index taken and touches nothing else.
struct Loop {
  const std::function<void(int)>* body = nullptr;
  int n = 0;
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex error_mutex;
  std::exception_ptr error;
};

class WorkerPool {
 public:
  explicit WorkerPool(int workers) {
    for (int t = 0; t < workers; ++t) threads_.emplace_back([this] { serve(); });
  }

  ~WorkerPool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  void run(int n, const std::function<void(int)>& body) {
    const std::lock_guard<std::mutex> one_at_a_time(run_mutex_);
    auto loop = std::make_shared<Loop>();
    loop->body = &body;
    loop->n = n;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      loop_ = loop;
      ++generation_;
    }
    wake_.notify_all();
    work(*loop);
    const auto finished = [&] { return loop->done.load() == n; };
    if (!pollFor(finished)) {
      std::unique_lock<std::mutex> lock(mutex_);
      finished_.wait(lock, finished);
    }
    if (loop->error) std::rethrow_exception(loop->error);
  }

 private:
  void serve() {
    std::uint64_t seen = 0;
    for (;;) {
      const auto woken = [&] { return stop_.load() || generation_.load() != seen; };
      pollFor(woken);
      std::shared_ptr<Loop> loop;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, woken);
        if (stop_) return;
        seen = generation_;
        loop = loop_;
      }
      if (loop) work(*loop);
    }
  }

  void work(Loop& loop) {
    for (int i = loop.next.fetch_add(1); i < loop.n; i = loop.next.fetch_add(1)) {
      try {
        throwIfStopRequested();
        (*loop.body)(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(loop.error_mutex);
        if (!loop.error) loop.error = std::current_exception();
      }
      if (loop.done.fetch_add(1) + 1 == loop.n) {
        const std::lock_guard<std::mutex> lock(mutex_);  // the caller may be about to wait
        finished_.notify_all();
      }
    }
  }

  std::vector<std::thread> threads_;
  std::mutex run_mutex_;
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::shared_ptr<Loop> loop_;                // the current call; guarded by mutex_
  std::atomic<std::uint64_t> generation_{0};  // calls so far; changed under mutex_
  std::atomic<bool> stop_{false};
};

WorkerPool& poolFor(int jobs) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<WorkerPool>> pools;
  const std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<WorkerPool>& pool = pools[jobs];
  if (!pool) pool = std::make_unique<WorkerPool>(jobs - 1);
  return *pool;
}

}  // namespace

void parallelFor(int n, int jobs, const std::function<void(int)>& body) {
  if (n <= 0) return;
  if (std::min(jobs, n) <= 1) {
    for (int i = 0; i < n; ++i) {
      throwIfStopRequested();
      body(i);
    }
    return;
  }
  poolFor(jobs).run(n, body);
}

}  // namespace quadtrack
