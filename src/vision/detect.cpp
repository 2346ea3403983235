#include "quadtrack/vision/detect.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/vision/circle_fit.hpp"

namespace quadtrack::vision {

namespace {

constexpr int kPad = 3;                // ROI margin: the sub-pixel edge search looks 2 px out
constexpr double kMinContrast = 12.0;  // chroma levels; below it an edge stays at the pixel crack
constexpr double kEdgeScalePx = 0.05;  // floor on the circle fit's robust scale [px]
// A blob is one circle when its edges fit one this well; otherwise a split is tried.
constexpr double kGoodFitInliers = 0.7;  // a notch of up to 30 % of the rim is tolerated
constexpr double kGoodFitRmsPx = 0.6;
constexpr double kGoodFitRmsRelative = 0.03;
constexpr double kGoodFitAreaRelative = 0.1;
// Two groups of distance-transform peaks are one object unless the blob
// narrows between them below this fraction of the smaller group's largest
// inscribed radius (a neck: touching objects).
constexpr double kNeckRatio = 0.7;
constexpr std::size_t kMaxPeaks = 64;  // inscribed discs considered per blob

using ClassBits = std::uint32_t;

// Bit k set when class k admits the channel value (8-bit HSV_FULL, hue 0-255).
struct ClassTables {
  std::array<ClassBits, 256> hue{}, saturation{}, value{};
};

ClassTables classTables(const Palette& palette) {
  ClassTables t;
  for (std::size_t k = 0; k < palette.classes.size(); ++k) {
    const ColorClass& c = palette.classes[k];
    const ClassBits bit = ClassBits{1} << k;
    for (int i = 0; i < 256; ++i) {
      if (c.hueContains(i * 360.0 / 256.0)) t.hue[static_cast<std::size_t>(i)] |= bit;
      if (i >= c.saturation[0] && i <= c.saturation[1])
        t.saturation[static_cast<std::size_t>(i)] |= bit;
      if (i >= c.value[0] && i <= c.value[1]) t.value[static_cast<std::size_t>(i)] |= bit;
    }
  }
  return t;
}

// The coloured foreground: every pixel that some class may claim. With
// chroma C = max - min and value V = max of B, G, R, OpenCV's 8-bit saturation
// is S = round(255 C / V), so S >= s_min implies 255 (C + 1) > k V with
// k = floor(s_min - 1), hence C + 1 > k V / 256 and C >= floor(k V / 256):
// that test, with V >= v_min, admits all such pixels and a sliver more. One
// pass of OpenCV's universal intrinsics, the only work on the whole image.
void foregroundMask(const cv::Mat& bgr, const Palette& palette, cv::Mat* mask) {
  double s_min = 255.0, v_min = 255.0;
  for (const ColorClass& c : palette.classes) {
    s_min = std::min(s_min, c.saturation[0]);
    v_min = std::min(v_min, c.value[0]);
  }
  const int k = static_cast<int>(std::floor(std::max(0.0, s_min - 1.0)));  // <= 254
  const int v_lo = static_cast<int>(std::ceil(v_min));
  mask->create(bgr.size(), CV_8U);
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(y);
    std::uint8_t* out = mask->ptr<std::uint8_t>(y);
    int x = 0;
#if CV_SIMD
    const cv::v_uint16 vk = cv::vx_setall_u16(static_cast<std::uint16_t>(k));
    const cv::v_uint16 vlo = cv::vx_setall_u16(static_cast<std::uint16_t>(v_lo));
    for (; x + cv::v_uint8::nlanes <= bgr.cols; x += cv::v_uint8::nlanes) {
      cv::v_uint8 b, g, r;
      cv::v_load_deinterleave(p + 3 * x, b, g, r);
      const cv::v_uint8 v = cv::v_max(cv::v_max(b, g), r);
      const cv::v_uint8 c = v - cv::v_min(cv::v_min(b, g), r);
      cv::v_uint16 v0, v1, c0, c1;
      cv::v_expand(v, v0, v1);
      cv::v_expand(c, c0, c1);
      // k V <= 254 * 255 fits in 16 bits.
      const cv::v_uint16 m0 = (c0 >= (cv::v_mul_wrap(vk, v0) >> 8)) & (v0 >= vlo);
      const cv::v_uint16 m1 = (c1 >= (cv::v_mul_wrap(vk, v1) >> 8)) & (v1 >= vlo);
      cv::v_store(out + x, cv::v_pack_b(m0, m1));
    }
#endif
    for (; x < bgr.cols; ++x) {
      const int b = p[3 * x], g = p[3 * x + 1], r = p[3 * x + 2];
      const int v = std::max({b, g, r}), c = v - std::min({b, g, r});
      out[x] = c >= (k * v) >> 8 && v >= v_lo ? 255 : 0;
    }
  }
}

struct Image {
  const cv::Mat& bgr;
  int width, height;
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  // max - min of B, G, R at the nearest pixel inside the image.
  double chromaAt(int x, int y) const {
    const cv::Vec3b& c =
        bgr.at<cv::Vec3b>(std::clamp(y, 0, height - 1), std::clamp(x, 0, width - 1));
    return std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]});
  }
};

