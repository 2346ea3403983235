#pragma once
// How doctest prints quadtrack's enums in failure messages.

#include <doctest/doctest.h>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/plan/planner.hpp"

namespace doctest {
template <>
struct StringMaker<quadtrack::PlanStatus> {
  static String convert(quadtrack::PlanStatus s) { return quadtrack::statusName(s); }
};
template <>
struct StringMaker<quadtrack::Integrator> {
  static String convert(quadtrack::Integrator i) { return quadtrack::integratorName(i); }
};
}  // namespace doctest
