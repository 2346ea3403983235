#include "quadtrack/vision/detect.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/blobs.hpp"
#include "quadtrack/vision/circle_fit.hpp"
#include "quadtrack/vision/hsv.hpp"
#include "src/vision/classify.hpp"
#include "src/vision/foreground.hpp"
#include "src/vision/union_find.hpp"

namespace quadtrack::vision {

namespace {

constexpr int kPad = 3;                // ROI margin: the sub-pixel edge search looks 2 px out
constexpr double kMinContrast = 20.0;  // grey levels; below it a crossing is no edge
// A ball's rim is a step blurred by the lens: its least channel makes at
// least this share of its rise within the pixel of the crossing. A slower rise
// is a shadow's penumbra or the sheen of the lit limb beside the rim, whose
// half-way point is not the rim (docs/commands/vision.md, "The lit corpus").
constexpr double kSharpRim = 0.2;
constexpr double kEdgeScalePx = 0.05;  // floor on the circle fit's robust scale [px]
// A blob is one circle when its edges fit one this well; otherwise a split is tried.
constexpr double kGoodFitInliers = 0.6;  // a notch or a dark side of up to 40 % of the rim
constexpr double kMinDiscFill = 0.65;    // of the circle's area, covered by a whole blob
// An object whose outline meets another object's over more than this share
// is partly covered by it (touching balls meet over a few per cent).
constexpr double kCoveredShare = 0.15;
// Two objects of a blob whose common outline runs this much deeper inside one's
// circle than inside the other's (median, px): the first lies under the second
// (the outline is the top one's rim). Label boundaries sit a pixel or two off
// the rims alike for both, so only the difference tells; from this many points
// on each side, else the share above decides.
constexpr double kUnderMarginPx = 1.0;
constexpr int kMinSharedPoints = 4;
// Against an object that is not round (whose circle says nothing), a round
// one's common outline alone decides: it lies under the other when the outline
// runs deeper than this inside its circle. The top one's own rim sits within
// -1.8 to 1.2 px of its circle (the robot's disc over a goal that video made
// ragged; a ball over the goal), one lying under another 3.2 px or more
// inside it (the lit corpus's goal under a ball, a goal under a heading disc).
constexpr double kUnderAlonePx = 2.0;
constexpr double kGoodFitRmsPx = 0.6;
// A ball's rim is its dark limb, whose edges scatter more: whole balls of the
// lit corpus fit their rays to 0.3-0.94 px rms, two balls merged into one
// blob to 8 px or more.
constexpr double kGoodBallRmsPx = 1.0;
constexpr double kGoodFitRmsRelative = 0.03;
constexpr double kGoodFitAreaRelative = 0.1;
// Two groups of distance-transform peaks are one object unless the blob
// narrows between them below this fraction of the smaller group's largest
// inscribed radius (a neck: touching objects).
constexpr double kNeckRatio = 0.7;
constexpr std::size_t kMaxPeaks = 64;  // inscribed discs considered per blob
// A colour step between pixels 3 px apart (one inside each of two touching
// regions) is an object edge when their chromaticities differ by this much
// (L1 of (B, G, R) / sum) or their brightness by this factor (log): a sharp
// edge makes the whole step within a blur width; shading takes the radius.
constexpr float kEdgeChroma = 0.12f;
constexpr float kEdgeLogBrightness = 0.4f;
// A step is sharp (an edge, not shading) when it is at least this share of
// the step between pixels kWideBaseline px inside each region: a blurred
// edge is all made within the 3 px; a gradient over 7 px makes 3/7 of it there.
constexpr float kSharpShare = 0.6f;
constexpr int kWideBaseline = 3;
// A step of at least this many thresholds within the 3 px is an edge however
// the colour goes on beyond them: video's chroma subsampling (4:2:0) spreads
// a true edge over 6-8 px, so that its 3 px make only 40-75 % of the wide
// step (touching discs in an MPEG-4 recording: 2.5-5 thresholds), while the
// shading of a lit ball makes at most 1.6 thresholds there (the lit corpus,
// docs/commands/vision.md "How the detector decides").
constexpr float kCertainEdge = 2.0f;

// An image of `size` and `type` set to 0, reusing m's buffer when it has
// that size: cv::Mat::zeros allocates each time and sets it through
// cv::Scalar's general path, slower than memset on these small images.
void zeros(cv::Size size, cv::Mat* m, int type = CV_8U) {
  m->create(size, type);
  if (m->isContinuous()) {
    std::memset(m->data, 0, m->total() * m->elemSize());
  } else {
    m->setTo(0);
  }
}

// Eight mask bytes at once: 0 when all are clear, ~0 when all are 255.
std::uint64_t word8(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}

struct Image {
  const cv::Mat& bgr;
  int width, height;
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  // max - min of B, G, R at the nearest pixel inside the image.
  double chromaAt(int x, int y) const {
    const cv::Vec3b& c = at(x, y);
    return std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]});
  }
  // min of B, G, R at the nearest pixel inside the image.
  double leastAt(int x, int y) const {
    const cv::Vec3b& c = at(x, y);
    return std::min({c[0], c[1], c[2]});
  }
  const cv::Vec3b& at(int x, int y) const {
    return bgr.at<cv::Vec3b>(std::clamp(y, 0, height - 1), std::clamp(x, 0, width - 1));
  }
};

// Where, along the line from blob pixel (x, y) through its outside neighbour
// (x + dx, y + dy), the chroma crosses half-way between the blob's and the
// floor's: a sub-pixel edge that does not depend on the class thresholds and
// follows shading and uneven light. 0 is the blob pixel, 1 the neighbour;
// NaN when the contrast is too low to tell: not an edge of the object against
// the floor (the ragged fringe where a ball's dark side fades below the
// palette's value range, a highlight reaching the rim).
double edgeCrossing(const Image& im, int x, int y, int dx, int dy) {
  std::array<double, 6> s;  // positions -2 ... 3
  if (im.inside(x - 2 * dx, y - 2 * dy) && im.inside(x + 3 * dx, y + 3 * dy)) {
    // All six in the image (most edges): along the line without clamping.
    const std::ptrdiff_t step = dy * static_cast<std::ptrdiff_t>(im.bgr.step[0]) + 3 * dx;
    const std::uint8_t* c = im.bgr.ptr<std::uint8_t>(y - 2 * dy) + 3 * (x - 2 * dx);
    for (std::size_t k = 0; k < 6; ++k, c += step)
      s[k] = std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]});
  } else {
    for (int k = -2; k <= 3; ++k)
      s[static_cast<std::size_t>(k + 2)] = im.chromaAt(x + k * dx, y + k * dy);
  }
  const double inner = std::max({s[0], s[1], s[2]});
  const double outer = std::min({s[3], s[4], s[5]});
  if (inner - outer < kMinContrast) return NAN;
  const double level = 0.5 * (inner + outer);
  double best = 0.5, best_distance = INFINITY;
  for (int i = 0; i < 5; ++i) {
    const double a = s[static_cast<std::size_t>(i)], b = s[static_cast<std::size_t>(i + 1)];
    if (a >= level && b < level) {
      const double t = (i - 2) + (a - level) / (a - b);
      if (std::abs(t - 0.5) < best_distance) {
        best_distance = std::abs(t - 0.5);
        best = t;
      }
    }
  }
  return best;
}

