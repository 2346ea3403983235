#pragma once
// The files of `quadtrack walk` (docs/commands/walk.md): CSV tables of the
// recorded samples and the summary's "walk" object.

#include <nlohmann/json.hpp>
#include <string>

#include "quadtrack/walk/walk.hpp"

namespace quadtrack::io {

/// {"reached", "stable", "steps", "cycles", "duration", "final_distance",
///  "min_stability_margin", "min_margin_time", "first_unstable": {"t", "leg",
///  "margin"} | null, "max_tracking_error", "max_joint_speed",
///  "joint_limit_hits", "body_path_length", "gait": {"order", "duty_factor",
///  "cycle_time", "swing_height", "sway", ..., "step_length"}} (SI units; "leg"
/// a hip name, null with four feet down); step_length_m: the crab step length
/// the path was cut into (walkStepLength).
nlohmann::json walkJson(const RobotDescription& robot, const WalkResult& walk, double step_length_m);

struct OutputFormat;  // output_json.hpp
/// `walk --json` (walkJson; a component adds its sections: physics, closed_loop).
OutputFormat walkOutputFormat();

/// t, com_x, com_y, com_z, stance (the stance legs' names joined by '+'),
/// stance_count, margin.
std::string bodyCsv(const RobotDescription& robot, const WalkResult& walk);
/// t, then per leg <name>_{target_W_x,y,z, actual_W_x,y,z, target_H_x,y,z,
/// actual_H_x,y,z, error}.
std::string feetCsv(const RobotDescription& robot, const WalkResult& walk);
/// t, then per leg <name>_{q1, q2, q3, qdot1, qdot2, qdot3}.
std::string jointsCsv(const RobotDescription& robot, const WalkResult& walk);
/// leg, index, t_land, t_lift (empty: never), x, y, z, r, beta.
std::string footholdsCsv(const RobotDescription& robot, const WalkResult& walk);

}  // namespace quadtrack::io
