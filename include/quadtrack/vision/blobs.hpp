#pragma once
// The blobs of a binary mask as runs: what cv::findContours (RETR_EXTERNAL)
// and filling each outer contour with cv::drawContours give, in the same
// order, without tracing a contour or passing over the whole mask again.
// The detector's first pass (docs/commands/vision.md "quadtrack detect")
// writes the runs of each row while the row is in cache.

#include <opencv2/core/mat.hpp>
#include <vector>

namespace quadtrack::vision {

/// A row's stretch of set pixels: [x0, x1) of row y.
struct MaskRun {
  int y, x0, x1;
};

/// Appends the runs of one mask row (nonzero bytes) to `runs`.
void appendRowRuns(const std::uint8_t* row, int cols, int y, std::vector<MaskRun>* runs);

/// The runs of a whole 8-bit mask, in raster order.
std::vector<MaskRun> maskRuns(const cv::Mat& mask);

/// One 8-connected component of the mask that lies in no other's hole.
struct OuterBlob {
  cv::Rect box;               // its bounding box (cv::boundingRect of its outer contour)
  std::vector<MaskRun> runs;  // its own pixels, raster order (not those of blobs in its holes)
};

/// The outer blobs whose box has at least `min_box_area` pixels, in the order
/// of findContours(RETR_EXTERNAL)'s contours (the blob whose first pixel in
/// raster order comes last, first). `runs` in raster order, as maskRuns gives them.
std::vector<OuterBlob> outerBlobs(const std::vector<MaskRun>& runs, int min_box_area);

/// The set of `runs` (raster order; runs of a row may touch) filled, its holes
/// and whatever lies in them, 255 in a mask of `roi` (which holds them):
/// fillHoles of the mask the runs draw, from the runs (no pass over a mask).
void fillRuns(const std::vector<MaskRun>& runs, const cv::Rect& roi, cv::Mat* filled);

/// The blob filled (its holes and whatever lies in them), 255 in a mask of
/// `roi` (which holds its box), as drawContours(FILLED) of its outer contour.
void fillBlob(const OuterBlob& blob, const cv::Rect& roi, cv::Mat* filled);

/// The region with its holes filled: all but the zero pixels that 4-connected
/// zero paths link to the mask's border (findContours' holes are 4-connected).
cv::Mat fillHoles(const cv::Mat& region);

}  // namespace quadtrack::vision
