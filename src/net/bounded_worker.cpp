#include "src/net/bounded_worker.hpp"

#include <stdexcept>
#include <utility>

namespace quadtrack::net {

BoundedWorker::BoundedWorker(std::size_t capacity) : capacity_(capacity) {
  if (capacity_ == 0) throw std::logic_error("BoundedWorker: a capacity of at least one task");
  thread_ = std::thread([this] { run(); });
}

BoundedWorker::~BoundedWorker() { stop(); }

void BoundedWorker::post(std::function<void()> task) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopping_) throw std::logic_error("BoundedWorker: a task handed over after stop()");
  room_.wait(lock, [this] { return unfinished_ < capacity_ || error_; });
  rethrowPending(lock);
  queue_.push_back(std::move(task));
  ++unfinished_;
  work_.notify_one();
}

void BoundedWorker::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  room_.wait(lock, [this] { return unfinished_ == 0; });
  rethrowPending(lock);
}

void BoundedWorker::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void BoundedWorker::rethrowPending(std::unique_lock<std::mutex>& lock) {
  if (!error_) return;
  std::exception_ptr e = std::exchange(error_, nullptr);
  lock.unlock();
  std::rethrow_exception(e);
}

void BoundedWorker::run() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_.wait(lock, [this] { return !queue_.empty() || stopping_; });
      if (queue_.empty()) return;
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    std::exception_ptr thrown;
    try {
      task();
    } catch (...) {
      thrown = std::current_exception();
    }
    task = nullptr;  // what it holds goes before its room is given back
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --unfinished_;
      if (thrown) {
        if (!error_) error_ = thrown;
        unfinished_ -= queue_.size();
        queue_.clear();
      }
    }
    room_.notify_all();
  }
}

}  // namespace quadtrack::net
