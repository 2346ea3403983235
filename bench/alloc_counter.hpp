#pragma once
// Counts heap allocations made by the benchmarked code (operator new is
// replaced in bench_main.cpp), reported as a benchmark counter.

#include <atomic>
#include <cstddef>

namespace quadtrack::bench {
extern std::atomic<std::size_t> g_allocations;
inline std::size_t allocations() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace quadtrack::bench
