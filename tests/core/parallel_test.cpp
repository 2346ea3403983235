#include "quadtrack/common/parallel.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

using quadtrack::parallelFor;

TEST_CASE("parallelFor runs every index exactly once, whatever the thread count, call after call") {
  for (int jobs : {1, 2, 3, 8}) {
    for (int n : {0, 1, 2, 5, 200}) {
      for (int repeat = 0; repeat < 3; ++repeat) {
        std::vector<std::atomic<int>> runs(static_cast<std::size_t>(n));
        parallelFor(n, jobs, [&](int i) { runs[static_cast<std::size_t>(i)].fetch_add(1); });
        for (int i = 0; i < n; ++i) {
          CAPTURE(jobs);
          CAPTURE(n);
          CHECK(runs[static_cast<std::size_t>(i)].load() == 1);
        }
      }
    }
  }
}

TEST_CASE("parallelFor uses more than one thread and rethrows a body's exception after the rest") {
  // Each body waits (up to 10 s, for a loaded machine) until two run at once.
  std::atomic<int> in_flight{0}, most{0};
  parallelFor(8, 2, [&](int) {
    const int now = in_flight.fetch_add(1) + 1;
    int seen = most.load();
    while (now > seen && !most.compare_exchange_weak(seen, now)) {
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (most.load() < 2 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    in_flight.fetch_sub(1);
  });
  CHECK(most.load() == 2);

  std::atomic<int> ran{0};
  CHECK_THROWS_WITH_AS(parallelFor(50, 2,
                                   [&](int i) {
                                     ran.fetch_add(1);
                                     if (i == 7) throw std::runtime_error("world 7");
                                   }),
                       "world 7", std::runtime_error);
  CHECK(ran.load() == 50);
}

TEST_CASE("parallelFor serves callers on several threads one at a time") {
  std::atomic<long> sum{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 3; ++c)
    callers.emplace_back([&] { parallelFor(100, 2, [&](int i) { sum.fetch_add(i); }); });
  for (std::thread& t : callers) t.join();
  CHECK(sum.load() == 3 * 4950);
}

TEST_CASE("parallelFor starts no index after requestStop and throws Stopped until the request is cleared") {
  for (int jobs : {1, 2}) {
    CAPTURE(jobs);
    std::atomic<int> ran{0};
    CHECK_THROWS_AS(parallelFor(1000, jobs,
                                [&](int i) {
                                  ran.fetch_add(1);
                                  if (i == 3) quadtrack::requestStop();
                                }),
                    quadtrack::Stopped);
    // Index 3 asked; after it, at most the index the other thread already checked the flag for.
    CHECK(ran.load() <= 4 + jobs);
    CHECK(quadtrack::stopRequested());
    CHECK_THROWS_AS(parallelFor(5, jobs, [&](int) { ran.fetch_add(1); }), quadtrack::Stopped);
    quadtrack::clearStopRequest();
    std::atomic<int> after{0};
    parallelFor(5, jobs, [&](int) { after.fetch_add(1); });
    CHECK(after.load() == 5);
  }
}
