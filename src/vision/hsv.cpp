#include "quadtrack/vision/hsv.hpp"

#include <opencv2/core.hpp>

namespace quadtrack::vision {

// OpenCV's RGB2HSV_b tables (modules/imgproc/src/color_hsv.simd.hpp), rounded
// as it rounds them.
HsvFull::HsvFull() {
  for (int i = 1; i < 256; ++i) {
    sdiv_[static_cast<std::size_t>(i)] = cv::saturate_cast<int>((255 << kShift) / (1.0 * i));
    hdiv_[static_cast<std::size_t>(i)] = cv::saturate_cast<int>((256 << kShift) / (6.0 * i));
  }
}

}  // namespace quadtrack::vision