// A ball's edge along the line from its region's boundary pixel (x, y)
// through (x + dx, y + dy), `limb` px of dark limb beyond it, as an offset
// from (x, y) in steps. Not the chroma's crossing: a ball's chroma fades over
// its limb and, in the shadow it casts, JPEG's 4:2:0 chroma carries it a
// pixel or more onto the floor. Its least channel (min of B, G, R) does not
// shade: a saturated colour's least channel is near zero on the lit side and
// on the limb alike, while the floor beside it, lit or in shadow, is grey. So
// the rim is where that channel crosses half-way between the ball's (the
// region's last pixels) and the floor's (the pixels beyond the limb).
double ballEdgeCrossing(const Image& im, int x, int y, int dx, int dy, int limb) {
  const auto m = [&](int k) { return im.leastAt(x + k * dx, y + k * dy); };
  const double inner = std::min({m(-2), m(-1), m(0)});
  const double outer = std::max({m(limb + 1), m(limb + 2), m(limb + 3)});
  if (outer - inner < kMinContrast) return NAN;
  const double level = 0.5 * (inner + outer);
  double best = NAN, best_distance = INFINITY, best_rise = 0.0;
  for (int i = -2; i <= limb + 2; ++i) {
    const double a = m(i), b = m(i + 1);
    if (a < level && b >= level) {
      const double t = i + (level - a) / (b - a);
      if (std::abs(t - (limb + 0.5)) < best_distance) {
        best_distance = std::abs(t - (limb + 0.5));
        best = t;
        best_rise = b - a;
      }
    }
  }
  return best_rise >= kSharpRim * (outer - inner) ? best : NAN;
}

// The outline of `part` (ROI coordinates, offset `origin` in the image) where
// it faces the floor: not where it meets the image border, a sibling part, or
// another object of its blob (`owners`: 1 + the index of the object at each
// pixel, 0 for none; one lying over it or beside it). `shared` gets the
// outline's points against another object (midway between the two pixels)
// with that object's index, and `facing` counts its steps onto the floor or
// another object.
struct SharedPoint {
  int other;              // the other object's index in the blob
  Eigen::Vector2d at_px;  // image pixels
  bool adjacent;          // the other's pixel is the neighbour (else across a seam)
};

// A pixel of the ROI that the object's class would claim but for being too
// dark: its hue and saturation in the class's ranges, its value below.
struct DarkLimb {
  const cv::Mat& bgr;  // the blob's ROI of the image
  const HsvFull& hsv;
  ClassBits class_bit;
  const ClassTables& tables;
  bool dark(int y, int x) const {
    const cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
    const Hsv8 c = hsv(p[0], p[1], p[2]);
    return (tables.hue[c.h] & tables.saturation[c.s] & class_bit) && c.v < value_min;
  }
  int value_min;
};

// A seam between two objects (their blended rim, of no class) is left out of
// both (withoutThinNoClass: up to 4 px wide); an outline step onto it still
// faces the object this close beyond it.
constexpr int kSeamPx = 4;

std::vector<Eigen::Vector2d> floorFacingEdges(const Image& im, const cv::Mat& part,
                                              const cv::Mat* siblings, const cv::Mat* owners,
                                              const DarkLimb* limb, cv::Point origin, bool* partial,
                                              std::vector<SharedPoint>* shared, int* facing) {
  static constexpr int kDx[4] = {1, -1, 0, 0};
  static constexpr int kDy[4] = {0, 0, 1, -1};
  std::vector<Eigen::Vector2d> edges;
  *partial = false;
  shared->clear();
  *facing = 0;
  for (int y = 0; y < part.rows; ++y) {
    const std::uint8_t* row = part.ptr<std::uint8_t>(y);
    const std::uint8_t* up = y > 0 ? part.ptr<std::uint8_t>(y - 1) : nullptr;
    const std::uint8_t* down = y + 1 < part.rows ? part.ptr<std::uint8_t>(y + 1) : nullptr;
    // A pixel of the part with a 4-neighbour outside it: its steps onto the
    // floor or another object, in raster order.
    const auto face = [&](int x) {
      const int gx = x + origin.x, gy = y + origin.y;
      if (gx == 0 || gy == 0 || gx == im.width - 1 || gy == im.height - 1) *partial = true;
      for (int d = 0; d < 4; ++d) {
        const int qx = x + kDx[d], qy = y + kDy[d];
        if (!im.inside(gx + kDx[d], gy + kDy[d])) continue;
        const bool in_roi = qx >= 0 && qy >= 0 && qx < part.cols && qy < part.rows;
        if (in_roi && part.at<std::uint8_t>(qy, qx)) continue;
        if (in_roi && siblings && siblings->at<std::uint8_t>(qy, qx)) continue;
        ++*facing;
        if (in_roi && owners && owners->at<std::uint16_t>(qy, qx)) {
          shared->push_back({owners->at<std::uint16_t>(qy, qx) - 1,
                             Eigen::Vector2d(gx + 0.5 * kDx[d], gy + 0.5 * kDy[d]), true});
          continue;
        }
        // Across a seam: the step is still an edge for the fit (as it was), and
        // tells which of the two lies on top.
        bool seam = false;
        for (int k = 2; owners && k <= kSeamPx + 1; ++k) {
          const int sx = x + k * kDx[d], sy = y + k * kDy[d];
          if (sx < 0 || sy < 0 || sx >= part.cols || sy >= part.rows || part.at<std::uint8_t>(sy, sx)) break;
          if (const int other = owners->at<std::uint16_t>(sy, sx)) {
            shared->push_back({other - 1, Eigen::Vector2d(gx + 0.5 * kDx[d], gy + 0.5 * kDy[d]), false});
            seam = true;
            break;
          }
        }
        // A ball's dark limb: coloured pixels of no class, too dark for the
        // class's value range, in a thin band outside the region, which left
        // them out as a rim. The floor's level is read beyond them. (Not the
        // blended rim against a bright floor: that is pale, not dark.)
        int start = 0;
        for (int k = 1; limb && !seam && k <= kSeamPx; ++k) {
          const int sx = x + k * kDx[d], sy = y + k * kDy[d];
          if (sx < 0 || sy < 0 || sx >= part.cols || sy >= part.rows || !limb->dark(sy, sx)) break;
          if (owners && owners->at<std::uint16_t>(sy, sx)) break;
          start = k;
        }
        // Across a seam a ball's chroma crossing lies in the blend of the two
        // colours, inside its rim (1.5 px for a red ball over the green goal).
        if (seam && limb) continue;
        const double t = limb ? ballEdgeCrossing(im, gx, gy, kDx[d], kDy[d], start)
                              : edgeCrossing(im, gx, gy, kDx[d], kDy[d]);
        if (std::isnan(t)) continue;
        edges.emplace_back(gx + t * kDx[d], gy + t * kDy[d]);
      }
    };
    for (int x = 0; x < part.cols; ++x) {
      // Away from the ROI's edge (hence from the image's), eight at a time:
      // the part's pixels among them that have a neighbour outside it.
      if (up && down && x > 0 && x + 9 <= part.cols) {
        std::uint64_t outline =
            word8(row + x) & ~(word8(row + x - 1) & word8(row + x + 1) & word8(up + x) & word8(down + x));
        while (outline) {
          const int i = __builtin_ctzll(outline) >> 3;
          face(x + i);
          outline &= ~(std::uint64_t{0xff} << (8 * i));
        }
        x += 7;
        continue;
      }
      if (!row[x]) continue;
      if (up && down && x > 0 && x + 1 < part.cols && row[x - 1] && row[x + 1] && up[x] && down[x])
        continue;
      face(x);
    }
  }
  return edges;
}

