#include "src/net/realtime.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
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

std::optional<std::string> requestRealtime(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (e == 0) return std::nullopt;
  return "SCHED_FIFO at priority " + std::to_string(priority) + ": " + std::strerror(e) +
         (e == EPERM ? " (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least " + std::to_string(priority) + ")"
                     : std::string());
}

std::optional<std::string> lockMemory() {
  if (::mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0) return std::nullopt;
  const int e = errno;
  return std::string("mlockall: ") + std::strerror(e) +
         (e == ENOMEM || e == EPERM ? " (needs root, CAP_IPC_LOCK or an RLIMIT_MEMLOCK above the process's size)"
                                    : std::string());
}

namespace {
std::atomic<bool> g_io_thread_realtime{true};
}  // namespace

void setIoThreadRealtime(bool realtime) { g_io_thread_realtime = realtime; }
bool ioThreadRealtime() { return g_io_thread_realtime; }

namespace {
// The CPUs the process may run on (its main thread's: a thread of its own
// may be held to one), lowest first; none when it may run on only one.
std::vector<int> processCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(::getpid(), sizeof set, &set) != 0 || CPU_COUNT(&set) < 2) return {};
  std::vector<int> cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  return cpus;
}
}  // namespace

std::optional<int> frameIoCpu() {
  const std::vector<int> cpus = processCpus();
  return cpus.empty() ? std::nullopt : std::optional<int>(cpus.back());
}

std::optional<int> commandCpu() {
  const std::vector<int> cpus = processCpus();
  return cpus.empty() ? std::nullopt : std::optional<int>(cpus.front());
}

bool holdThisThreadTo(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

void makeThisThreadNormal() {
  sched_param p{};
  p.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
}

bool ThreadScheduling::setNice(int nice) {
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  return ::setpriority(PRIO_PROCESS, tid, std::min(nice, 19)) == 0;
}

Scheduling ThreadScheduling::become(Scheduling s) {
  if (!base_nice_) {
    errno = 0;
    const int nice = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)));
    base_nice_ = errno == 0 ? nice : 0;
  }
  if (s == Scheduling::kFifo && fifo_refused_) s = Scheduling::kBelowProcess;
  if (s == current_) return current_;
  if (s == Scheduling::kFifo) {
    if (makeThisThreadRealtime(fifo_priority_)) {
      ++changes_;
      // Its nice level as the process's, for when it leaves SCHED_FIFO.
      if (current_ == Scheduling::kBelowProcess && setNice(*base_nice_)) ++changes_;
      current_ = Scheduling::kFifo;
      return current_;
    }
    fifo_refused_ = true;
    s = Scheduling::kBelowProcess;
    if (s == current_) return current_;
  }
  if (current_ == Scheduling::kFifo) {
    makeThisThreadNormal();
    ++changes_;
    current_ = Scheduling::kAsProcess;  // its nice level was the process's
    if (s == current_) return current_;
  }
  if (setNice(s == Scheduling::kBelowProcess ? *base_nice_ + kNiceBelowProcess : *base_nice_)) {
    ++changes_;
    current_ = s;
  }
  return current_;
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

void sleepThenSpinUntil(std::chrono::steady_clock::time_point t, std::chrono::steady_clock::duration spin) {
  sleepUntil(t - spin);
  while (std::chrono::steady_clock::now() < t) {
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
