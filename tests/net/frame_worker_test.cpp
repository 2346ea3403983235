// serve's frame worker (src/net/frame_worker.hpp) and the thread scheduling
// it keeps (ThreadScheduling, src/net/realtime.hpp): each frame's answer runs
// as that frame needs (a paced robot's under SCHED_FIFO with --realtime when
// the process may, else a few nice levels below the process; any other frame
// as the process does, also after paced ones), what follows the answer runs
// as the process does, and a scheduling asked for again changes nothing. The
// results are the policies and nice levels the work saw, never times.
#include <doctest/doctest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <thread>
#include <vector>

#include "src/net/frame_worker.hpp"
#include "src/net/realtime.hpp"

namespace quadtrack::net {
namespace {

// How the calling thread runs: its policy and nice level.
struct Seen {
  int policy = -1;
  int nice = 0;
  bool operator==(const Seen& o) const { return policy == o.policy && nice == o.nice; }
};
Seen seenHere() {
  Seen s;
  sched_param p{};
  pthread_getschedparam(pthread_self(), &s.policy, &p);
  errno = 0;
  s.nice = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)));
  return s;
}

// What a thread that runs as this test's threads do sees when it is in `s`.
Seen expected(Scheduling s, int base_nice) {
  if (s == Scheduling::kFifo) return {SCHED_FIFO, base_nice};
  return {SCHED_OTHER, s == Scheduling::kBelowProcess ? std::min(base_nice + kNiceBelowProcess, 19) : base_nice};
}

// May a thread take a lowered nice level back (root or CAP_SYS_NICE): the
// same privilege SCHED_FIFO needs here.
bool mayRaise() { return realtimeAllowed(); }

}  // namespace

TEST_CASE("a thread's scheduling changes only when another is asked for") {
  std::thread t([] {
    const int base = seenHere().nice;
    ThreadScheduling s(kFrameWorkPriority);
    CHECK(s.become(Scheduling::kAsProcess) == Scheduling::kAsProcess);
    CHECK(s.changes() == 0);
    const Scheduling fifo = s.become(Scheduling::kFifo);
    CHECK(fifo == (realtimeAllowed() ? Scheduling::kFifo : Scheduling::kBelowProcess));
    CHECK(seenHere() == expected(fifo, base));
    const int after_first = s.changes();
    CHECK(after_first == 1);
    CHECK(s.become(Scheduling::kFifo) == fifo);  // asked again: nothing changes
    CHECK(s.changes() == after_first);
    const Scheduling back = s.become(Scheduling::kAsProcess);
    if (mayRaise()) CHECK(back == Scheduling::kAsProcess);
    CHECK(seenHere() == expected(back, base));
    const Scheduling below = s.become(Scheduling::kBelowProcess);
    CHECK(below == Scheduling::kBelowProcess);
    CHECK(seenHere() == expected(below, base));
    if (mayRaise()) {
      CHECK(s.become(Scheduling::kFifo) == Scheduling::kFifo);
      CHECK(seenHere() == expected(Scheduling::kFifo, base));  // its nice level the process's again
      CHECK(s.become(Scheduling::kAsProcess) == Scheduling::kAsProcess);
      CHECK(seenHere() == expected(Scheduling::kAsProcess, base));
    }
  });
  t.join();
}

TEST_CASE("each frame's work runs as that frame needs: a lockstep frame after paced ones as the process does") {
  const int base = seenHere().nice;
  for (const bool realtime : {true, false}) {
    for (const bool with_log : {true, false}) {
      CAPTURE(realtime);
      CAPTURE(with_log);
      std::vector<Seen> answered, logged;
      FrameWorker<int> worker(
          realtime, [&answered] { answered.push_back(seenHere()); return static_cast<int>(answered.size()); },
          with_log ? std::function<void()>([&logged] { logged.push_back(seenHere()); }) : nullptr, [] {});
      const std::vector<bool> paced = {true, true, false, true, false, false};
      for (const bool p : paced) {
        auto job = worker.start(p);
        CHECK(job->outcome.get_future().get() > 0);
        job->done.get_future().get();
      }
      REQUIRE(answered.size() == paced.size());
      const Scheduling paced_need = realtime && realtimeAllowed() ? Scheduling::kFifo : Scheduling::kBelowProcess;
      for (std::size_t k = 0; k < paced.size(); ++k) {
        CAPTURE(k);
        // Without the privilege a lowered nice level is not taken back: the
        // frames after the first paced one then run below the process.
        if (paced[k])
          CHECK(answered[k] == expected(paced_need, base));
        else if (mayRaise())
          CHECK(answered[k] == expected(Scheduling::kAsProcess, base));
      }
      if (with_log && mayRaise()) {
        REQUIRE(logged.size() == paced.size());
        for (const Seen& s : logged) CHECK(s == expected(Scheduling::kAsProcess, base));
      }
      if (!with_log) CHECK(logged.empty());
    }
  }
}

}  // namespace quadtrack::net
