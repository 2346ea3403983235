// The walk's stop point (quadtrack/common/stop.hpp): a stop request ends a walk
// at its next control tick with Stopped (how the Python module's Ctrl-C ends
// qt.walk, docs/python.md), and once cleared the same walk runs to its end.

#include <doctest/doctest.h>

#include "quadtrack/common/stop.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "quadtrack/walk/walk.hpp"

using namespace quadtrack;

TEST_CASE("a stop request ends a walk with Stopped, and the walk runs to its end once it is cleared") {
  const WalkPlan plan = straightWalkPlan(10, 0.02, 0.0);
  requestStop();
  CHECK_THROWS_AS(simulateWalk(defaultRobot(), plan), Stopped);
  CHECK(stopRequested());
  clearStopRequest();
  const WalkResult w = simulateWalk(defaultRobot(), plan);
  CHECK(w.status == WalkStatus::kCompleted);
  CHECK(w.control_samples > 1);
}
