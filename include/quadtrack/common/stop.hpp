#pragma once
// A process-wide stop request for long calls: an interactive caller's Ctrl-C
// (the Python module, docs/python.md "Long calls and Ctrl-C") ends them at
// their next stop point instead of when they finish. The stop points are
// parallelFor's indices (quadtrack/common/parallel.hpp) and the loops of the
// calls that are not built on it: the walk's control ticks (simulateWalk), the
// MuJoCo replay's, the reach envelope's directions, a certificate's lines, the
// generated worlds. Core (std only): the walk lives here and must see it.

#include <atomic>
#include <stdexcept>

namespace quadtrack {

/// What a call stopped at a stop point throws; nothing it would have returned
/// or written is left half-made by it (a tuning checkpoint keeps whole records).
class Stopped : public std::runtime_error {
 public:
  Stopped() : std::runtime_error("stopped on request") {}
};

/// Once requestStop() was called, every stop point (in any thread) throws
/// Stopped, until clearStopRequest(). Safe to call from any thread, a signal
/// handler included (one lock-free atomic flag); process-wide, like the signal
/// it stands for.
void requestStop();
void clearStopRequest();
bool stopRequested();

/// A stop point: throws Stopped when a stop was requested (one relaxed atomic
/// load, cheap enough for every control tick).
void throwIfStopRequested();

}  // namespace quadtrack
