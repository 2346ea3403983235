#pragma once
// The detector's only pass over the whole image (its step 1,
// docs/commands/vision.md "quadtrack detect"): the coloured foreground as
// runs, row by row, in the widest SIMD lanes the CPU has.

#include <opencv2/core.hpp>
#include <vector>

#include "quadtrack/vision/blobs.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::vision {

// The widest lanes foregroundRuns may use; it uses no wider ones than the CPU
// has. Every choice gives the same runs (what the tests compare).
enum class ForegroundLanes { kUniversal, kAvx2, kAvx512 };

// Every pixel of `bgr` that some class of `palette` may claim, as the runs of
// each row in raster order; row y's runs are [row_start[y], row_start[y + 1]).
// `row_mask` is one row of scratch.
void foregroundRuns(const cv::Mat& bgr, const Palette& palette, cv::Mat* row_mask, std::vector<MaskRun>* runs,
                    std::vector<int>* row_start, ForegroundLanes widest = ForegroundLanes::kAvx512);

}  // namespace quadtrack::vision
