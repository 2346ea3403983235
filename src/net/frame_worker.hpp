#pragma once
// serve's frame worker: one thread for the whole run (a BoundedWorker),
// handed one frame at a time (docs/commands/serve.md "Timing"). A frame's work
// up to its commands runs as the frame needs: a paced robot's under
// SCHED_FIFO with --realtime when the process may (below the link's thread;
// src/net/realtime.hpp), or else a few nice levels below the thread that
// sends the commands (on a loaded machine the sender's wake-ups at the due
// times are what a robot without a buffer feels; the frame's work can take a
// little longer: a newer frame then waits, or is dropped); any other frame's
// (a lockstep robot's, whose work is all there is) as the process does. What
// follows the commands (the log's video) runs as the process does. Between
// frames the thread stays as its last frame needed: a thread at normal
// priority (nice 15 in the docs' paced walks) that a frame wakes waits for a
// core before it could raise its priority (latency_ms p99 6-30 ms, against
// 2-4 ms for a thread started under the main thread's SCHED_FIFO), and a run
// of frames with the same need changes nothing (ThreadScheduling). A thread
// made per frame (as std::async did) cost a clone, a new stack's page faults
// and the scheduler's placing of a new thread on every frame.
//
// Internal to src/net (a plain C++ header).

#include <exception>
#include <functional>
#include <future>
#include <memory>
#include <utility>

#include "src/net/bounded_worker.hpp"
#include "src/net/realtime.hpp"

namespace quadtrack::net {

template <class Outcome>
class FrameWorker {
 public:
  struct Job {
    std::promise<Outcome> outcome;  // the frame's commands
    std::promise<void> done;        // the whole of the frame's work
  };
  /// realtime: a paced robot's frames under SCHED_FIFO (serve --realtime).
  /// answer: the frame's commands; after: the rest of its work (the log;
  /// empty for none). notify: called once the outcome is in and once the
  /// work is done.
  FrameWorker(bool realtime, std::function<Outcome()> answer, std::function<void()> after,
              std::function<void()> notify)
      : realtime_(realtime), answer_(std::move(answer)), after_(std::move(after)), notify_(std::move(notify)) {}
  /// Starts the work on the frame the answer and after functions look at.
  /// paced: a paced robot's frame (its commands go at their due times).
  std::shared_ptr<Job> start(bool paced) {
    auto job = std::make_shared<Job>();
    worker_.post([this, job, paced] { run(*job, paced); });
    return job;
  }
 private:
  void run(Job& job, bool paced) {
    const Scheduling need = !paced ? Scheduling::kAsProcess : realtime_ ? Scheduling::kFifo : Scheduling::kBelowProcess;
    const Scheduling answering = scheduling_.become(need);
    try {
      job.outcome.set_value(answer_());
    } catch (...) {
      job.outcome.set_exception(std::current_exception());
      job.done.set_value();
      notify_();
      return;
    }
    notify_();  // before the priority drops: a loaded machine would hold this thread there
    if (after_) {
      scheduling_.become(Scheduling::kAsProcess);
      after_();
      scheduling_.become(answering);  // to wait for the next frame as this one needed
    }
    job.done.set_value();
    notify_();
  }
  const bool realtime_;
  const std::function<Outcome()> answer_;
  const std::function<void()> after_, notify_;
  ThreadScheduling scheduling_{kFrameWorkPriority};  // the worker's
  BoundedWorker worker_{1};  // last: its thread sees the members above made
};

}  // namespace quadtrack::net
