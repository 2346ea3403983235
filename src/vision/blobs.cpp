#include "quadtrack/vision/blobs.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <opencv2/core.hpp>

#include "src/vision/union_find.hpp"

namespace quadtrack::vision {

namespace {

std::uint64_t word(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}

// Joins two sets under the smaller run index, so that a component's root is
// its first run in raster order.
void join(std::vector<int>& parent, int a, int b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a < b) std::swap(a, b);
  parent[static_cast<std::size_t>(a)] = b;
}

}  // namespace

void appendRowRuns(const std::uint8_t* row, int cols, int y, std::vector<MaskRun>* runs) {
  int x = 0;
  while (x < cols) {
    // Eight bytes at a time over the empty floor and across a blob's inside.
    while (x + 8 <= cols && word(row + x) == 0) x += 8;
    while (x < cols && !row[x]) ++x;
    if (x == cols) return;
    const int x0 = x;
    while (x + 8 <= cols && word(row + x) == ~std::uint64_t{0}) x += 8;
    while (x < cols && row[x]) ++x;
    runs->push_back({y, x0, x});
  }
}

std::vector<MaskRun> maskRuns(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8U);
  std::vector<MaskRun> runs;
  for (int y = 0; y < mask.rows; ++y) appendRowRuns(mask.ptr<std::uint8_t>(y), mask.cols, y, &runs);
  return runs;
}

std::vector<OuterBlob> outerBlobs(const std::vector<MaskRun>& runs, int min_box_area) {
  const int n = static_cast<int>(runs.size());
  std::vector<int> parent(runs.size());
  std::iota(parent.begin(), parent.end(), 0);
  // Runs of adjacent rows touch (8-neighbours) when a.x0 <= b.x1 and b.x0 <= a.x1.
  int previous = 0, current = 0;  // first runs of the previous and the current row
  for (int i = 0; i < n; ++i) {
    if (i == 0 || runs[static_cast<std::size_t>(i)].y != runs[static_cast<std::size_t>(i - 1)].y) {
      previous = i > 0 && runs[static_cast<std::size_t>(i - 1)].y + 1 == runs[static_cast<std::size_t>(i)].y
                     ? current
                     : i;
      current = i;
    }
    const MaskRun& r = runs[static_cast<std::size_t>(i)];
    for (int k = previous; k < current; ++k) {
      const MaskRun& q = runs[static_cast<std::size_t>(k)];
      if (q.x1 < r.x0) continue;
      if (q.x0 > r.x1) break;
      join(parent, k, i);
    }
  }
  // Components in raster order of their first pixel (their root run).
  std::vector<int> component(runs.size(), -1);
  std::vector<OuterBlob> all;
  for (int i = 0; i < n; ++i) {
    const int root = findRoot(parent, i);
    const MaskRun& r = runs[static_cast<std::size_t>(i)];
    if (root == i) {
      component[static_cast<std::size_t>(i)] = static_cast<int>(all.size());
      all.push_back({cv::Rect(r.x0, r.y, r.x1 - r.x0, 1), {}});
    }
    OuterBlob& b = all[static_cast<std::size_t>(component[static_cast<std::size_t>(root)])];
    const int x0 = std::min(b.box.x, r.x0), x1 = std::max(b.box.x + b.box.width, r.x1);
    b.box = cv::Rect(x0, b.box.y, x1 - x0, r.y + 1 - b.box.y);
    b.runs.push_back(r);
  }
  std::vector<OuterBlob> kept;
  for (OuterBlob& b : all) {
    if (b.box.area() >= min_box_area) kept.push_back(std::move(b));
  }
  // A blob in another's hole has no outer contour of its own: it is part of
  // that one's filled blob. Its box lies strictly inside the other's.
  std::vector<char> nested(kept.size(), 0);
  cv::Mat filled;
  for (std::size_t e = 0; e < kept.size(); ++e) {
    const cv::Rect& outer = kept[e].box;
    bool filled_ready = false;
    for (std::size_t c = 0; c < kept.size(); ++c) {
      const cv::Rect& inner = kept[c].box;
      if (c == e || nested[c] || inner.x <= outer.x || inner.y <= outer.y || inner.br().x >= outer.br().x ||
          inner.br().y >= outer.br().y)
        continue;
      if (!filled_ready) {
        fillBlob(kept[e], outer, &filled);
        filled_ready = true;
      }
      const MaskRun& first = kept[c].runs.front();
      if (filled.at<std::uint8_t>(first.y - outer.y, first.x0 - outer.x)) nested[c] = 1;
    }
  }
  std::vector<OuterBlob> blobs;
  for (std::size_t i = kept.size(); i-- > 0;) {
    if (!nested[i]) blobs.push_back(std::move(kept[i]));
  }
  return blobs;
}

