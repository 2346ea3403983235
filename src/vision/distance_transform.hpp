#pragma once
// The exact Euclidean distance transform of a mask, on the calling thread:
// the values of cv::distanceTransform(mask, dt, DIST_L2, DIST_MASK_PRECISE).
// The detector takes it of each blob it may split at a neck (a window of a
// few thousand pixels); OpenCV's hands the rows to its parallel framework,
// whose first use in a process starts TBB's workers (4-7 ms on the
// development machine, the tracking window's detection is 0.3-0.5 ms) and
// whose every later use wakes them for a few hundred rows
// (docs/commands/serve.md "Timing").
//
// Felzenszwalb and Huttenlocher's two passes ("Distance transforms of sampled
// functions", 2012): per column the squared distance to the nearest zero, then
// per row the lower envelope of the parabolas it makes, with the envelope's
// breakpoints compared as exact fractions of integers, so that each value is
// the square root (in float) of the least squared distance, an integer.
//
// Internal to src/vision.

#include <opencv2/core.hpp>

namespace quadtrack::vision {

/// Each pixel's Euclidean distance (px, CV_32F) to the nearest zero pixel of
/// `mask` (CV_8U; 0 at zero pixels). Every column of `mask` must hold a zero
/// pixel (a mask padded with a zero border does): std::invalid_argument
/// otherwise.
cv::Mat exactDistanceTransform(const cv::Mat& mask);

}  // namespace quadtrack::vision