// Whether edges fit one circle well: most of them inliers, a small spread, and
// (for a whole blob) an area that the circle holds and mostly fills: a ball's
// shadowed side can be too dark to be coloured, which takes a crescent off
// its blob and puts its edges inside the circle (outliers), but never puts
// blob outside it. Units are the fit's: `unit` is one pixel in them, `area`
// the blob's area in them squared.
bool goodSingleCircle(const CircleFit& fit, std::size_t edges, double area, bool whole,
                      double unit, bool ball = false) {
  if (!fit.ok) return false;
  if (fit.inliers < kGoodFitInliers * static_cast<double>(edges)) return false;
  const double rms_px = ball ? kGoodBallRmsPx : kGoodFitRmsPx;
  if (fit.rms > std::max(rms_px * unit, kGoodFitRmsRelative * fit.radius)) return false;
  if (!whole) return true;
  const double disc = M_PI * fit.radius * fit.radius;
  return area <= (1.0 + kGoodFitAreaRelative) * disc && area >= kMinDiscFill * disc;
}

struct Peak {
  cv::Point at;  // in the distance transform's frame
  float radius;  // of the largest disc inscribed there
};

// Local maxima of the distance transform of at least r_min, largest first,
// none inside another's disc.
std::vector<Peak> inscribedPeaks(const cv::Mat& dt, float r_min) {
  cv::Mat dilated;
  cv::dilate(dt, dilated, cv::Mat());
  std::vector<Peak> candidates;
  for (int y = 1; y < dt.rows - 1; ++y) {
    for (int x = 1; x < dt.cols - 1; ++x) {
      const float v = dt.at<float>(y, x);
      if (v >= r_min && v >= dilated.at<float>(y, x)) candidates.push_back({{x, y}, v});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Peak& a, const Peak& b) { return a.radius > b.radius; });
  std::vector<Peak> peaks;
  for (const Peak& c : candidates) {
    const bool inside = std::any_of(peaks.begin(), peaks.end(), [&](const Peak& p) {
      return cv::norm(c.at - p.at) <= std::max(c.radius, p.radius);
    });
    if (!inside) peaks.push_back(c);
    if (peaks.size() == kMaxPeaks) break;
  }
  return peaks;
}

// The group (a representative peak index) of each peak. Kruskal-like: links
// between neighbouring peaks, widest bottleneck first; a link joins two
// groups unless it is a neck for the smaller group's largest disc, so a
// lesser peak inside a bridge joins one side, not both.
std::vector<std::size_t> groupPeaks(const std::vector<Peak>& peaks, const cv::Mat& dt) {
  struct Link {
    std::size_t a, b;
    float narrowest;  // smallest distance-transform value along the segment
  };
  std::vector<Link> links;
  for (std::size_t a = 0; a < peaks.size(); ++a) {
    for (std::size_t b = a + 1; b < peaks.size(); ++b) {
      const cv::Point2d pa = peaks[a].at, pb = peaks[b].at;
      const double distance = cv::norm(pa - pb);
      if (distance > peaks[a].radius + peaks[b].radius + 2.0) continue;  // discs apart
      float narrowest = INFINITY;
      const int samples = static_cast<int>(std::ceil(distance)) + 1;
      for (int k = 0; k <= samples; ++k) {
        const cv::Point2d q = pa + (pb - pa) * (static_cast<double>(k) / samples);
        narrowest = std::min(narrowest, dt.at<float>(cvRound(q.y), cvRound(q.x)));
      }
      links.push_back({a, b, narrowest});
    }
  }
  std::stable_sort(links.begin(), links.end(),
                   [](const Link& x, const Link& y) { return x.narrowest > y.narrowest; });
  std::vector<std::size_t> parent(peaks.size());
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  std::vector<float> largest(peaks.size());  // per root: its group's largest disc
  for (std::size_t i = 0; i < peaks.size(); ++i) largest[i] = peaks[i].radius;
  for (const Link& l : links) {
    const std::size_t ra = findRoot(parent, l.a), rb = findRoot(parent, l.b);
    if (ra == rb || l.narrowest < kNeckRatio * std::min(largest[ra], largest[rb])) continue;
    parent[ra] = rb;
    largest[rb] = std::max(largest[ra], largest[rb]);
  }
  std::vector<std::size_t> group(peaks.size());
  for (std::size_t i = 0; i < peaks.size(); ++i) group[i] = findRoot(parent, i);
  return group;
}

// Touching objects of one colour: peaks of the distance transform grouped
// unless a neck separates them (groupPeaks); each pixel goes to the group of
// the peak whose disc it is nearest to, and a group whose share is below
// min_area (a corner's spurious peak) gives its pixels to the others. Empty
// when fewer than two groups remain: the blob has no reliable split.
std::vector<cv::Mat> splitAtNecks(const cv::Mat& part, int min_area) {
  cv::Mat padded, dt;
  cv::copyMakeBorder(part, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::distanceTransform(padded, dt, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const float r_min = static_cast<float>(std::max(3.0, 0.5 * std::sqrt(min_area / M_PI)));
  const std::vector<Peak> peaks = inscribedPeaks(dt, r_min);
  if (peaks.size() < 2) return {};
  const std::vector<std::size_t> group = groupPeaks(peaks, dt);
  std::vector<char> alive(peaks.size(), 1);
  while (true) {
    std::vector<std::size_t> groups;
    for (std::size_t i = 0; i < peaks.size(); ++i) {
      if (alive[i] && std::find(groups.begin(), groups.end(), group[i]) == groups.end())
        groups.push_back(group[i]);
    }
    if (groups.size() < 2) return {};
    std::vector<cv::Mat> parts(groups.size());
    for (cv::Mat& m : parts) m = cv::Mat::zeros(part.size(), CV_8U);
    for (int y = 0; y < part.rows; ++y) {
      for (int x = 0; x < part.cols; ++x) {
        if (!part.at<std::uint8_t>(y, x)) continue;
        const cv::Point2d q(x + 1, y + 1);  // in the padded frame of the peaks
        double best = INFINITY;
        std::size_t best_group = groups.front();
        for (std::size_t i = 0; i < peaks.size(); ++i) {
          const double d = cv::norm(q - cv::Point2d(peaks[i].at)) - peaks[i].radius;
          if (alive[i] && d < best) {
            best = d;
            best_group = group[i];
          }
        }
        const auto index = std::find(groups.begin(), groups.end(), best_group) - groups.begin();
        parts[static_cast<std::size_t>(index)].at<std::uint8_t>(y, x) = 255;
      }
    }
    bool all_large = true;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if (cv::countNonZero(parts[g]) >= min_area) continue;
      all_large = false;
      for (std::size_t i = 0; i < peaks.size(); ++i) {
        if (group[i] == groups[g]) alive[i] = 0;
      }
    }
    if (all_large) return parts;
  }
}

// pixelToFloor with H's inverse taken once, not per point (the same arithmetic).
class FloorMap {
 public:
  explicit FloorMap(const CameraModel& camera) : camera_(camera), floor_H_image_(camera.H_image_floor.inverse()) {}
  std::optional<Eigen::Vector2d> operator()(const Eigen::Vector2d& pixel) const {
    const std::optional<Eigen::Vector2d> ideal = undistortPixel(camera_, pixel);
    if (!ideal) return std::nullopt;
    const Eigen::Vector3d f = floor_H_image_ * ideal->homogeneous();
    if (!(f.z() > 0.0)) return std::nullopt;
    return f.hnormalized();
  }

 private:
  const CameraModel& camera_;
  Eigen::Matrix3d floor_H_image_;
};

// Metres per pixel near `pixel` (square root of the Jacobian determinant of
// the pixel -> floor map), for scaling pixel tolerances to the floor.
double metresPerPixel(const FloorMap& toFloor, const Eigen::Vector2d& pixel) {
  const auto f0 = toFloor(pixel);
  const auto fu = toFloor(pixel + Eigen::Vector2d(1.0, 0.0));
  const auto fv = toFloor(pixel + Eigen::Vector2d(0.0, 1.0));
  if (!f0 || !fu || !fv) return 0.0;
  Eigen::Matrix2d J;
  J.col(0) = *fu - *f0;
  J.col(1) = *fv - *f0;
  return std::sqrt(std::abs(J.determinant()));
}

// Counts of 8-bit values: median, and for hue (256 steps around the circle) the circular mean.
struct Histogram256 {
  std::array<int, 256> count{};
  int n = 0;
  void add(int v) {
    ++count[static_cast<std::size_t>(v)];
    ++n;
  }
  // Every other pixel into a second count, merged by close() before the
  // median or the mean is read: an object's pixels mostly repeat a few
  // values, and increments of one count wait on each other.
  std::array<int, 256> other{};
  void addOther(int v) {
    ++other[static_cast<std::size_t>(v)];
    ++n;
  }
  void close() {
    for (std::size_t i = 0; i < 256; ++i) count[i] += other[i];
  }
  double median() const {
    int seen = 0;
    for (int i = 0; i < 256; ++i) {
      seen += count[static_cast<std::size_t>(i)];
      if (2 * seen >= n) return i;
    }
    return 0.0;
  }
  double circularMean() const {
    double x = 0.0, y = 0.0;
    for (int i = 0; i < 256; ++i) {
      if (!count[static_cast<std::size_t>(i)]) continue;
      const double a = i * 2.0 * M_PI / 256.0;
      x += count[static_cast<std::size_t>(i)] * std::cos(a);
      y += count[static_cast<std::size_t>(i)] * std::sin(a);
    }
    const double turns = std::atan2(y, x) / (2.0 * M_PI);
    return 256.0 * (turns < 0.0 ? turns + 1.0 : turns);
  }
};

// The centroid of a closed outline and the radius about it that holds the
// outline (plus `pad`); the mean of the points when the outline has no area.
struct Extent {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
};

Extent outlineExtent(const std::vector<Eigen::Vector2d>& outline, double pad) {
  Extent e;
  if (outline.empty()) return e;
  double area2 = 0.0;  // twice the signed area (shoelace)
  Eigen::Vector2d moment = Eigen::Vector2d::Zero(), mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const Eigen::Vector2d& a = outline[i];
    const Eigen::Vector2d& b = outline[(i + 1) % outline.size()];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area2 += cross;
    moment += cross * (a + b);
    mean += a;
  }
  e.center = std::abs(area2) > 1e-12 ? Eigen::Vector2d(moment / (3.0 * area2))
                                     : Eigen::Vector2d(mean / static_cast<double>(outline.size()));
  for (const Eigen::Vector2d& p : outline) e.radius = std::max(e.radius, (p - e.center).norm());
  e.radius += pad;
  return e;
}

