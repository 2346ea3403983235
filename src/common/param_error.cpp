#include "quadtrack/common/param_error.hpp"

#include <cmath>
#include <cstdio>

namespace quadtrack {

std::string formatNumber(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

void requireFinite(std::string_view key, double value) {
  if (!std::isfinite(value)) throw ParamError(std::string(key), "a finite number", formatNumber(value));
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
