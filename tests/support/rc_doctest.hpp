#pragma once
// rapidcheck properties inside doctest: a failing property (after shrinking)
// fails the test case and rapidcheck prints the minimal counterexample.

#include <doctest/doctest.h>
#include <rapidcheck.h>

#include <algorithm>
#include <iostream>
#include <string>

namespace quadtrack::test {

template <typename Property>
void checkProperty(const std::string& name, Property&& property) {
  const bool ok = rc::check(name, std::forward<Property>(property));
  CHECK_MESSAGE(ok, "property failed: " << name);
}

/// As checkProperty, with at most `max_cases` successful cases (fewer when
/// RC_PARAMS asks for fewer): for properties whose every case runs a solver.
template <typename Property>
void checkPropertyCases(const std::string& name, int max_cases, Property&& property) {
  rc::detail::TestParams params = rc::detail::configuration().testParams;
  params.maxSuccess = std::min(params.maxSuccess, max_cases);
  rc::detail::TestMetadata metadata;
  metadata.id = name;
  metadata.description = name;
  std::cerr << "\n- " << name << "\n";
  const rc::detail::TestResult result =
      rc::detail::checkTestable(std::forward<Property>(property), metadata, params);
  rc::detail::printResultMessage(result, std::cerr);
  std::cerr << "\n";
  CHECK_MESSAGE(result.template is<rc::detail::SuccessResult>(), "property failed: " << name);
}

}  // namespace quadtrack::test