// The class of an object by the vote of its pixels.
struct Vote {
  static constexpr std::size_t kUnknown = SIZE_MAX;
  std::size_t k = kUnknown;  // palette index, or kUnknown
  double confidence = 0.0;   // the winner's share
  std::vector<std::pair<std::string, double>> shares;
  bool unknown() const { return k == kUnknown; }
};

// An object's outline against another object of its blob.
struct Contact {
  int other = 0;
  int points = 0;
  double share = 0.0;          // of the object's outline facing the floor or another object
  double inside_px = NAN;      // median depth of those points inside its circle (NaN: no circle)
};

// A region's contacts, and whether it is cut by the image border.
struct Contacts {
  bool border = false;
  std::vector<Contact> with;
};

std::vector<Contact> contacts(std::vector<SharedPoint> shared, int facing, const CircleFit& fit) {
  std::sort(shared.begin(), shared.end(),
            [](const SharedPoint& a, const SharedPoint& b) { return a.other < b.other; });
  std::vector<Contact> out;
  std::vector<double> inside;
  for (std::size_t i = 0; i < shared.size();) {
    std::size_t end = i;
    inside.clear();
    for (; end < shared.size() && shared[end].other == shared[i].other; ++end)
      if (fit.ok) inside.push_back(fit.radius - (shared[end].at_px - fit.center).norm());
    Contact c;
    c.other = shared[i].other;
    c.points = static_cast<int>(end - i);
    c.share = static_cast<double>(std::count_if(shared.begin() + static_cast<std::ptrdiff_t>(i),
                                                shared.begin() + static_cast<std::ptrdiff_t>(end),
                                                [](const SharedPoint& p) { return p.adjacent; })) /
              std::max(facing, 1);
    if (!inside.empty()) {
      const auto middle = inside.begin() + static_cast<std::ptrdiff_t>(inside.size() / 2);
      std::nth_element(inside.begin(), middle, inside.end());
      c.inside_px = *middle;
    }
    out.push_back(c);
    i = end;
  }
  return out;
}

class BlobMeasurer {
 public:
  BlobMeasurer(const Image& im, const Palette& palette, const CameraModel* camera, const ClassTables& tables)
      : im_(im), palette_(palette), camera_(camera), tables_(tables) {
    const bool balls = std::any_of(palette.classes.begin(), palette.classes.end(),
                                   [](const ColorClass& c) { return c.shape == ObjectShape::kBall; });
    if (camera && balls) camera_W_ = pinholePose(*camera).p_W_camera;
    if (camera) floor_.emplace(*camera);
  }

  // Measures one filled region of the vote's class, splitting it at necks
  // when one circle does not explain it. `labels` holds 1 (no class) or
  // 2 + class per ROI pixel and `hsv` the colours of its labelled pixels (for the colour statistics).
  // `contact`, for a region measured whole, gets how deep (median, px) its
  // outline against each other object of the blob runs inside its circle.
  void measure(const cv::Mat& region, const Vote& k, const cv::Mat& labels, const cv::Mat& hsv,
               cv::Point origin, const cv::Mat* owners, std::vector<DetectedObject>* out,
               Contacts* contact) const {
    DetectedObject whole = measurePart(region, nullptr, k, labels, hsv, origin, owners, contact);
    if (!whole.circular) {
      const std::vector<cv::Mat> parts = splitAtNecks(region, palette_.min_area_px);
      if (!parts.empty()) {
        for (std::size_t i = 0; i < parts.size(); ++i) {
          cv::Mat siblings = cv::Mat::zeros(region.size(), CV_8U);
          for (std::size_t j = 0; j < parts.size(); ++j) {
            if (j != i) siblings |= parts[j];
          }
          out->push_back(measurePart(parts[i], &siblings, k, labels, hsv, origin, owners, nullptr));
        }
        contact->with.clear();  // a split region's parts keep the share rule
        return;
      }
    }
    out->push_back(std::move(whole));
  }

