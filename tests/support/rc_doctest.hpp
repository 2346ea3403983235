#pragma once
// rapidcheck properties inside doctest: a failing property (after shrinking)
// fails the test case and rapidcheck prints the minimal counterexample.

#include <doctest/doctest.h>
#include <rapidcheck.h>

#include <string>

namespace quadtrack::test {

template <typename Property>
void checkProperty(const std::string& name, Property&& property) {
  const bool ok = rc::check(name, std::forward<Property>(property));
  CHECK_MESSAGE(ok, "property failed: " << name);
}

}  // namespace quadtrack::test
