#include "src/vision/distance_transform.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

namespace quadtrack::vision {

namespace {

// Where two parabolas of a row's envelope cross: num / den (den > 0), or the
// envelope's ends at minus and plus infinity.
struct Breakpoint {
  enum class Kind { kMinusInfinity, kFraction, kPlusInfinity };
  Kind kind = Kind::kFraction;
  std::int64_t num = 0, den = 1;
};

// The squared distance of each pixel of a column to the nearest zero pixel
// of the column (either way), into g (row-major, cols wide).
void columnPass(const cv::Mat& mask, std::vector<std::int64_t>& g) {
  const int rows = mask.rows, cols = mask.cols;
  std::vector<std::optional<int>> above(static_cast<std::size_t>(rows));  // none: no zero above
  for (int x = 0; x < cols; ++x) {
    std::optional<int> last_zero;
    for (int y = 0; y < rows; ++y) {
      if (mask.at<std::uint8_t>(y, x) == 0) last_zero = y;
      above[static_cast<std::size_t>(y)] = last_zero ? std::optional<int>(y - *last_zero) : std::nullopt;
    }
    if (!last_zero) throw std::invalid_argument("exactDistanceTransform: a column without a zero pixel");
    last_zero.reset();
    for (int y = rows - 1; y >= 0; --y) {
      if (mask.at<std::uint8_t>(y, x) == 0) last_zero = y;
      const std::optional<int>& up = above[static_cast<std::size_t>(y)];
      const int d = !last_zero ? *up : !up ? *last_zero - y : std::min(*up, *last_zero - y);
      g[static_cast<std::size_t>(y) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(x)] =
          static_cast<std::int64_t>(d) * d;
    }
  }
}

}  // namespace

cv::Mat exactDistanceTransform(const cv::Mat& mask) {
  if (mask.type() != CV_8UC1 || mask.empty())
    throw std::invalid_argument("exactDistanceTransform: a non-empty 8-bit one-channel mask");
  const int rows = mask.rows, cols = mask.cols;
  std::vector<std::int64_t> g(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols));
  columnPass(mask, g);

  cv::Mat dt(rows, cols, CV_32F);
  std::vector<int> v(static_cast<std::size_t>(cols));  // the envelope's parabolas, by their vertex
  std::vector<Breakpoint> z(static_cast<std::size_t>(cols) + 1);
  for (int y = 0; y < rows; ++y) {
    const std::int64_t* f = g.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(cols);
    const auto height = [f](std::int64_t x) { return f[x] + x * x; };  // the parabola at x: f(x) + x^2
    int k = 0;
    v[0] = 0;
    z[0].kind = Breakpoint::Kind::kMinusInfinity;
    z[1].kind = Breakpoint::Kind::kPlusInfinity;
    for (int q = 1; q < cols; ++q) {
      for (;;) {
        const int p = v[static_cast<std::size_t>(k)];
        // The parabolas of p and q cross at s = num / den.
        const std::int64_t num = height(q) - height(p), den = 2 * static_cast<std::int64_t>(q - p);
        const Breakpoint& zk = z[static_cast<std::size_t>(k)];
        if (zk.kind == Breakpoint::Kind::kMinusInfinity || num * zk.den > zk.num * den) {
          ++k;
          v[static_cast<std::size_t>(k)] = q;
          z[static_cast<std::size_t>(k)] = {Breakpoint::Kind::kFraction, num, den};
          z[static_cast<std::size_t>(k) + 1].kind = Breakpoint::Kind::kPlusInfinity;
          break;
        }
        --k;  // q's parabola lies below p's wherever p's was lowest
      }
    }
    float* out = dt.ptr<float>(y);
    k = 0;
    for (int q = 0; q < cols; ++q) {
      for (;;) {
        const Breakpoint& next = z[static_cast<std::size_t>(k) + 1];
        if (next.kind == Breakpoint::Kind::kPlusInfinity || next.num >= static_cast<std::int64_t>(q) * next.den) break;
        ++k;
      }
      const std::int64_t p = v[static_cast<std::size_t>(k)];
      out[q] = std::sqrt(static_cast<float>((q - p) * (q - p) + f[p]));
    }
  }
  return dt;
}

}  // namespace quadtrack::vision