 private:
  DetectedObject measurePart(const cv::Mat& part, const cv::Mat* siblings, const Vote& vote,
                             const cv::Mat& labels, const cv::Mat& hsv, cv::Point origin,
                             const cv::Mat* owners, Contacts* contact) const {
    DetectedObject o;
    if (vote.unknown()) {
      o.name = roleName(Role::kUnknown);
      o.role = Role::kUnknown;
    } else {
      o.name = palette_.classes[vote.k].name;
      o.role = palette_.classes[vote.k].role;
    }
    o.confidence = vote.confidence;
    o.votes = vote.shares;
    o.split = siblings != nullptr;
    o.area_px = cv::countNonZero(part);

    // Colour statistics over the part's pixels of its class (of no class for
    // an unknown object): median saturation and value, circular mean hue.
    Histogram256 hue, sat, val;
    const std::uint8_t label = vote.unknown() ? 1 : static_cast<std::uint8_t>(2 + vote.k);
    for (int y = 0; y < part.rows; ++y) {
      const std::uint8_t* in = part.ptr<std::uint8_t>(y);
      const std::uint8_t* l = labels.ptr<std::uint8_t>(y);
      const cv::Vec3b* c = hsv.ptr<cv::Vec3b>(y);
      for (int x = 0; x < part.cols; ++x) {
        if (x + 8 <= part.cols && word8(in + x) == 0) {
          x += 7;
          continue;
        }
        // Eight at once inside the part, all of its label.
        if (x + 8 <= part.cols && word8(in + x) == ~std::uint64_t{0} &&
            word8(l + x) == label * 0x0101010101010101ULL) {
          for (int k = x; k < x + 8; k += 2) {
            hue.add(c[k][0]);
            sat.add(c[k][1]);
            val.add(c[k][2]);
            hue.addOther(c[k + 1][0]);
            sat.addOther(c[k + 1][1]);
            val.addOther(c[k + 1][2]);
          }
          x += 7;
          continue;
        }
        if (!in[x] || l[x] != label) continue;
        hue.add(c[x][0]);
        sat.add(c[x][1]);
        val.add(c[x][2]);
      }
    }
    hue.close();
    sat.close();
    val.close();
    o.hue_deg = hue.circularMean() * 360.0 / 256.0;
    o.saturation = sat.median();
    o.value = val.median();

    std::vector<SharedPoint> shared;
    int facing = 0;
    const bool ball_class = !vote.unknown() && palette_.classes[vote.k].shape == ObjectShape::kBall;
    const cv::Mat roi_bgr = im_.bgr(cv::Rect(origin, part.size()));
    const DarkLimb limb{roi_bgr, hsv_, ball_class ? ClassBits{1} << vote.k : 0, tables_,
                        ball_class ? static_cast<int>(std::ceil(palette_.classes[vote.k].value[0])) : 0};
    const std::vector<Eigen::Vector2d> edges = floorFacingEdges(
        im_, part, siblings, owners, ball_class ? &limb : nullptr, origin, &o.partial, &shared, &facing);
    const bool border = o.partial;
    // Much of its outline against another object: one of them lies over the
    // other. Unless the blob's objects tell which (coveredObjects), both count
    // as partial, and neither is held to a whole disc's area.
    const auto adjacent = std::count_if(shared.begin(), shared.end(), [](const SharedPoint& p) { return p.adjacent; });
    if (static_cast<double>(adjacent) > kCoveredShare * facing) o.partial = true;
    o.edge_points = static_cast<int>(edges.size());
    CircleFitParams params;
    params.min_scale = kEdgeScalePx;
    // With a camera the floor circle is the one that must be right; in pixels a
    // tilted view's disc is an ellipse, which would only set off the restarts.
    params.restarts = camera_ == nullptr;
    const CircleFit fit = fitCircle(edges, params);
    o.fit_rms_px = fit.ok ? fit.rms : 0.0;
    // A cut or split disc has less area than its circle: only whole ones are checked.
    const bool whole = !o.partial && !o.split;
    // With a camera, roundness is judged on the floor: a tilted view makes discs ellipses.
    std::optional<CircleFit> floor_circle;  // in metres
    // A ball's silhouette on the floor is no circle: the ball is fitted to its rays.
    const bool ball =
        !vote.unknown() && palette_.classes[vote.k].shape == ObjectShape::kBall && camera_W_;
    if (camera_ && fit.ok) floor_circle = floorCircle(edges, fit.center, ball);
    if (camera_) {
      const double m_per_px = fit.ok ? metresPerPixel(*floor_, fit.center) : 0.0;
      // A ball's area is its silhouette's, not its circle's: no area test.
      o.circular =
          floor_circle && goodSingleCircle(*floor_circle, edges.size(),
                                           o.area_px * m_per_px * m_per_px, whole && !ball, m_per_px, ball);
    } else {
      o.circular = goodSingleCircle(fit, edges.size(), o.area_px, whole, 1.0);
    }
    // Only a round object's circle says where its rim runs along a contact.
    if (contact) *contact = {border, contacts(shared, facing, o.circular ? fit : CircleFit{})};
    if (o.circular) {
      o.center_px = fit.center;
      o.radius_px = fit.radius;
      if (floor_circle) {
        o.world =
            DetectedObject::World{floor_circle->center, floor_circle->radius, floor_circle->rms};
      }
      return o;
    }
    // Not a disc: the circle about the blob's centroid that holds all of it,
    // so that a planner that sees discs keeps clear of the whole blob.
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(part, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, origin);
    std::vector<Eigen::Vector2d> outline;
    for (const auto& contour : contours) {
      for (const cv::Point& p : contour) outline.emplace_back(p.x, p.y);
    }
    // The contour runs through boundary pixel centres, half a pixel inside.
    const Extent pixel = outlineExtent(outline, 0.5);
    o.center_px = pixel.center;
    o.radius_px = pixel.radius;
    if (camera_) {
      const double m_per_px = metresPerPixel(*floor_, o.center_px);
      std::vector<Eigen::Vector2d> floor;
      for (const Eigen::Vector2d& p : outline) {
        if (const auto f = (*floor_)(p)) floor.push_back(*f);
      }
      if (m_per_px > 0.0 && !floor.empty()) {
        const Extent world = outlineExtent(floor, 0.5 * m_per_px);
        o.world = DetectedObject::World{world.center, world.radius, 0.0};
      }
    }
    return o;
  }

  // The circle through the edges mapped to the floor (exact under perspective), in metres.
  // With `ball`, the ball resting on the floor that the edges' rays touch.
  std::optional<CircleFit> floorCircle(const std::vector<Eigen::Vector2d>& edges,
                                       const Eigen::Vector2d& near_px, bool ball) const {
    const double m_per_px = metresPerPixel(*floor_, near_px);
    if (!(m_per_px > 0.0)) return std::nullopt;
    std::vector<Eigen::Vector2d> floor;
    floor.reserve(edges.size());
    for (const Eigen::Vector2d& e : edges) {
      if (const auto p = (*floor_)(e)) floor.push_back(*p);
    }
    if (floor.size() != edges.size()) return std::nullopt;  // part of it off the floor
    CircleFitParams params;
    params.min_scale = kEdgeScalePx * m_per_px;
    const CircleFit fit = ball ? fitBallOnFloor(floor, *camera_W_, params) : fitCircle(floor, params);
    if (!fit.ok) return std::nullopt;
    return fit;
  }

  const Image& im_;
  const Palette& palette_;
  const CameraModel* camera_;
  const ClassTables& tables_;
  const HsvFull hsv_;
  std::optional<FloorMap> floor_;            // with a camera
  std::optional<Eigen::Vector3d> camera_W_;  // the camera's centre, when the palette has balls
};


// Colour of a pixel for telling a sharp colour edge from shading:
// chromaticity (B, G, R) / (B + G + R), which multiplicative light leaves
// alone, and log brightness.
struct Chroma {
  float b, g, r, log_sum;
};

