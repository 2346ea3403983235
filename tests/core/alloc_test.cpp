// Allocation counting needs its own binary: it replaces the global operator new.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/plan/planner.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("the descent loop allocates nothing: allocations per plan do not grow with iterations") {
  quadtrack::Scenario s = quadtrack::paper::scenario();
  const quadtrack::PotentialField field = quadtrack::makeField(s);
  const auto count = [&](int max_iterations) {
    s.planner.max_iterations = max_iterations;
    const long before = g_allocations.load();
    const quadtrack::PlanResult r = quadtrack::plan(field, s.planner, s.start_W);
    const long used = g_allocations.load() - before;
    CHECK(r.iterations == max_iterations);
    return used;
  };
  const long few = count(10);
  const long many = count(700);
  CHECK(few == many);
  // The reservation and the final shrink: plan()'s validate() allocates
  // nothing (fields::Path builds a key's text only for a message).
  CHECK(many <= 2);
}
