#pragma once
// Physical bounds that more than one core concept checks its input against.
// Each says why it is where it is; docs/formats.md lists them for users.

#include <cstddef>
#include <string_view>

namespace quadtrack {

/// The largest |coordinate| of a position, in the world or a hip frame (10 km):
/// beyond any arena, and far inside the range where squares and sums of
/// coordinates stay exact enough for the planner, Ipopt and Ceres (a start at
/// 1e154 m squares to inf).
constexpr double kMaxCoordinate_m = 1e4;

/// The longest length a description may hold: a link, a radius, a step, an
/// influence distance (1 km; a quadruped's are below 10 m).
constexpr double kMaxLength_m = 1e3;

/// The most obstacles a world may hold: planning costs time linear in their
/// number per iteration (10 000 plan in about a second; 200 000 took 7.5 s).
constexpr std::size_t kMaxObstacles = 10000;

/// The shortest crab step length a scenario may ask for (0.1 mm, below any
/// leg's accuracy; shorter is a unit slip, e.g. centimetres read as metres / 1e4).
constexpr double kMinStepLength_m = 1e-4;

/// The frame rates a camera can have: one frame a second to 1 kHz (the
/// fastest machine-vision cameras). Each frame is rendered and detected, so
/// 1e9 Hz would ask for billions of frames a simulated second (1e300 Hz
/// passed 8 GB in a minute), and 1e-9 Hz never sees the robot move.
constexpr double kMinFrameRate_Hz = 1.0;
constexpr double kMaxFrameRate_Hz = 1000.0;

/// The expected text of a value beyond kMaxCoordinate_m, and of kMaxLength_m.
inline constexpr const char kCoordinateText[] =
    "a coordinate within +-10000 m (docs/formats.md, Limits)";
inline constexpr const char kLengthText[] = "a length in [0, 1000] m (docs/formats.md, Limits)";
inline constexpr const char kObstacleCountText[] =
    "at most 10000 obstacles (docs/formats.md, Limits)";
inline constexpr const char kFrameRateText[] =
    "a frame rate in [1, 1000] Hz (docs/formats.md, Limits)";

/// Throws ParamError naming `key` unless `value` is finite with |value| <= kMaxCoordinate_m.
void requireCoordinate(std::string_view key, double value);
/// Throws ParamError naming `key` unless `value` is finite, >= 0 and <= kMaxLength_m.
void requireLength(std::string_view key, double value);

}  // namespace quadtrack
