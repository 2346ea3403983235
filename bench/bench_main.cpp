#include <benchmark/benchmark.h>

#include "alloc_counter.hpp"

BENCHMARK_MAIN();

#include <cstdlib>
#include <new>

namespace quadtrack::bench {
std::atomic<std::size_t> g_allocations{0};
}

void* operator new(std::size_t size) {
  quadtrack::bench::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
