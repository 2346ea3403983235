#pragma once
// Figures of the paper (Figs. 5-10) drawn by gnuplot from the CSV results.

#include <string>
#include <vector>

#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/plan/scenario.hpp"

namespace quadtrack::app {

/// Writes `plot/field_grid.dat`, `plot/path_u.dat`, `plot/leg_pose.dat` and
/// `plot/figures.gp` into `out_dir` and runs gnuplot on them, which also reads
/// path.csv, steps.csv and leg_step.csv from `out_dir` (written before). PNGs
/// appear only when gnuplot succeeds (each is drawn to a temporary name and
/// renamed). `display_dir` (default `out_dir`) is the folder named in the
/// report, for a staging folder that becomes `display_dir`. Throws
/// io::InputError when the folder cannot be written; a missing or failing
/// gnuplot is reported in the result, not thrown.
FigureReport drawFigures(const std::string& out_dir, const Scenario& scenario,
                         const std::vector<Eigen::Vector2d>& path_W, const LegParams& leg,
                         const TrackResult& step, const std::string& display_dir = "");

/// The PNG names, in paper order.
const std::vector<std::string>& figureNames();

/// The files under plot/ that drawFigures writes (relative to `out_dir`).
const std::vector<std::string>& figureDataNames();

}  // namespace quadtrack::app
