// The robot link's timing primitives (src/net/realtime.hpp) and what the
// transport gives the link's threads (net/transport.hpp): an absolute sleep
// never returns early, a Wakeup ends a socket's wait, a message carries when
// it was taken off the socket, a frame's bytes handed over without a copy
// arrive whole, SCHED_FIFO is asked only where it is allowed (a request says
// why it was refused, as does a memory lock), the control connection's
// real-time thread is held to one CPU, a spun sleep ends at its time,
// and a frame's memory, once kept, is neither mapped afresh nor faulted in
// again. No test
// times anything (bench/net_bench.cpp does): the bounds are orderings.
#include <doctest/doctest.h>
#include <malloc.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "quadtrack/net/transport.hpp"
#include "src/net/realtime.hpp"
#include "src/net/socket_thread.hpp"
#include "support/scratch.hpp"

namespace quadtrack::net {
namespace {

using Clock = std::chrono::steady_clock;

std::string realtimeTestEndpoint(const std::string& name) {
  return "ipc://" + test::scratchPath(name + "-" + std::to_string(::getpid())).string();
}

// A port and a link that has said hello (its connection completes in the background).
void connectLinkToPort(Port& port, Link& link) {
  bool sent = false;
  for (int k = 0; k < 200 && !sent; ++k) {
    sent = link.sendRaw(kHelloKind, "");
    if (!sent) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  REQUIRE(sent);
  for (int k = 0; k < 100 && !port.hasPeer(); ++k) port.receive(20);
  REQUIRE(port.hasPeer());
}

// AddressSanitizer's allocator is not glibc's: its mallopt options do nothing there.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kGlibcMalloc = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kGlibcMalloc = false;
#else
constexpr bool kGlibcMalloc = true;
#endif
#else
constexpr bool kGlibcMalloc = true;
#endif

long minorFaultsOfThisThread() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_minflt;
}

}  // namespace

TEST_CASE("sleepUntil returns at or after its time, and at once for a time past") {
  for (const auto wait : {std::chrono::microseconds(300), std::chrono::microseconds(2500)}) {
    const Clock::time_point until = Clock::now() + wait;
    sleepUntil(until);
    CHECK(Clock::now() >= until);
  }
  const Clock::time_point before = Clock::now();
  sleepUntil(before - std::chrono::seconds(1));
  CHECK(Clock::now() - before < std::chrono::seconds(1));
}

TEST_CASE("a Wakeup ends a socket's wait early, and a message carries when it was taken off the socket") {
  const std::string endpoint = realtimeTestEndpoint("wake");
  Port port("--bind", endpoint);
  Link link("--connect", endpoint);
  connectLinkToPort(port, link);
  Wakeup wake;
  std::thread waker([&wake] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    wake.signal();
  });
  const Clock::time_point t0 = Clock::now();
  CHECK_FALSE(link.receive(30000, wake.fd()));  // woken, long before the timeout
  CHECK(Clock::now() - t0 < std::chrono::seconds(30));
  waker.join();
  wake.clear();
  CHECK_FALSE(link.receive(0, wake.fd()));  // cleared: nothing to wake it, nothing arrived

  const Clock::time_point sent_at = Clock::now();
  REQUIRE(port.sendToLast(MessageKind::kStop, encode(StopMsg{Header{1, 1, 0.0}, "goal"})));
  const std::optional<Received> r = link.receive(2000, wake.fd());
  const Clock::time_point returned = Clock::now();
  REQUIRE(r);
  CHECK(r->kind == "stop");
  CHECK(r->arrived >= sent_at);
  CHECK(r->arrived <= returned);
}

TEST_CASE("bytes handed to the port without a copy arrive whole") {
  const std::string endpoint = realtimeTestEndpoint("owned");
  Port port("--bind", endpoint);
  Link link("--connect", endpoint);
  connectLinkToPort(port, link);
  std::string frame(3 << 20, '\0');
  for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<char>((i * 131) % 251);
  const std::string expected = frame;
  REQUIRE(port.sendToLast(MessageKind::kCameraFrame, std::move(frame)));
  const std::optional<Received> r = link.receive(5000);
  REQUIRE(r);
  CHECK(r->kind == "frame");
  CHECK(r->bytes == expected);
}

TEST_CASE("SCHED_FIFO is taken exactly when the process may, and given back") {
  std::thread t([] {
    const bool realtime = makeThisThreadRealtime(kRobotLinkPriority);
    CHECK(realtime == realtimeAllowed());
    int policy = -1;
    sched_param p{};
    REQUIRE(pthread_getschedparam(pthread_self(), &policy, &p) == 0);
    CHECK(policy == (realtime ? SCHED_FIFO : SCHED_OTHER));
    if (realtime) CHECK(p.sched_priority == kRobotLinkPriority);
    makeThisThreadNormal();
    REQUIRE(pthread_getschedparam(pthread_self(), &policy, &p) == 0);
    CHECK(policy == SCHED_OTHER);
  });
  t.join();
}

