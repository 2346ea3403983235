#include "quadtrack/common/format.hpp"

#include <iomanip>
#include <sstream>

namespace quadtrack {

std::string formatSignificant(double value, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << value;
  return s.str();
}

std::string formatFixed(double value, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << value;
  return s.str();
}

}  // namespace quadtrack
