#pragma once
// Numbers in the human-readable output, one home for every library's reports
// (beside formatNumber, quadtrack/common/param_error.hpp: the shortest text
// that reads back as the same double, for exact values in messages).

#include <string>

namespace quadtrack {

/// `digits` significant digits, as an ostream prints with setprecision.
std::string formatSignificant(double value, int digits = 6);

/// `digits` decimals (std::fixed).
std::string formatFixed(double value, int digits);

/// `text` as a cell of a markdown table (the docs' key tables): a pipe would
/// end the cell, so it is escaped.
std::string markdownCell(const std::string& text);

}  // namespace quadtrack