namespace {

// A row's stretch of empty pixels [x0, x1).
struct Gap {
  int x0, x1;
};

// The filled image of `rows` x `cols` whose empty pixels are `gaps` (row y's
// are [row_start[y], row_start[y + 1])): gaps of adjacent rows that share a
// column are 4-connected, and those linked to one on the border are outside;
// the others are holes, and are set.
cv::Mat fillGaps(int rows, int cols, const std::vector<Gap>& gaps, const std::vector<int>& row_start) {
  thread_local std::vector<int> parent;
  const int n = static_cast<int>(gaps.size());
  parent.resize(gaps.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (int y = 1; y < rows; ++y) {
    int j = row_start[static_cast<std::size_t>(y - 1)];
    const int j_end = row_start[static_cast<std::size_t>(y)], i_end = row_start[static_cast<std::size_t>(y) + 1];
    for (int i = j_end; i < i_end; ++i) {
      const Gap& b = gaps[static_cast<std::size_t>(i)];
      while (j < j_end && gaps[static_cast<std::size_t>(j)].x1 <= b.x0) ++j;
      for (int k = j; k < j_end && gaps[static_cast<std::size_t>(k)].x0 < b.x1; ++k) join(parent, k, i);
    }
  }
  thread_local std::vector<char> outside;
  outside.assign(gaps.size(), 0);
  for (int i = 0; i < n; ++i) {
    const Gap& g = gaps[static_cast<std::size_t>(i)];
    const bool border = i < row_start[1] || i >= row_start[static_cast<std::size_t>(rows) - 1] || g.x0 == 0 || g.x1 == cols;
    if (border) outside[static_cast<std::size_t>(findRoot(parent, i))] = 1;
  }
  cv::Mat filled(rows, cols, CV_8U);  // continuous: just allocated
  std::memset(filled.data, 255, filled.total());
  for (int y = 0; y < rows; ++y) {
    std::uint8_t* out = filled.ptr<std::uint8_t>(y);
    for (int i = row_start[static_cast<std::size_t>(y)]; i < row_start[static_cast<std::size_t>(y) + 1]; ++i) {
      if (!outside[static_cast<std::size_t>(findRoot(parent, i))]) continue;
      const Gap& g = gaps[static_cast<std::size_t>(i)];
      std::fill(out + g.x0, out + g.x1, std::uint8_t{0});
    }
  }
  return filled;
}

}  // namespace

void fillRuns(const std::vector<MaskRun>& runs, const cv::Rect& roi, cv::Mat* filled) {
  // The empty pixels of each row are the stretches between its runs (which
  // may touch: an empty stretch is left out), read off the runs rather than
  // off a mask image.
  thread_local std::vector<Gap> gaps;
  thread_local std::vector<int> row_start;
  const int rows = roi.height, cols = roi.width;
  gaps.clear();
  row_start.assign(static_cast<std::size_t>(rows) + 1, 0);
  std::size_t r = 0;
  while (r < runs.size() && runs[r].y < roi.y) ++r;
  for (int y = 0; y < rows; ++y) {
    row_start[static_cast<std::size_t>(y)] = static_cast<int>(gaps.size());
    int cursor = 0;
    for (; r < runs.size() && runs[r].y == y + roi.y; ++r) {
      const int x0 = std::max(runs[r].x0 - roi.x, 0), x1 = std::min(runs[r].x1 - roi.x, cols);
      if (x0 > cursor) gaps.push_back({cursor, x0});
      cursor = std::max(cursor, x1);
    }
    if (cursor < cols) gaps.push_back({cursor, cols});
  }
  row_start[static_cast<std::size_t>(rows)] = static_cast<int>(gaps.size());
  *filled = fillGaps(rows, cols, gaps, row_start);
}

void fillBlob(const OuterBlob& blob, const cv::Rect& roi, cv::Mat* filled) { fillRuns(blob.runs, roi, filled); }

cv::Mat fillHoles(const cv::Mat& region) {
  // The zero pixels as runs per row.
  thread_local std::vector<Gap> gaps;
  thread_local std::vector<int> row_start;
  const int rows = region.rows, cols = region.cols;
  gaps.clear();
  row_start.assign(static_cast<std::size_t>(rows) + 1, 0);
  for (int y = 0; y < rows; ++y) {
    row_start[static_cast<std::size_t>(y)] = static_cast<int>(gaps.size());
    const std::uint8_t* row = region.ptr<std::uint8_t>(y);
    for (int x = 0; x < cols;) {
      while (x + 8 <= cols && word(row + x) == ~std::uint64_t{0}) x += 8;  // 255s: set
      while (x < cols && row[x]) ++x;
      if (x == cols) break;
      const int x0 = x;
      while (x + 8 <= cols && word(row + x) == 0) x += 8;
      while (x < cols && !row[x]) ++x;
      gaps.push_back({x0, x});
    }
  }
  row_start[static_cast<std::size_t>(rows)] = static_cast<int>(gaps.size());
  return fillGaps(rows, cols, gaps, row_start);
}

}  // namespace quadtrack::vision
