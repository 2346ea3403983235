#pragma once
// Parallel loops over independent items: the tuners' worlds and step
// directions, the Lyapunov verifier's sample chunks and local searches.

#include <functional>

#include "quadtrack/common/stop.hpp"

namespace quadtrack {

/// Runs body(i) for i in [0, n) on up to `jobs` threads, the caller's among
/// them, handing out indices one at a time (plan times differ by orders of
/// magnitude between worlds). The worker threads are kept for later calls with
/// the same `jobs`; while they wait they poll briefly, yielding the CPU, and
/// then block, rather than spin: on a machine busy with other work, spinning
/// waiters (OpenMP's default) made two threads several times slower than one. The caller returns as
/// soon as every index is done, without waiting for idle workers to wake. The first exception a
/// body throws is rethrown once every index is done. Calls from several threads are served one at a
/// time; `body` must not call parallelFor itself.
void parallelFor(int n, int jobs, const std::function<void(int)>& body);

// Stop requests (requestStop, Stopped) are the core's (quadtrack/common/stop.hpp):
// once one was made, every parallelFor (in any thread) starts no further index
// and throws Stopped when the indices already running are done. It is how an
// interactive caller's Ctrl-C ends tuning, the Lyapunov verifier and
// certification within one index's work (docs/python.md): an evaluation
// stopped half-way is never recorded, so a tuning checkpoint keeps whole
// records only.

}  // namespace quadtrack
