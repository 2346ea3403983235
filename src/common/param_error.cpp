#include "quadtrack/common/param_error.hpp"

#include "quadtrack/common/bounds.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace quadtrack {

std::string formatNumber(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // The shortest text (up to 15 significant digits) that reads back as the
  // same double: a bound and a value that misses it by more than rounding
  // never print alike, and a computed 0.08512499999999999 prints as 0.085125.
  // At least the integer digits, so that 200 prints as 200, not 2e+02.
  const double magnitude = std::abs(value);
  const int first = magnitude >= 1.0 && magnitude < 1e15
                        ? static_cast<int>(std::floor(std::log10(magnitude))) + 1
                        : 1;
  char buffer[32];
  for (int digits = first; digits < 15; ++digits) {
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
    if (std::strtod(buffer, nullptr) == value) return buffer;
  }
  std::snprintf(buffer, sizeof buffer, "%.15g", value);
  return buffer;
}

void requireFinite(std::string_view key, double value) {
  if (!std::isfinite(value)) throw ParamError(std::string(key), "a finite number", formatNumber(value));
}

void requireCoordinate(std::string_view key, double value) {
  if (!std::isfinite(value) || std::abs(value) > kMaxCoordinate_m)
    throw ParamError(std::string(key), kCoordinateText, formatNumber(value));
}

void requireLength(std::string_view key, double value) {
  if (!std::isfinite(value) || value < 0.0 || value > kMaxLength_m)
    throw ParamError(std::string(key), kLengthText, formatNumber(value));
}

void requirePositive(std::string_view key, double value) {
  if (!std::isfinite(value) || value <= 0.0)
    throw ParamError(std::string(key), "a finite number > 0", formatNumber(value));
}

void requireNonNegative(std::string_view key, double value) {
  if (!std::isfinite(value) || value < 0.0)
    throw ParamError(std::string(key), "a finite number >= 0", formatNumber(value));
}

}  // namespace quadtrack
