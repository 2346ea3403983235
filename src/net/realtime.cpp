#include "src/net/realtime.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <algorithm>
#include <stdexcept>
#include <thread>
#include <vector>

namespace quadtrack::net {

bool realtimeAllowed() {
  static const bool allowed = [] {
    bool ok = false;
    std::thread probe([&ok] {
      sched_param p{};
      p.sched_priority = kFrameWorkPriority;
      ok = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    });
    probe.join();
    return ok;
  }();
  return allowed;
}

bool makeThisThreadRealtime(int priority) {
  if (!realtimeAllowed()) return false;
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
}

void makeThisThreadNormal() {
  sched_param p{};
  p.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
}

void sleepUntil(std::chrono::steady_clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  if (ns <= 0) return;
  timespec at{};
  at.tv_sec = static_cast<time_t>(ns / 1000000000);
  at.tv_nsec = static_cast<long>(ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
    if (std::chrono::steady_clock::now() >= t) return;
  }
}

void keepFrameMemory(std::size_t frame_bytes, int frames) {
  // glibc's largest mmap threshold (32 MB on 64 bits): a frame below it comes
  // from the heap. Best effort: a malloc without these options runs as it is.
  constexpr int kLargestMmapThreshold = 32 << 20;
  mallopt(M_MMAP_THRESHOLD, kLargestMmapThreshold);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  mallopt(M_ARENA_MAX, 1);
  std::vector<void*> blocks;
  const long page = std::max(1L, ::sysconf(_SC_PAGESIZE));
  for (int i = 0; i < frames; ++i) {
    void* b = std::malloc(frame_bytes);
    if (!b) break;
    // Through a volatile pointer: the stores (one a page) are not elided.
    volatile char* bytes = static_cast<volatile char*>(b);
    for (std::size_t k = 0; k < frame_bytes; k += static_cast<std::size_t>(page)) bytes[k] = 0;
    blocks.push_back(b);
  }
  for (void* b : blocks) std::free(b);
}

Wakeup::Wakeup() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw std::runtime_error("eventfd failed");
}

Wakeup::~Wakeup() { ::close(fd_); }

void Wakeup::signal() {
  const std::uint64_t one = 1;
  // A full counter (2^64 - 2 signals untaken) still wakes the waiter.
  [[maybe_unused]] const ssize_t n = ::write(fd_, &one, sizeof one);
}

void Wakeup::clear() {
  std::uint64_t n = 0;
  [[maybe_unused]] const ssize_t r = ::read(fd_, &n, sizeof n);
}

}  // namespace quadtrack::net
