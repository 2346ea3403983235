// The detector's own versions of OpenCV steps give OpenCV's results: blobs
// from runs are findContours' outer contours filled by drawContours, blob for
// blob, in the same order; one pixel's HSV is cvtColor's, and the vector
// path of the pixels' HSV, labels and votes gives the scalar path's bytes,
// and the foreground pass gives the same runs in every SIMD lane width.
#include "quadtrack/vision/blobs.hpp"
#include "quadtrack/vision/hsv.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "src/vision/classify.hpp"
#include "src/vision/foreground.hpp"

#include <doctest/doctest.h>

#include <opencv2/imgproc.hpp>
#include <random>

using namespace quadtrack::vision;

namespace {

constexpr int kTrials = 150;
constexpr int kPad = 3;  // the detector's margin around a blob's box

// Blurred noise at a threshold (ragged shapes with holes, specks, 1-px
// bridges and spurs) with rings, a dot inside some of them, drawn over it.
cv::Mat randomMask(std::mt19937& rng) {
  std::uniform_int_distribution<int> size(8, 90), coin(0, 1);
  // Columns drawn before rows, as gcc's right-to-left arguments did (common/random.hpp).
  const int cols = size(rng) + 10;
  const int rows = size(rng) + 10;
  cv::Mat noise(rows, cols, CV_8U);
  cv::randu(noise, 0, 256);
  const double blur = std::uniform_real_distribution<double>(0.0, 2.5)(rng);
  if (blur > 0.3) cv::GaussianBlur(noise, noise, cv::Size(), blur);
  cv::Mat mask;
  cv::threshold(noise, mask, std::uniform_int_distribution<int>(110, 200)(rng), 255, cv::THRESH_BINARY);
  for (int k = std::uniform_int_distribution<int>(0, 3)(rng); k > 0; --k) {
    const int cy = std::uniform_int_distribution<int>(0, mask.rows - 1)(rng);  // before x, as gcc did
    const cv::Point c(std::uniform_int_distribution<int>(0, mask.cols - 1)(rng), cy);
    const int r = std::uniform_int_distribution<int>(3, 20)(rng);
    cv::circle(mask, c, r, cv::Scalar(255), std::uniform_int_distribution<int>(1, 3)(rng), cv::LINE_8);
    if (coin(rng)) cv::circle(mask, c, r / 3, cv::Scalar(255), cv::FILLED);
  }
  return mask;
}

// Every 8-bit BGR colour once, in raster order: a 4096 x 4096 image.
cv::Mat everyColour() {
  cv::Mat bgr(4096, 4096, CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const int c = y * bgr.cols + x;
      row[x] = cv::Vec3b(static_cast<uchar>(c & 255), static_cast<uchar>((c >> 8) & 255),
                         static_cast<uchar>(c >> 16));
    }
  }
  return bgr;
}

}  // namespace

TEST_CASE("blobs from runs are findContours' outer contours, filled, in its order") {
  std::mt19937 rng(11);
  int compared = 0, nested_seen = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    CAPTURE(trial);
    const cv::Mat mask = randomMask(rng);
    const cv::Rect frame(0, 0, mask.cols, mask.rows);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    const std::vector<OuterBlob> blobs = outerBlobs(maskRuns(mask), 1);
    REQUIRE(blobs.size() == contours.size());
    std::size_t own_pixels = 0;
    for (std::size_t i = 0; i < blobs.size(); ++i) {
      const cv::Rect box = cv::boundingRect(contours[i]);
      REQUIRE(blobs[i].box == box);
      const cv::Rect roi = cv::Rect(box.x - kPad, box.y - kPad, box.width + 2 * kPad, box.height + 2 * kPad) & frame;
      cv::Mat drawn = cv::Mat::zeros(roi.size(), CV_8U), filled;
      cv::drawContours(drawn, contours, static_cast<int>(i), cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(),
                       INT_MAX, -roi.tl());
      fillBlob(blobs[i], roi, &filled);
      CHECK(cv::countNonZero(drawn != filled) == 0);
      for (const MaskRun& r : blobs[i].runs) own_pixels += static_cast<std::size_t>(r.x1 - r.x0);
      ++compared;
    }
    // Fewer own pixels than the mask has: some blob lay in another's hole.
    if (own_pixels < static_cast<std::size_t>(cv::countNonZero(mask))) ++nested_seen;
  }
  MESSAGE(compared << " blobs compared; " << nested_seen << " masks had a blob inside another's hole");
  CHECK(nested_seen > 0);
}

