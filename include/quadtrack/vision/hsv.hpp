#pragma once
// One pixel's 8-bit HSV, bit for bit what cv::cvtColor(COLOR_BGR2HSV_FULL)
// gives (its integer arithmetic and division tables, hue 0-255 for the whole
// turn), so the detector converts the pixels it classifies instead of whole
// boxes around its blobs.

#include <array>
#include <cstdint>

namespace quadtrack::vision {

struct Hsv8 {
  std::uint8_t h, s, v;
};

class HsvFull {
 public:
  HsvFull();
  Hsv8 operator()(int b, int g, int r) const {
    const int v = b > g ? (b > r ? b : r) : (g > r ? g : r);
    const int vmin = b < g ? (b < r ? b : r) : (g < r ? g : r);
    const int diff = v - vmin;
    const int vr = v == r ? -1 : 0, vg = v == g ? -1 : 0;
    const int s = (diff * sdiv_[static_cast<std::size_t>(v)] + (1 << (kShift - 1))) >> kShift;
    int h = (vr & (g - b)) + (~vr & ((vg & (b - r + 2 * diff)) + (~vg & (r - g + 4 * diff))));
    h = (h * hdiv_[static_cast<std::size_t>(diff)] + (1 << (kShift - 1))) >> kShift;
    h += h < 0 ? 256 : 0;
    return {static_cast<std::uint8_t>(h > 255 ? 255 : h), static_cast<std::uint8_t>(s),
            static_cast<std::uint8_t>(v)};
  }

  // OpenCV's division tables (255 << 12) / v and (256 << 12) / (6 diff),
  // rounded; entry 0 is 0. For a vectorised conversion with the same bytes.
  const int* saturationDivisors() const { return sdiv_.data(); }
  const int* hueDivisors() const { return hdiv_.data(); }

 private:
  static constexpr int kShift = 12;
  std::array<int, 256> sdiv_{}, hdiv_{};
};

}  // namespace quadtrack::vision
