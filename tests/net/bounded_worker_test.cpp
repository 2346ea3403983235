// One worker thread with a bounded queue (src/net/bounded_worker.hpp), serve's
// log of the frames and sim's camera: tasks run on its thread in order; the
// owner waits for room past the capacity; what a task throws comes back to the
// owner and the tasks behind it are dropped; stop() runs what was handed over.
// No test times anything: a closed gate holds the worker, and what the owner
// could do meanwhile is an ordering or a count.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "src/net/bounded_worker.hpp"

namespace quadtrack::net {
namespace {

// A gate the worker's first task waits at, so that the owner's next steps
// happen while the worker is busy.
struct Gate {
  std::promise<void> open;
  std::shared_future<void> opened = open.get_future().share();
  std::promise<void> reached;
};

}  // namespace

TEST_CASE("a bounded worker runs the tasks on its own thread in the order they were handed over") {
  constexpr int kTasks = 50;
  BoundedWorker worker(3);
  std::mutex mutex;
  std::vector<int> order;
  std::vector<std::thread::id> threads;
  for (int i = 0; i < kTasks; ++i)
    worker.post([i, &mutex, &order, &threads] {
      std::lock_guard<std::mutex> lock(mutex);
      order.push_back(i);
      threads.push_back(std::this_thread::get_id());
    });
  worker.drain();
  std::vector<int> expected;
  for (int i = 0; i < kTasks; ++i) expected.push_back(i);
  CHECK(order == expected);
  const bool on_the_owner = std::find(threads.begin(), threads.end(), std::this_thread::get_id()) != threads.end();
  const bool on_one_thread = std::count(threads.begin(), threads.end(), threads.front()) == kTasks;
  CHECK_FALSE(on_the_owner);
  CHECK(on_one_thread);
}

TEST_CASE("a bounded worker's owner waits for room once capacity tasks are unfinished") {
  constexpr std::size_t kCapacity = 2;
  BoundedWorker worker(kCapacity);
  Gate gate;
  std::atomic<int> ran{0};
  worker.post([&] {
    gate.reached.set_value();
    gate.opened.wait();
    ++ran;
  });
  gate.reached.get_future().wait();  // the first task runs: it holds its room
  worker.post([&] { ++ran; });       // the second room
  std::atomic<bool> third_handed_over{false};
  std::thread owner([&] {
    worker.post([&] { ++ran; });
    third_handed_over = true;
  });
  // The third waits while the gate holds both rooms; a while of looking finds it waiting still.
  for (int k = 0; k < 20; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    CHECK_FALSE(third_handed_over.load());
  }
  CHECK(ran.load() == 0);
  gate.open.set_value();
  owner.join();
  CHECK(third_handed_over.load());
  worker.drain();
  CHECK(ran.load() == 3);
}

TEST_CASE("what a bounded worker's task throws reaches the owner once and the tasks behind it are dropped") {
  BoundedWorker worker(4);
  Gate gate;
  std::atomic<int> ran{0};
  worker.post([&] {
    gate.opened.wait();
    throw std::runtime_error("thrown on the worker");
  });
  worker.post([&] { ++ran; });  // behind the one that throws: dropped
  gate.open.set_value();
  CHECK_THROWS_WITH(worker.drain(), "thrown on the worker");
  CHECK(ran.load() == 0);
  worker.drain();  // thrown once
  // The worker runs on: a new task runs, and a later throw comes back too.
  worker.post([&] { ++ran; });
  worker.drain();
  CHECK(ran.load() == 1);
  worker.post([] { throw std::invalid_argument("second"); });
  CHECK_THROWS_AS(worker.drain(), std::invalid_argument);
}

TEST_CASE("a bounded worker's later post throws what an earlier task threw and does not hand its task over") {
  BoundedWorker worker(1);
  worker.post([] { throw std::runtime_error("first"); });
  std::atomic<bool> ran{false};
  // With a capacity of one the post waits for the throwing task to finish, then throws its error.
  CHECK_THROWS_WITH(worker.post([&] { ran = true; }), "first");
  worker.drain();
  CHECK_FALSE(ran.load());
}

TEST_CASE("a bounded worker's stop runs what was handed over and ends its thread") {
  BoundedWorker worker(8);
  Gate gate;
  std::atomic<int> ran{0};
  worker.post([&] {
    gate.opened.wait();
    ++ran;
  });
  for (int i = 0; i < 5; ++i) worker.post([&] { ++ran; });
  gate.open.set_value();
  worker.stop();
  CHECK(ran.load() == 6);
  worker.stop();  // stopping again is nothing
  CHECK_THROWS_AS(worker.post([] {}), std::logic_error);
  worker.drain();  // nothing unfinished, nothing thrown
}

TEST_CASE("a bounded worker keeps what a task threw before its stop for a drain") {
  BoundedWorker worker(2);
  worker.post([] { throw std::runtime_error("before the stop"); });
  worker.stop();
  CHECK_THROWS_WITH(worker.drain(), "before the stop");
}

TEST_CASE("a bounded worker needs a capacity of at least one") {
  CHECK_THROWS_AS(BoundedWorker(0), std::logic_error);
}

}  // namespace quadtrack::net
