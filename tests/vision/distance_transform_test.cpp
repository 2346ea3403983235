// The detector's exact distance transform (src/vision/distance_transform.hpp)
// gives OpenCV's DIST_L2 / DIST_MASK_PRECISE values bit for bit, on masks
// like the detector's (blobs padded with a zero border: discs, touching
// discs, random speckle) and on a closed form: one zero pixel.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "src/vision/distance_transform.hpp"

namespace quadtrack::vision {
namespace {

constexpr int kRandomMasks = 300;

bool sameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

cv::Mat opencvPrecise(const cv::Mat& mask) {
  cv::Mat dt;
  cv::distanceTransform(mask, dt, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return dt;
}

cv::Mat padded(const cv::Mat& m) {
  cv::Mat out;
  cv::copyMakeBorder(m, out, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

}  // namespace

TEST_CASE("the exact distance transform of one zero pixel is each pixel's distance to it") {
  cv::Mat mask(7, 9, CV_8U, cv::Scalar(255));
  mask.at<std::uint8_t>(2, 5) = 0;
  // A column without a zero pixel is refused, so give every column one on the last row.
  mask.row(6).setTo(0);
  const cv::Mat dt = exactDistanceTransform(mask);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 9; ++x) {
      const float to_pixel = std::sqrt(static_cast<float>((y - 2) * (y - 2) + (x - 5) * (x - 5)));
      const float to_row = static_cast<float>(6 - y);
      CHECK(dt.at<float>(y, x) == std::min(to_pixel, to_row));
    }
  CHECK(sameBits(dt, opencvPrecise(mask)));
}

TEST_CASE("the exact distance transform matches OpenCV's precise one bit for bit on blob masks") {
  std::mt19937 rng(20261221);
  std::uniform_int_distribution<int> size(3, 160), count(1, 4), shape(0, 2);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < kRandomMasks; ++trial) {
    const int rows = size(rng);
    const int cols = size(rng);
    cv::Mat mask(rows, cols, CV_8U, cv::Scalar(0));
    const int kind = shape(rng);
    if (kind == 2) {
      // Speckle: each pixel set with probability p.
      const double p = unit(rng);
      for (int y = 0; y < rows; ++y)
        for (int x = 0; x < cols; ++x) {
          const double u = unit(rng);
          mask.at<std::uint8_t>(y, x) = u < p ? 255 : 0;
        }
    } else {
      // Discs (kind 0) or ellipses (kind 1), some touching or overlapping: the blobs the detector splits.
      const int n = count(rng);
      for (int i = 0; i < n; ++i) {
        const double cx = unit(rng) * cols;
        const double cy = unit(rng) * rows;
        const double r = 1.0 + unit(rng) * 0.5 * std::min(rows, cols);
        const double squash = kind == 1 ? 0.3 + 0.7 * unit(rng) : 1.0;
        const double angle_deg = unit(rng) * 180.0;
        cv::ellipse(mask, cv::Point2d(cx, cy), cv::Size2d(r, r * squash), angle_deg, 0.0, 360.0, cv::Scalar(255),
                    cv::FILLED);
      }
    }
    const cv::Mat m = padded(mask);
    INFO("trial " << trial << ": " << rows << " x " << cols << ", kind " << kind);
    CHECK(sameBits(exactDistanceTransform(m), opencvPrecise(m)));
  }
}

TEST_CASE("the exact distance transform refuses a column without a zero pixel and a mask of another type") {
  cv::Mat full(4, 4, CV_8U, cv::Scalar(255));
  CHECK_THROWS_AS(exactDistanceTransform(full), std::invalid_argument);
  CHECK_THROWS_AS(exactDistanceTransform(cv::Mat(4, 4, CV_32F, cv::Scalar(0))), std::invalid_argument);
  CHECK_THROWS_AS(exactDistanceTransform(cv::Mat()), std::invalid_argument);
}

}  // namespace quadtrack::vision
