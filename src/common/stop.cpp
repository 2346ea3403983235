#include "quadtrack/common/stop.hpp"

namespace quadtrack {

namespace {
std::atomic<bool> stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "requestStop must be signal-safe");
}  // namespace

void requestStop() { stop_requested.store(true); }
void clearStopRequest() { stop_requested.store(false); }
bool stopRequested() { return stop_requested.load(std::memory_order_relaxed); }

void throwIfStopRequested() {
  if (stop_requested.load(std::memory_order_relaxed)) throw Stopped();
}

}  // namespace quadtrack
