#include <benchmark/benchmark.h>

#include "alloc_counter.hpp"
#include "quadtrack/mpi/mpi.hpp"

namespace {
// Under mpirun the ranks other than 0 run the same benchmarks (those that
// split work over ranks need every rank) and report nothing.
class SilentReporter : public benchmark::BenchmarkReporter {
 public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>&) override {}
};
}  // namespace

int main(int argc, char** argv) {
  quadtrack::mpi::init(&argc, &argv);
  benchmark::Initialize(&argc, argv);
  if (quadtrack::mpi::isRoot()) {
    benchmark::RunSpecifiedBenchmarks();
  } else {
    SilentReporter silent;
    benchmark::RunSpecifiedBenchmarks(&silent);
  }
  benchmark::Shutdown();
  return 0;
}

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