TEST_CASE("a real-time request is granted exactly when the process may and says why not otherwise") {
  std::thread t([] {
    const std::optional<std::string> refused = requestRealtime(kServerLinkPriority);
    CHECK(!refused == realtimeAllowed());
    int policy = -1;
    sched_param p{};
    REQUIRE(pthread_getschedparam(pthread_self(), &policy, &p) == 0);
    CHECK(policy == (refused ? SCHED_OTHER : SCHED_FIFO));
    if (refused) CHECK(refused->find("SCHED_FIFO at priority " + std::to_string(kServerLinkPriority) + ": ") == 0);
    makeThisThreadNormal();
    // A priority SCHED_FIFO does not have: refused whatever the privilege, nothing changed.
    const std::optional<std::string> invalid = requestRealtime(0);
    REQUIRE(invalid);
    CHECK(invalid->find("SCHED_FIFO at priority 0: ") == 0);
    REQUIRE(pthread_getschedparam(pthread_self(), &policy, &p) == 0);
    CHECK(policy == SCHED_OTHER);
  });
  t.join();
}

TEST_CASE("a socket thread without a priority runs as the process does and one with an invalid priority says why") {
  const std::string endpoint = realtimeTestEndpoint("norealtime");
  SocketThread<Port> none(std::nullopt, InboxLimits{}, {}, {}, "--bind", endpoint);
  CHECK_FALSE(none.realtimeRefused());
  CHECK(none.call([](Port&) {
    int policy = -1;
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy, &p);
    return policy;
  }) == SCHED_OTHER);
  SocketThread<Port> invalid(0, InboxLimits{}, {}, {}, "--bind", endpoint + "-0");
  const std::optional<std::string> why = invalid.realtimeRefused();
  REQUIRE(why);
  CHECK(why->find("SCHED_FIFO at priority 0: ") == 0);
}

// Under SCHED_FIFO a command's wake-ups stay on one CPU (commandCpu), the
// frames' I/O on another (frameIoCpu); a thread that is not real-time is not
// held anywhere (it would only lose the CPUs it may use).
TEST_CASE("a control connection's real-time socket thread is held to the command CPU and no other thread is") {
  const auto cpusOfThisThread = [] {
    cpu_set_t set;
    CPU_ZERO(&set);
    REQUIRE(pthread_getaffinity_np(pthread_self(), sizeof set, &set) == 0);
    std::vector<int> cpus;
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
      if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
    return cpus;
  };
  const std::vector<int> process = cpusOfThisThread();
  CHECK(commandCpu().has_value() == (process.size() > 1));
  CHECK(frameIoCpu().has_value() == (process.size() > 1));
  if (commandCpu()) {
    CHECK(*commandCpu() == process.front());
    CHECK(*frameIoCpu() == process.back());
  }
  const std::string endpoint = realtimeTestEndpoint("held");
  SocketThread<Port> control(kRobotLinkPriority, InboxLimits{}, {}, {}, "--bind", endpoint);
  SocketThread<Port> frames(kRobotLinkPriority, InboxLimits{}, {}, {}, "--bind", endpoint + ".frames",
                            Port::robotFrames());
  SocketThread<Port> normal(std::nullopt, InboxLimits{}, {}, {}, "--bind", endpoint + "-normal");
  const bool fifo = !control.realtimeRefused();
  CHECK(fifo == realtimeAllowed());
  const std::vector<int> held = control.call([&](Port&) { return cpusOfThisThread(); });
  if (fifo && commandCpu())
    CHECK(held == std::vector<int>{*commandCpu()});
  else
    CHECK(held == process);
  CHECK(frames.call([&](Port&) { return cpusOfThisThread(); }) == process);
  CHECK(normal.call([&](Port&) { return cpusOfThisThread(); }) == process);
}

TEST_CASE("locking the memory is granted or refused with the system's reason") {
  // In a child: the lock (current and future pages) is the whole process's.
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    const std::optional<std::string> refused = lockMemory();
    ::_exit(!refused ? 0 : refused->find("mlockall: ") == 0 ? 1 : 2);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) != 2);
}

TEST_CASE("a sleep with a final spin never returns before its time") {
  for (int k = 0; k < 20; ++k) {
    const Clock::time_point t = Clock::now() + std::chrono::microseconds(300 + 50 * k);
    sleepThenSpinUntil(t, std::chrono::microseconds(250));
    CHECK(Clock::now() >= t);
  }
}

TEST_CASE("kept frame memory: a frame's block comes from the heap, its pages already there, and stays after its free") {
  if (!kGlibcMalloc) return;
  constexpr std::size_t kFrameBytes = 1280 * 960 * 3;
  keepFrameMemory(kFrameBytes, 2);
  const struct mallinfo2 before = mallinfo2();
  const long faults_before = minorFaultsOfThisThread();
  // Through a volatile pointer, a store a page: as a frame's copy touches them.
  volatile char* block = static_cast<volatile char*>(std::malloc(kFrameBytes));
  REQUIRE(const_cast<char*>(block) != nullptr);
  for (std::size_t k = 0; k < kFrameBytes; k += 4096) block[k] = 1;
  const long faults = minorFaultsOfThisThread() - faults_before;
  const struct mallinfo2 during = mallinfo2();
  std::free(const_cast<char*>(block));
  const struct mallinfo2 after = mallinfo2();
  CHECK(during.hblks == before.hblks);  // not a mapping of its own
  CHECK(faults < static_cast<long>(kFrameBytes / 4096 / 10));  // 900 pages, nearly none faulted in again
  CHECK(after.arena == during.arena);  // the heap is not given back
}

}  // namespace quadtrack::net