// Where, along the line from blob pixel (x, y) through its outside neighbour
// (x + dx, y + dy), the chroma crosses half-way between the blob's and the
// floor's: a sub-pixel edge that does not depend on the class thresholds and
// follows shading and uneven light. 0 is the blob pixel, 1 the neighbour;
// 0.5 (the pixel crack) when the contrast is too low to tell.
double edgeCrossing(const Image& im, int x, int y, int dx, int dy) {
  std::array<double, 6> s;  // positions -2 ... 3
  for (int k = -2; k <= 3; ++k)
    s[static_cast<std::size_t>(k + 2)] = im.chromaAt(x + k * dx, y + k * dy);
  const double inner = std::max({s[0], s[1], s[2]});
  const double outer = std::min({s[3], s[4], s[5]});
  if (inner - outer < kMinContrast) return 0.5;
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

// The outline of `part` (ROI coordinates, offset `origin` in the image) where
// it faces the floor: not where it meets the image border or a sibling part.
std::vector<Eigen::Vector2d> floorFacingEdges(const Image& im, const cv::Mat& part,
                                              const cv::Mat* siblings, cv::Point origin,
                                              bool* partial) {
  static constexpr int kDx[4] = {1, -1, 0, 0};
  static constexpr int kDy[4] = {0, 0, 1, -1};
  std::vector<Eigen::Vector2d> edges;
  *partial = false;
  for (int y = 0; y < part.rows; ++y) {
    const std::uint8_t* row = part.ptr<std::uint8_t>(y);
    for (int x = 0; x < part.cols; ++x) {
      if (!row[x]) continue;
      const int gx = x + origin.x, gy = y + origin.y;
      if (gx == 0 || gy == 0 || gx == im.width - 1 || gy == im.height - 1) *partial = true;
      for (int d = 0; d < 4; ++d) {
        const int qx = x + kDx[d], qy = y + kDy[d];
        if (!im.inside(gx + kDx[d], gy + kDy[d])) continue;
        const bool in_roi = qx >= 0 && qy >= 0 && qx < part.cols && qy < part.rows;
        if (in_roi && part.at<std::uint8_t>(qy, qx)) continue;
        if (in_roi && siblings && siblings->at<std::uint8_t>(qy, qx)) continue;
        const double t = edgeCrossing(im, gx, gy, kDx[d], kDy[d]);
        edges.emplace_back(gx + t * kDx[d], gy + t * kDy[d]);
      }
    }
  }
  return edges;
}

// The region with its holes filled (highlights, a ring's inside).
cv::Mat fillHoles(const cv::Mat& region) {
  std::vector<std::vector<cv::Point>> outer;
  cv::findContours(region, outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled = cv::Mat::zeros(region.size(), CV_8U);
  cv::drawContours(filled, outer, -1, cv::Scalar(255), cv::FILLED);
  return filled;
}

// Whether edges fit one circle well: most of them inliers, a small spread, and
// (for a whole blob) an area close to the circle's. Units are the fit's:
// `unit` is one pixel in them, `area` the blob's area in them squared.
bool goodSingleCircle(const CircleFit& fit, std::size_t edges, double area, bool whole,
                      double unit) {
  if (!fit.ok) return false;
  if (fit.inliers < kGoodFitInliers * static_cast<double>(edges)) return false;
  if (fit.rms > std::max(kGoodFitRmsPx * unit, kGoodFitRmsRelative * fit.radius)) return false;
  if (!whole) return true;
  const double disc = M_PI * fit.radius * fit.radius;
  return std::abs(area - disc) <= kGoodFitAreaRelative * disc;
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

std::size_t findRoot(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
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

// Metres per pixel near `pixel` (square root of the Jacobian determinant of
// the pixel -> floor map), for scaling pixel tolerances to the floor.
double metresPerPixel(const CameraModel& camera, const Eigen::Vector2d& pixel) {
  const auto f0 = pixelToFloor(camera, pixel);
  const auto fu = pixelToFloor(camera, pixel + Eigen::Vector2d(1.0, 0.0));
  const auto fv = pixelToFloor(camera, pixel + Eigen::Vector2d(0.0, 1.0));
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

class BlobMeasurer {
 public:
  BlobMeasurer(const Image& im, const Palette& palette, const CameraModel* camera)
      : im_(im), palette_(palette), camera_(camera) {}

  // Measures one filled region of class k, splitting it at necks when one
  // circle does not explain it. `labels` holds 2 + class per ROI pixel and
  // `hsv` the ROI's colours (for the colour statistics).
  void measure(const cv::Mat& region, std::size_t k, const cv::Mat& labels, const cv::Mat& hsv,
               cv::Point origin, std::vector<DetectedObject>* out) const {
    DetectedObject whole = measurePart(region, nullptr, k, labels, hsv, origin);
    if (!whole.circular) {
      const std::vector<cv::Mat> parts = splitAtNecks(region, palette_.min_area_px);
      if (!parts.empty()) {
        for (std::size_t i = 0; i < parts.size(); ++i) {
          cv::Mat siblings = cv::Mat::zeros(region.size(), CV_8U);
          for (std::size_t j = 0; j < parts.size(); ++j) {
            if (j != i) siblings |= parts[j];
          }
          out->push_back(measurePart(parts[i], &siblings, k, labels, hsv, origin));
        }
        return;
      }
    }
    out->push_back(std::move(whole));
  }

 private:
  DetectedObject measurePart(const cv::Mat& part, const cv::Mat* siblings, std::size_t k,
                             const cv::Mat& labels, const cv::Mat& hsv, cv::Point origin) const {
    const ColorClass& cls = palette_.classes[k];
    DetectedObject o;
    o.name = cls.name;
    o.role = cls.role;
    o.split = siblings != nullptr;
    o.area_px = cv::countNonZero(part);

    // Colour statistics over the part's classified pixels: median saturation
    // and value, circular mean hue.
    Histogram256 hue, sat, val;
    const std::uint8_t label = static_cast<std::uint8_t>(2 + k);
    for (int y = 0; y < part.rows; ++y) {
      for (int x = 0; x < part.cols; ++x) {
        if (!part.at<std::uint8_t>(y, x) || labels.at<std::uint8_t>(y, x) != label) continue;
        const cv::Vec3b c = hsv.at<cv::Vec3b>(y, x);
        hue.add(c[0]);
        sat.add(c[1]);
        val.add(c[2]);
      }
    }
    o.hue_deg = hue.circularMean() * 360.0 / 256.0;
    o.saturation = sat.median();
    o.value = val.median();

    const std::vector<Eigen::Vector2d> edges =
        floorFacingEdges(im_, part, siblings, origin, &o.partial);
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
    if (camera_ && fit.ok) floor_circle = floorCircle(edges, fit.center);
    if (camera_) {
      const double m_per_px = fit.ok ? metresPerPixel(*camera_, fit.center) : 0.0;
      o.circular =
          floor_circle && goodSingleCircle(*floor_circle, edges.size(),
                                           o.area_px * m_per_px * m_per_px, whole, m_per_px);
    } else {
      o.circular = goodSingleCircle(fit, edges.size(), o.area_px, whole, 1.0);
    }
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
      const double m_per_px = metresPerPixel(*camera_, o.center_px);
      std::vector<Eigen::Vector2d> floor;
      for (const Eigen::Vector2d& p : outline) {
        if (const auto f = pixelToFloor(*camera_, p)) floor.push_back(*f);
      }
      if (m_per_px > 0.0 && !floor.empty()) {
        const Extent world = outlineExtent(floor, 0.5 * m_per_px);
        o.world = DetectedObject::World{world.center, world.radius, 0.0};
      }
    }
    return o;
  }

  // The circle through the edges mapped to the floor (exact under perspective), in metres.
  std::optional<CircleFit> floorCircle(const std::vector<Eigen::Vector2d>& edges,
                                       const Eigen::Vector2d& near_px) const {
    const double m_per_px = metresPerPixel(*camera_, near_px);
    if (!(m_per_px > 0.0)) return std::nullopt;
    std::vector<Eigen::Vector2d> floor;
    floor.reserve(edges.size());
    for (const Eigen::Vector2d& e : edges) {
      if (const auto p = pixelToFloor(*camera_, e)) floor.push_back(*p);
    }
    if (floor.size() != edges.size()) return std::nullopt;  // part of it off the floor
    CircleFitParams params;
    params.min_scale = kEdgeScalePx * m_per_px;
    const CircleFit fit = fitCircle(floor, params);
    if (!fit.ok) return std::nullopt;
    return fit;
  }

  const Image& im_;
  const Palette& palette_;
  const CameraModel* camera_;
};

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
          "camera.image_size",
          "the image's size [" + std::to_string(bgr.cols) + ", " + std::to_string(bgr.rows) + "]",
          "[" + std::to_string(camera->width_px) + ", " + std::to_string(camera->height_px) + "]");
    }
  }
  DetectionWorkspace local;
  DetectionWorkspace& ws = workspace ? *workspace : local;

  foregroundMask(bgr, palette, &ws.foreground);
  std::vector<std::vector<cv::Point>> blobs;
  cv::findContours(ws.foreground, blobs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);

  const ClassTables tables = classTables(palette);
  const Image im{bgr, bgr.cols, bgr.rows};
  const BlobMeasurer measurer(im, palette, camera);
  const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
  const std::size_t classes = palette.classes.size();
  std::vector<std::vector<DetectedObject>> found(classes);
  cv::Mat hsv, blob, labels, region_labels, stats, centroids;
  for (std::size_t b = 0; b < blobs.size(); ++b) {
    const cv::Rect box = cv::boundingRect(blobs[b]);
    if (box.area() < palette.min_area_px) continue;
    const cv::Rect roi =
        cv::Rect(box.x - kPad, box.y - kPad, box.width + 2 * kPad, box.height + 2 * kPad) & frame;
    blob = cv::Mat::zeros(roi.size(), CV_8U);
    cv::drawContours(blob, blobs, static_cast<int>(b), cv::Scalar(255), cv::FILLED, cv::LINE_8,
                     cv::noArray(), INT_MAX, -roi.tl());
    cv::cvtColor(bgr(roi), hsv, cv::COLOR_BGR2HSV_FULL);
    labels = cv::Mat::zeros(roi.size(), CV_8U);
    std::vector<int> count(classes, 0);
    for (int y = 0; y < roi.height; ++y) {
      const std::uint8_t* in = blob.ptr<std::uint8_t>(y);
      const cv::Vec3b* c = hsv.ptr<cv::Vec3b>(y);
      std::uint8_t* out = labels.ptr<std::uint8_t>(y);
      for (int x = 0; x < roi.width; ++x) {
        if (!in[x]) continue;
        const ClassBits bits =
            tables.hue[c[x][0]] & tables.saturation[c[x][1]] & tables.value[c[x][2]];
        if (!bits) {
          out[x] = 1;
          continue;
        }
        const int k = __builtin_ctz(bits);  // classes do not overlap (validate)
        out[x] = static_cast<std::uint8_t>(2 + k);
        ++count[static_cast<std::size_t>(k)];
      }
    }
    for (std::size_t k = 0; k < classes; ++k) {
      if (count[k] == 0) continue;
      const cv::Mat mask = labels == static_cast<int>(2 + k);
      const int n =
          cv::connectedComponentsWithStats(mask, region_labels, stats, centroids, 8, CV_32S);
      for (int r = 1; r < n; ++r) {
        const cv::Rect rbox(stats.at<int>(r, cv::CC_STAT_LEFT), stats.at<int>(r, cv::CC_STAT_TOP),
                            stats.at<int>(r, cv::CC_STAT_WIDTH),
                            stats.at<int>(r, cv::CC_STAT_HEIGHT));
        if (rbox.area() < palette.min_area_px) continue;
        const cv::Mat region = fillHoles(region_labels == r);
        if (cv::countNonZero(region) < palette.min_area_px) continue;
        measurer.measure(region, k, labels, hsv, roi.tl(), &found[k]);
      }
    }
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
