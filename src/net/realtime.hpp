#pragma once
// The robot link's timing (docs/commands/serve.md "Timing"): the threads that
// move commands (serve's sender, sim's receiver, ZeroMQ's I/O thread) and the
// frame's work of a paced walk run under SCHED_FIFO when the process may
// (only when asked: serve --realtime, sim --realtime), so that a loaded
// machine's other work does not delay their wake-ups by a scheduler tick (a
// lone 100 Hz sleep loop at normal priority overshoots by 3-4 ms at p99 on the
// shared 2-core machine, under SCHED_FIFO by under 1 ms: bench/net_bench.cpp's
// BM_Net_pacing_jitter). They only ever wait on a socket or the clock, and do
// a frame's or a command's work at a time, so they cannot hold a core.
// Without the privilege (CAP_SYS_NICE or an RLIMIT_RTPRIO) they run as the
// process does.
//
// Internal to src/net (a plain C++ header; no ZeroMQ here).

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>

namespace quadtrack::net {

/// SCHED_FIFO priorities (1-99), all far below the kernel's own (50 and up):
/// the server's link thread (it sends each command at its due time) above
/// the robot's (it takes the commands off the wire; on one machine it also
/// moves the camera's frames, 3.7 MB each, which must not hold the server's
/// sender off both cores) above ZeroMQ's I/O thread above a paced sim's
/// steps (a step's physics and the commands it takes up; the camera draws on
/// a thread of its own at normal priority) above the frame's work.
constexpr int kServerLinkPriority = 30;
constexpr int kRobotLinkPriority = 20;
constexpr int kIoPriority = 19;
constexpr int kSimStepPriority = 15;
constexpr int kFrameWorkPriority = 10;

/// Whether this process may run threads under SCHED_FIFO: probed once, on a
/// thread of its own (nothing of the caller's changes).
bool realtimeAllowed();

/// Puts the calling thread under SCHED_FIFO at `priority`: nullopt when it
/// is, else why not in the system's words (nothing changed then).
std::optional<std::string> requestRealtime(int priority);

/// mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT): every page the process
/// has touched or touches later stays in memory (none of a real-time
/// thread's is swapped out and faulted back in). On fault, not at once: locking
/// every mapped page brought serve's RSS from 124 to 412 MB (its libraries'
/// and stacks' whole mappings), and the frames' memory is faulted in at the
/// start anyway (keepFrameMemory). nullopt when locked, else why not in the
/// system's words.
std::optional<std::string> lockMemory();

/// Whether ZeroMQ's I/O thread runs under SCHED_FIFO (at kIoPriority) when
/// the process may: yes unless told otherwise before the process's first
/// socket is made (it starts then); serve and sim ask only with --realtime.
void setIoThreadRealtime(bool realtime);
bool ioThreadRealtime();

/// The CPU that the frame connection's ZeroMQ I/O thread is held to under
/// SCHED_FIFO (src/net/transport.cpp): the last this process may run on;
/// nullopt when it may run on only one.
std::optional<int> frameIoCpu();

/// The CPU that the control connection's threads are held to under
/// SCHED_FIFO (its ZeroMQ I/O thread, src/net/transport.cpp; serve's sender
/// and sim's receiver, src/net/socket_thread.hpp): the first this process may
/// run on; nullopt when it may run on only one. A command's way is a chain of
/// wake-ups (the sender's ZeroMQ I/O thread, the receiver's, the receiver):
/// on one CPU each thread woken by a real-time thread about to wait runs
/// there next, where the kernel would otherwise place it on the other CPU,
/// and a thread in the kernel there holds it off (PREEMPT_NONE:
/// docs/commands/serve.md "Timing").
std::optional<int> commandCpu();

/// Holds the calling thread to `cpu`; false (nothing changed) when it may not.
bool holdThisThreadTo(int cpu);

/// Puts the calling thread under SCHED_FIFO at `priority` when allowed;
/// false, and nothing changed, otherwise.
bool makeThisThreadRealtime(int priority);

/// Back to the normal policy (SCHED_OTHER) for the calling thread.
void makeThisThreadNormal();

/// How a worker thread runs: as the process's threads do, a few nice levels
/// below them (kNiceBelowProcess), or under SCHED_FIFO.
enum class Scheduling { kAsProcess, kBelowProcess, kFifo };
constexpr int kNiceBelowProcess = 5;

/// One thread's scheduling as a state (serve's frame worker,
/// docs/commands/serve.md "Timing"): the thread's policy or nice level is
/// changed only when another state is asked for, and SCHED_FIFO once refused
/// is not asked for again (the thread runs below the process instead). Made
/// anywhere; become() is called on the thread it schedules, which must run
/// as the process's threads do at its first call.
class ThreadScheduling {
 public:
  explicit ThreadScheduling(int fifo_priority) : fifo_priority_(fifo_priority) {}
  /// Asks for `s`; returns what the thread runs as now (best effort: a nice
  /// level the thread may not take back leaves it below the process).
  Scheduling become(Scheduling s);
  /// Changes of policy or nice level made so far (the system calls that took).
  int changes() const { return changes_; }

 private:
  bool setNice(int nice);
  const int fifo_priority_;
  Scheduling current_ = Scheduling::kAsProcess;
  bool fifo_refused_ = false;
  std::optional<int> base_nice_;  // the thread's nice level at the first become()
  int changes_ = 0;
};

/// Sleeps until `t` on the monotonic clock (steady_clock's on Linux) with an
/// absolute clock_nanosleep: no drift from relative sleeps, and a signal only
/// shortens the wait (the caller looks at the clock).
void sleepUntil(std::chrono::steady_clock::time_point t);

/// Sleeps as sleepUntil to `spin` before `t`, then reads the clock until `t`:
/// a wake-up that comes late by less than `spin` still leaves on time, for
/// `spin` of CPU (docs/commands/serve.md "Timing": BM_Net_pacing_jitter_realtime).
void sleepThenSpinUntil(std::chrono::steady_clock::time_point t, std::chrono::steady_clock::duration spin);

/// Makes `frames` blocks of `frame_bytes` (camera frames and their copies)
/// ready before the first frame, and keeps them: large blocks come from the
/// heap (glibc's malloc would map each afresh and unmap it at its free), the
/// heap is not given back, all threads share it (one arena, as the blocks
/// move between threads: taken off the socket on one, decoded on another),
/// and its pages are faulted in now. Otherwise every copy of a frame faulted
/// in its 900 pages again (3.7 MB at 1280 x 960): on the shared development
/// VM 10-20 ms a copy for the first frames of a walk, and again whenever
/// malloc's threshold moved (docs/commands/serve.md "Timing"). For the
/// process: call it once, before the link's threads start.
void keepFrameMemory(std::size_t frame_bytes, int frames);

/// An eventfd: a thread waiting in a socket's poll (also on fd()) is woken
/// by signal() from another thread.
class Wakeup {
 public:
  Wakeup();
  ~Wakeup();
  Wakeup(const Wakeup&) = delete;
  Wakeup& operator=(const Wakeup&) = delete;
  int fd() const { return fd_; }
  void signal();
  /// Takes the signals given since the last clear().
  void clear();

 private:
  int fd_ = -1;
};

}  // namespace quadtrack::net
