#pragma once
// The times the whole-schedule checks look at (checkReach, servoDemand).

#include <vector>

namespace quadtrack {

struct GaitSchedule;

/// Every multiple of `interval_s` up to the schedule's end, and every
/// touch-down, lift-off and swing apex, sorted. Throws ParamError
/// (reach_check_interval) for an interval that is not > 0.
std::vector<double> checkTimes(const GaitSchedule& schedule, double interval_s);

}  // namespace quadtrack