Chroma chromaAt(const cv::Mat& bgr, int x, int y) {
  // The sum is an integer from 3 to 768: its logarithm from a table.
  static const std::array<float, 769> kLog = [] {
    std::array<float, 769> t{};
    for (std::size_t i = 1; i < t.size(); ++i) t[i] = std::log(static_cast<float>(i));
    return t;
  }();
  const cv::Vec3b& c =
      bgr.at<cv::Vec3b>(std::clamp(y, 0, bgr.rows - 1), std::clamp(x, 0, bgr.cols - 1));
  const int total = c[0] + c[1] + c[2] + 3;
  const float sum = static_cast<float>(total);
  return {(c[0] + 1.0f) / sum, (c[1] + 1.0f) / sum, (c[2] + 1.0f) / sum, kLog[static_cast<std::size_t>(total)]};
}

// Colour step between two pixels, in units of the thresholds: >= 1 is an edge.
float colourStep(const Chroma& a, const Chroma& b) {
  const float chroma = std::abs(a.b - b.b) + std::abs(a.g - b.g) + std::abs(a.r - b.r);
  return std::max(chroma / kEdgeChroma, std::abs(a.log_sum - b.log_sum) / kEdgeLogBrightness);
}

struct Segment {
  std::vector<MaskRun> runs;  // the object's pixels (ROI coordinates, raster order)
  Vote vote;
};

// The blob's labels without the thin parts of "no class" (1): those pixels
// kept only where an opening by a 5x5 disc keeps them (erosion counting
// pixels beyond the ROI as set, then dilation, as cv::morphologyEx does). By
// hand because the opening only works on the few no-class pixels, where
// OpenCV's would pass over the whole ROI.
void withoutThinNoClass(const cv::Mat& labels, cv::Mat* kept) {
  static const std::vector<cv::Point> kDisc = [] {
    const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5));
    std::vector<cv::Point> offsets;
    for (int y = 0; y < disc.rows; ++y) {
      for (int x = 0; x < disc.cols; ++x) {
        if (disc.at<std::uint8_t>(y, x)) offsets.emplace_back(x - disc.cols / 2, y - disc.rows / 2);
      }
    }
    return offsets;
  }();
  labels.copyTo(*kept);
  std::vector<cv::Point> cores;  // the pixels the erosion keeps
  for (int y = 0; y < labels.rows; ++y) {
    const std::uint8_t* row = labels.ptr<std::uint8_t>(y);
    std::uint8_t* out = kept->ptr<std::uint8_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      // Eight labels at once when none of them is 1 (no byte of w ^ 0x01... is zero).
      if (x + 8 <= labels.cols) {
        const std::uint64_t w = word8(row + x) ^ 0x0101010101010101ULL;
        if (((w - 0x0101010101010101ULL) & ~w & 0x8080808080808080ULL) == 0) {
          x += 7;
          continue;
        }
      }
      if (row[x] != 1) continue;
      out[x] = 0;
      const bool core = std::all_of(kDisc.begin(), kDisc.end(), [&](const cv::Point& o) {
        const int qx = x + o.x, qy = y + o.y;
        return qx < 0 || qy < 0 || qx >= labels.cols || qy >= labels.rows ||
               labels.at<std::uint8_t>(qy, qx) == 1;
      });
      if (core) cores.emplace_back(x, y);
    }
  }
  // The disc is symmetric, so the dilation sets the disc around each core
  // pixel; an opening only keeps pixels of the set it opens (all label 1).
  for (const cv::Point& c : cores) {
    for (const cv::Point& o : kDisc) {
      const int qx = c.x + o.x, qy = c.y + o.y;
      if (qx >= 0 && qy >= 0 && qx < labels.cols && qy < labels.rows)
        kept->at<std::uint8_t>(qy, qx) = 1;
    }
  }
}

// A run of one region's pixels.
struct RegionRun {
  int y, x0, x1;  // pixels [x0, x1) of row y
  int region;     // 1 ... n
};

// The connected regions (8-neighbours) of each nonzero label, numbered
// 1 ... n: label by label, and of one label in the order of the first 2x2
// block, in raster order, that holds a pixel of them. That is the numbering
// cv::connectedComponents gives each label's mask, which the objects' order
// (among equal areas) has always followed. Found as runs: a blob's regions
// are a few runs per row. Returns n; `numbered` gets the runs, in raster
// order, with their region's number.
int labelRegions(const cv::Mat& labels, std::vector<RegionRun>* numbered) {
  struct Run {
    int y, x0, x1;  // pixels [x0, x1) of row y
    std::uint8_t label;
  };
  std::vector<Run> runs;
  std::vector<int> parent;
  std::size_t previous = 0;  // the previous row's first run
  for (int y = 0; y < labels.rows; ++y) {
    const std::uint8_t* row = labels.ptr<std::uint8_t>(y);
    const std::size_t first = runs.size();
    for (int x = 0; x < labels.cols;) {
      const std::uint8_t v = row[x];
      // The end of a stretch of label v eight bytes at a time: the first
      // byte of the next eight that is not v is the lowest set byte of their
      // XOR with eight v's (little-endian).
      const std::uint64_t same = v * 0x0101010101010101ULL;  // eight labels v
      const int x0 = x;
      while (x + 8 <= labels.cols) {
        const std::uint64_t other = word8(row + x) ^ same;
        if (other) {
          x += __builtin_ctzll(other) >> 3;
          break;
        }
        x += 8;
      }
      if (x + 8 > labels.cols)
        while (x < labels.cols && row[x] == v) ++x;
      if (!v) continue;
      runs.push_back({y, x0, x, v});
      parent.push_back(static_cast<int>(parent.size()));
    }
    // Runs [a0, a1) and [b0, b1) of adjacent rows touch when a1 >= b0 and a0 <= b1.
    std::size_t j = previous;
    for (std::size_t i = first; i < runs.size(); ++i) {
      while (j < first && runs[j].x1 < runs[i].x0) ++j;
      for (std::size_t k = j; k < first && runs[k].x0 <= runs[i].x1; ++k) {
        if (runs[k].label != runs[i].label) continue;
        parent[static_cast<std::size_t>(findRoot(parent, static_cast<int>(k)))] =
            findRoot(parent, static_cast<int>(i));
      }
    }
    previous = first;
  }
  // Order of the regions: (label, first block), keyed by each region's root run.
  const int blocks_per_row = (labels.cols + 1) / 2;
  std::vector<long> first_block(runs.size(), LONG_MAX);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::size_t root = static_cast<std::size_t>(findRoot(parent, static_cast<int>(i)));
    const long block = static_cast<long>(runs[i].y / 2) * blocks_per_row + runs[i].x0 / 2;
    first_block[root] = std::min(first_block[root], block);
  }
  const long blocks = static_cast<long>((labels.rows + 1) / 2) * blocks_per_row;
  std::vector<std::pair<long, int>> order;  // (key, root run)
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (parent[i] == static_cast<int>(i))
      order.emplace_back(runs[i].label * blocks + first_block[i], static_cast<int>(i));
  }
  std::sort(order.begin(), order.end());
  std::vector<int> number(runs.size(), 0);  // per root run
  for (std::size_t n = 0; n < order.size(); ++n)
    number[static_cast<std::size_t>(order[n].second)] = static_cast<int>(n) + 1;
  numbered->clear();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    numbered->push_back({runs[i].y, runs[i].x0, runs[i].x1,
                         number[static_cast<std::size_t>(findRoot(parent, static_cast<int>(i)))]});
  }
  return static_cast<int>(order.size());
}

