#pragma once
// The animation of `quadtrack walk` (docs/commands/walk.md): a top view that follows the
// robot (body, legs, feet, the support polygon and the CoM, the path and the
// obstacles) with a map of the whole arena in a corner, encoded by OpenCV's
// VideoWriter (MPEG-4 part 2 in an .mp4). The first detail_s of the walk play
// at its own speed from the recorded samples; the rest is a time-lapse of one
// frame per gait cycle.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/walk/walk.hpp"

namespace quadtrack::vision {

struct WalkVideoParams {
  int width_px = 960;
  int height_px = 720;
  double fps = 50.0;
  double view_width_m = 0.9;  // floor width the follow view shows
  double detail_s = 12.0;     // walk time shown at its own speed
};

struct WalkVideoReport {
  bool written = false;
  std::string error;
  int frames = 0;
  double seconds = 0.0;  // playing time
};

/// Writes the video to `path` (through a temporary name, renamed when
/// complete). Failures (no encoder, unwritable folder, nothing recorded) are
/// reported, not thrown.
WalkVideoReport writeWalkAnimation(const std::string& path, const Scenario& scenario,
                                   const std::vector<Eigen::Vector2d>& path_W,
                                   const RobotDescription& robot, const WalkResult& walk,
                                   const WalkVideoParams& params = {});

}  // namespace quadtrack::vision
