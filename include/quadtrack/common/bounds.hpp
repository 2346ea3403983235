#pragma once
// Physical bounds that more than one core concept checks its input against.
// Each says why it is where it is; docs/formats.md lists them for users.

namespace quadtrack {

/// The shortest crab step length a scenario may ask for (0.1 mm, below any
/// leg's accuracy; shorter is a unit slip, e.g. centimetres read as metres / 1e4).
constexpr double kMinStepLength_m = 1e-4;

}  // namespace quadtrack