// The objects of one blob. Its pixels' labels (1: no class, 2 + k: class k)
// form connected regions; thin regions of no class (the blurred rim against
// the floor, a seam between two objects) are left out; then two regions that
// touch are one object unless the colour steps across their common boundary
// (between the pixels one step inside each) are mostly edges. Shading moves
// the colour gradually, so the lit and the shadowed sides of a ball (orange
// and red, say) join, as does a highlight; two objects meet along a sharp
// edge. Each object's class is the vote of its pixels.
std::vector<Segment> segmentBlob(const cv::Mat& labels, const cv::Mat& votes, const cv::Mat& bgr,
                                 const Palette& palette, SegmentScratch* scratch) {
  const std::size_t classes = palette.classes.size();
  withoutThinNoClass(labels, &scratch->kept);
  cv::Mat& region = scratch->region;
  thread_local std::vector<RegionRun> runs;
  const int regions = labelRegions(scratch->kept, &runs);
  if (regions == 0) return {};
  // The regions' image, for the steps between them (one region has none).
  if (regions > 1) {
    zeros(labels.size(), &region, CV_32S);
    for (const RegionRun& r : runs) std::fill(region.ptr<int>(r.y) + r.x0, region.ptr<int>(r.y) + r.x1, r.region);
  }

  // Colour steps across each pair's common boundary (4-neighbours, and
  // across a 1-pixel gap), keyed by the pair; one region has no boundary.
  std::vector<std::pair<long, float>> steps;
  static constexpr int kDx[4] = {1, 0, 2, 0};
  static constexpr int kDy[4] = {0, 1, 0, 2};
  for (int y = 0; regions > 1 && y < labels.rows; ++y) {
    const int* row = region.ptr<int>(y);
    const int* down = y + 1 < labels.rows ? region.ptr<int>(y + 1) : nullptr;
    const int* down2 = y + 2 < labels.rows ? region.ptr<int>(y + 2) : nullptr;
    for (int x = 0; x < labels.cols; ++x) {
#if defined(__SSE2__)
      // Four at a time where none is on a boundary.
      if (down2 && x + 6 <= labels.cols) {
        const auto load = [](const int* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); };
        const __m128i a4 = load(row + x);
        const __m128i same = _mm_and_si128(
            _mm_and_si128(_mm_cmpeq_epi32(a4, load(row + x + 1)), _mm_cmpeq_epi32(a4, load(row + x + 2))),
            _mm_and_si128(_mm_cmpeq_epi32(a4, load(down + x)), _mm_cmpeq_epi32(a4, load(down2 + x))));
        const __m128i skip = _mm_or_si128(same, _mm_cmpeq_epi32(a4, _mm_setzero_si128()));
        if (_mm_movemask_epi8(skip) == 0xffff) {
          x += 3;
          continue;
        }
      }
#endif
      const int a = row[x];
      if (!a) continue;
      // Inside a region (the steps' neighbours all of it) there is no boundary.
      if (x + 2 < labels.cols && down2 && row[x + 1] == a && row[x + 2] == a && down[x] == a &&
          down2[x] == a)
        continue;
      for (int d = 0; d < 4; ++d) {
        const int qx = x + kDx[d], qy = y + kDy[d];
        if (qx >= labels.cols || qy >= labels.rows) continue;
        const int b = region.at<int>(qy, qx);
        if (!b || b == a) continue;
        if (d >= 2 && region.at<int>(y + kDy[d] / 2, x + kDx[d] / 2)) continue;  // not a gap
        const int ux = kDx[d] ? 1 : 0, uy = kDy[d] ? 1 : 0;
        const float step =
            colourStep(chromaAt(bgr, x - ux, y - uy), chromaAt(bgr, qx + ux, qy + uy));
        // The same step over a baseline twice as long: an edge has made all of
        // it within the short one, shading (a lit side turning yellow as its
        // red channel clips) keeps changing the colour beyond it.
        const float wide = colourStep(chromaAt(bgr, x - kWideBaseline * ux, y - kWideBaseline * uy),
                                      chromaAt(bgr, qx + kWideBaseline * ux, qy + kWideBaseline * uy));
        steps.emplace_back(static_cast<long>(std::min(a, b)) * (regions + 1) + std::max(a, b),
                           step >= kCertainEdge || step >= kSharpShare * wide ? step : 0.0f);
      }
    }
  }
  // Pairs in increasing order, each joined when the median of its steps is no edge.
  std::sort(steps.begin(), steps.end(),
            [](const auto& s, const auto& t) { return s.first < t.first; });
  std::vector<int> parent(static_cast<std::size_t>(regions) + 1);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<float> pair_steps;
  for (std::size_t i = 0; i < steps.size();) {
    std::size_t end = i;
    pair_steps.clear();
    for (; end < steps.size() && steps[end].first == steps[i].first; ++end)
      pair_steps.push_back(steps[end].second);
    const auto middle = pair_steps.begin() + static_cast<std::ptrdiff_t>(pair_steps.size() / 2);
    std::nth_element(pair_steps.begin(), middle, pair_steps.end());
    if (*middle < 1.0f) {
      const int a = static_cast<int>(steps[i].first / (regions + 1));
      const int b = static_cast<int>(steps[i].first % (regions + 1));
      parent[static_cast<std::size_t>(findRoot(parent, a))] = findRoot(parent, b);
    }
    i = end;
  }

  // Per object (in increasing order of its root region): its pixels' votes
  // (1: no class's hue, 2 + k: class k).
  std::vector<int> object_of(static_cast<std::size_t>(regions) + 1, -1);
  std::vector<int> roots;
  for (int r = 1; r <= regions; ++r) roots.push_back(findRoot(parent, r));
  std::sort(roots.begin(), roots.end());
  roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
  for (int r = 1; r <= regions; ++r) {
    const int root = findRoot(parent, r);
    object_of[static_cast<std::size_t>(r)] =
        static_cast<int>(std::lower_bound(roots.begin(), roots.end(), root) - roots.begin());
  }
  // One pass for every object's votes and runs; the small ones are dropped after.
  const std::size_t vote_labels = classes + 2;
  std::vector<int> counts(roots.size() * vote_labels, 0);
  std::vector<std::vector<MaskRun>> object_runs(roots.size());
  for (const RegionRun& r : runs) {
    const std::size_t object = static_cast<std::size_t>(object_of[static_cast<std::size_t>(r.region)]);
    object_runs[object].push_back({r.y, r.x0, r.x1});
    const std::uint8_t* v = votes.ptr<std::uint8_t>(r.y);
    int* c = counts.data() + object * vote_labels;
    for (int x = r.x0; x < r.x1; ++x) ++c[v[x]];
  }
  std::vector<Segment> segments;
  for (std::size_t object = 0; object < roots.size(); ++object) {
    const int* c = counts.data() + object * vote_labels;
    const int total = std::accumulate(c, c + vote_labels, 0);
    if (total < palette.min_area_px) continue;
    Segment seg;
    std::size_t best = 1;
    for (std::size_t v = 2; v < vote_labels; ++v) {
      if (c[v] > c[best]) best = v;
    }
    seg.vote.k = best == 1 ? Vote::kUnknown : best - 2;
    seg.vote.confidence = static_cast<double>(c[best]) / total;
    for (std::size_t k = 0; k < classes; ++k) {
      if (c[k + 2]) seg.vote.shares.emplace_back(palette.classes[k].name, double(c[k + 2]) / total);
    }
    if (c[1]) seg.vote.shares.emplace_back(roleName(Role::kUnknown), double(c[1]) / total);
    seg.runs = std::move(object_runs[object]);
    segments.push_back(std::move(seg));
  }
  return segments;
}

