#pragma once
// The reach envelope's figure for `quadtrack reach --out` (gnuplot, app's runner).

#include <string>
#include <vector>

#include "quadtrack/app/gnuplot.hpp"
#include "quadtrack/leg/robot.hpp"
#include "quadtrack/verify/reach.hpp"

namespace quadtrack::verify {

/// reach_envelope.png in `out_dir`: a polar plot of r_max(beta) (each leg's and
/// their minimum for a robot) with the checked steps (if any) over it; the
/// script and data go to out_dir/plot/; the report names files under
/// `display_dir` (the folder out_dir becomes).
app::FigureReport drawEnvelope(const std::string& out_dir, const ReachEnvelope& envelope,
                               const std::vector<ReachEnvelope>& per_leg, const RobotParams& robot,
                               const StepCheckResult* check, const std::string& display_dir);

/// The figure's file name.
const char* envelopeFigureName();

}  // namespace quadtrack::verify