TEST_CASE("outerBlobs leaves out boxes below the minimum area and keeps the order") {
  cv::Mat mask = cv::Mat::zeros(40, 60, CV_8U);
  mask(cv::Rect(2, 2, 3, 3)).setTo(255);     // box 9 px
  mask(cv::Rect(30, 5, 10, 10)).setTo(255);  // box 100 px
  mask(cv::Rect(10, 20, 5, 5)).setTo(255);   // box 25 px
  const std::vector<OuterBlob> blobs = outerBlobs(maskRuns(mask), 20);
  REQUIRE(blobs.size() == 2);
  CHECK(blobs[0].box == cv::Rect(10, 20, 5, 5));  // first pixel last in raster order: first
  CHECK(blobs[1].box == cv::Rect(30, 5, 10, 10));
}

TEST_CASE("HsvFull is cvtColor(COLOR_BGR2HSV_FULL) on every 8-bit colour") {
  const cv::Mat bgr = everyColour();
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV_FULL);
  const HsvFull convert;
  long different = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* want = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const Hsv8 got = convert(in[x][0], in[x][1], in[x][2]);
      different += got.h != want[x][0] || got.s != want[x][1] || got.v != want[x][2];
    }
  }
  CHECK(different == 0);
}

TEST_CASE("classifyRun's vector path gives the scalar path's HSV, labels and votes on every 8-bit colour") {
  // Every colour once, in a 4096 x 4096 image; each row classified as runs of
  // 1 to 40 pixels, so that every tail length and the image's last bytes
  // (where the vector path must stop short of `end`) are taken.
  const cv::Mat bgr = everyColour();
  const HsvFull convert;
  for (const Palette& palette : {defaultPalette(), loadPalette(QUADTRACK_TEST_DATA_DIR "/vision/lit/palette.yaml")}) {
    CAPTURE(palette.classes.size());
    const ClassTables tables = classTables(palette);
    std::vector<std::uint8_t> hsv[2], labels[2], votes[2];
    for (int k = 0; k < 2; ++k) {
      hsv[k].resize(3 * bgr.cols);
      labels[k].resize(bgr.cols);
      votes[k].resize(bgr.cols);
    }
    long different = 0, classified = 0;
    for (int y = 0; y < bgr.rows; ++y) {
      const std::uint8_t* row = bgr.ptr<std::uint8_t>(y);
      for (int k = 0; k < 2; ++k) {
        for (int x = 0, n = 1 + y % 40; x < bgr.cols; x += n, n = n % 40 + 1) {
          const int length = std::min(n, bgr.cols - x);
          classifyRun(row + 3 * x, length, bgr.dataend, convert, tables, hsv[k].data() + 3 * x,
                      labels[k].data() + x, votes[k].data() + x, k == 0);
        }
      }
      different += hsv[0] != hsv[1] || labels[0] != labels[1] || votes[0] != votes[1];
      classified += std::count_if(labels[1].begin(), labels[1].end(), [](std::uint8_t l) { return l >= 2; });
    }
    CHECK(different == 0);
    CHECK(classified > 0);  // the palette's classes are taken, not only "no class"
  }
}

TEST_CASE("the foreground's runs are the same in every SIMD lane width on every 8-bit colour") {
  // Every colour once, and a window of it whose rows are no multiple of any
  // lane width and do not start at a row's start, so every path's tail is taken.
  const cv::Mat bgr = everyColour();
  for (const cv::Mat& image : {bgr, bgr(cv::Rect(5, 3, bgr.cols - 42, bgr.rows - 3))}) {
    for (const Palette& palette :
         {defaultPalette(), loadPalette(QUADTRACK_TEST_DATA_DIR "/vision/lit/palette.yaml")}) {
      CAPTURE(image.cols);
      cv::Mat row;
      std::vector<MaskRun> runs[3];
      std::vector<int> row_start[3];
      const ForegroundLanes lanes[3] = {ForegroundLanes::kUniversal, ForegroundLanes::kAvx2,
                                        ForegroundLanes::kAvx512};
      for (int k = 0; k < 3; ++k) foregroundRuns(image, palette, &row, &runs[k], &row_start[k], lanes[k]);
      CHECK(runs[0].size() > 1000);
      for (int k = 1; k < 3; ++k) {
        CAPTURE(k);
        CHECK(row_start[k] == row_start[0]);
        const auto same = [](const MaskRun& a, const MaskRun& b) {
          return a.y == b.y && a.x0 == b.x0 && a.x1 == b.x1;
        };
        CHECK(std::equal(runs[k].begin(), runs[k].end(), runs[0].begin(), runs[0].end(), same));
      }
    }
  }
}