// Which of a blob's objects lie partly under another: of two round ones that
// share an outline, the one it runs deeper inside (by kUnderMarginPx) lies
// under the other, which is whole there; two that only touch are whole both.
// (One circle alone cannot tell: where two colours meet, the boundary of
// their labels sits off both rims by an amount that depends on the pair.)
// Against an object that is not round, a round one's outline depth alone
// decides (kUnderAlonePx). Where it cannot be told (this object not round,
// too few points, a split part) the contact counts by its share of the
// outline, as in measurePart.
void coveredObjects(const std::vector<std::pair<std::size_t, std::size_t>>& placed,
                    const std::vector<Contacts>& contact,
                    std::vector<std::vector<DetectedObject>>* found) {
  const auto depth = [&](std::size_t a, int b) -> const Contact* {
    for (const Contact& c : contact[a].with)
      if (c.other == b) return &c;
    return nullptr;
  };
  for (std::size_t a = 0; a < contact.size(); ++a) {
    if (placed[a].first == SIZE_MAX) continue;
    DetectedObject& o = (*found)[placed[a].first][placed[a].second];
    // Pairs that cannot be told count by their share of its outline.
    bool under = false, any_decided = false;
    for (const Contact& c : contact[a].with) {
      const std::size_t b = static_cast<std::size_t>(c.other);
      const Contact* back = placed[b].first == SIZE_MAX ? nullptr : depth(b, static_cast<int>(a));
      const bool mine = c.points >= kMinSharedPoints && !std::isnan(c.inside_px);
      const bool theirs = back && back->points >= kMinSharedPoints && !std::isnan(back->inside_px);
      if (mine && theirs) {
        any_decided = true;
        under |= c.inside_px > back->inside_px + kUnderMarginPx;
      } else if (mine && back && back->points >= kMinSharedPoints) {
        // The other is not round: only this one's circle tells.
        any_decided = true;
        under |= c.inside_px > kUnderAlonePx;
      } else {
        under |= c.share > kCoveredShare;
      }
    }
    if (any_decided) o.partial = contact[a].border || under;
  }
}

}  // namespace

DetectionResult detectObjects(const cv::Mat& bgr, const Palette& palette, const CameraModel* camera,
                              DetectionWorkspace* workspace) {
  validate(palette);
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("detectObjects: expected a non-empty 8-bit 3-channel BGR image");
  }
  if (camera) {
    validate(*camera);
    if (camera->width_px != bgr.cols || camera->height_px != bgr.rows) {
      throw ParamError(
          fields::pathOf(&CameraModel::width_px),
          "the image's size [" + std::to_string(bgr.cols) + ", " + std::to_string(bgr.rows) + "]",
          "[" + std::to_string(camera->width_px) + ", " + std::to_string(camera->height_px) + "]");
    }
  }
  DetectionWorkspace local;
  DetectionWorkspace& ws = workspace ? *workspace : local;

  foregroundRuns(bgr, palette, &ws.foreground, &ws.runs, &ws.row_start);
  const std::vector<OuterBlob> blobs = outerBlobs(ws.runs, palette.min_area_px);

  const ClassTables tables = classTables(palette);
  const Image im{bgr, bgr.cols, bgr.rows};
  const BlobMeasurer measurer(im, palette, camera, tables);
  const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
  const std::size_t classes = palette.classes.size();
  std::vector<std::vector<DetectedObject>> found(classes + 1);  // the last: unknown
  const HsvFull to_hsv;
  cv::Mat hsv, blob, labels, votes;
  for (const OuterBlob& b : blobs) {
    const cv::Rect& box = b.box;
    const cv::Rect roi =
        cv::Rect(box.x - kPad, box.y - kPad, box.width + 2 * kPad, box.height + 2 * kPad) & frame;
    fillBlob(b, roi, &blob);
    // HSV only where it is read: the blob's coloured pixels, its own and
    // those of blobs in its holes (the ROI's others are left unset; its holes
    // are not coloured: no label). They are the foreground's runs in the ROI
    // that lie in the filled blob; a run lies in it whole or not at all (a
    // run of another blob is in one of its holes or outside it), so its first
    // pixel tells.
    hsv.create(roi.size(), CV_8UC3);
    zeros(roi.size(), &labels);
    zeros(roi.size(), &votes);
    for (int y = 0; y < roi.height; ++y) {
      const std::uint8_t* in = blob.ptr<std::uint8_t>(y);
      const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y + roi.y) + roi.x;
      cv::Vec3b* c = hsv.ptr<cv::Vec3b>(y);
      std::uint8_t* out = labels.ptr<std::uint8_t>(y);
      std::uint8_t* vote = votes.ptr<std::uint8_t>(y);
      const std::size_t image_row = static_cast<std::size_t>(y + roi.y);
      for (int i = ws.row_start[image_row]; i < ws.row_start[image_row + 1]; ++i) {
        const MaskRun& r = ws.runs[static_cast<std::size_t>(i)];
        const int x0 = std::max(r.x0, roi.x) - roi.x, x1 = std::min(r.x1, roi.x + roi.width) - roi.x;
        if (x0 >= x1 || !in[x0]) continue;
        classifyRun(p[x0].val, x1 - x0, bgr.dataend, to_hsv, tables, c[x0].val, out + x0, vote + x0);
      }
    }
    const std::vector<Segment> segments = segmentBlob(labels, votes, bgr(roi), palette, &ws.segments);
    std::vector<cv::Mat> regions;
    for (const Segment& seg : segments) {
      regions.emplace_back();
      fillRuns(seg.runs, cv::Rect(cv::Point(0, 0), roi.size()), &regions.back());
    }
    cv::Mat owners;
    // Per segment measured whole: where its object went, and its contacts.
    std::vector<std::pair<std::size_t, std::size_t>> placed(segments.size(), {SIZE_MAX, 0});
    std::vector<Contacts> contact(segments.size());
    for (std::size_t i = 0; i < segments.size(); ++i) {
      if (cv::countNonZero(regions[i]) < palette.min_area_px) continue;
      if (segments.size() > 1) {
        zeros(roi.size(), &owners, CV_16U);
        for (std::size_t j = 0; j < segments.size(); ++j) {
          if (j != i) owners.setTo(cv::Scalar(static_cast<double>(j + 1)), regions[j] & ~regions[i]);
        }
      }
      std::vector<DetectedObject>& into = found[segments[i].vote.unknown() ? classes : segments[i].vote.k];
      const std::size_t before = into.size();
      measurer.measure(regions[i], segments[i].vote, labels, hsv, roi.tl(), segments.size() > 1 ? &owners : nullptr,
                       &into, &contact[i]);
      if (into.size() == before + 1 && !contact[i].with.empty())
        placed[i] = {segments[i].vote.unknown() ? classes : segments[i].vote.k, before};
    }
    coveredObjects(placed, contact, &found);
  }

  DetectionResult result;
  result.width_px = bgr.cols;
  result.height_px = bgr.rows;
  for (std::vector<DetectedObject>& objects : found) {
    std::stable_sort(
        objects.begin(), objects.end(),
        [](const DetectedObject& a, const DetectedObject& b) { return a.area_px > b.area_px; });
    for (DetectedObject& o : objects) result.objects.push_back(std::move(o));
  }
  result.robot = estimateRobotPose(bgr, result, palette, camera);
  return result;
}

}  // namespace quadtrack::vision
