#include "src/vision/classify.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace quadtrack::vision {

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

namespace {

#if defined(__x86_64__) && defined(__GNUC__)
// 2 + k for the lowest set bit k of each lane (not 0): the exponent of x & -x as a float.
__attribute__((target("avx2"))) inline __m256i firstClassAvx2(__m256i x) {
  const __m256i lowest = _mm256_and_si256(x, _mm256_sub_epi32(_mm256_setzero_si256(), x));
  const __m256i e = _mm256_and_si256(_mm256_srli_epi32(_mm256_castps_si256(_mm256_cvtepi32_ps(lowest)), 23),
                                     _mm256_set1_epi32(255));
  return _mm256_sub_epi32(e, _mm256_set1_epi32(125));  // - 127 + 2
}

// HSV (HsvFull's arithmetic, the same bytes), label and vote of the n
// pixels at p (B, G, R), eight at a time in 32-bit lanes; the division and
// class tables by gathers. `end` bounds the image's data: a step loads 32
// bytes for its 24. Returns the pixels done, a multiple of 8; the caller
// finishes the run. Labels: 1 no class, 2 + k class k (classes do not
// overlap); votes: the label, or for no class 2 + the first class whose hue
// range holds the pixel's hue, or 1.
__attribute__((target("avx2"))) int classifyRunAvx2(const std::uint8_t* p, int n, const std::uint8_t* end,
                                                    const HsvFull& to_hsv, const ClassTables& t,
                                                    std::uint8_t* hsv, std::uint8_t* labels,
                                                    std::uint8_t* votes) {
  // Pixels 0-3 into the low lane, 4-7 into the high one, then each channel's
  // byte of pixel i into 32-bit lane i.
  const __m256i spread = _mm256_setr_epi32(0, 1, 2, 0, 3, 4, 5, 0);
  alignas(32) static constexpr std::int8_t kTake[3][32] = {
#define QT_TAKE(c) {c, -1, -1, -1, 3 + c, -1, -1, -1, 6 + c, -1, -1, -1, 9 + c, -1, -1, -1, \
                    c, -1, -1, -1, 3 + c, -1, -1, -1, 6 + c, -1, -1, -1, 9 + c, -1, -1, -1}
      QT_TAKE(0), QT_TAKE(1), QT_TAKE(2)
#undef QT_TAKE
  };
  const __m256i take_b = _mm256_load_si256(reinterpret_cast<const __m256i*>(kTake[0]));
  const __m256i take_g = _mm256_load_si256(reinterpret_cast<const __m256i*>(kTake[1]));
  const __m256i take_r = _mm256_load_si256(reinterpret_cast<const __m256i*>(kTake[2]));
  // (h | s << 8 | v << 16) of four pixels into 12 bytes of each lane.
  const __m256i pack3 = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,  //
                                         0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  // The low byte of each 32-bit lane into the lane's first four bytes.
  const __m256i pack1 = _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,  //
                                         0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const int* sdiv = to_hsv.saturationDivisors();
  const int* hdiv = to_hsv.hueDivisors();
  const int* hue_bits = reinterpret_cast<const int*>(t.hue.data());
  const int* sat_bits = reinterpret_cast<const int*>(t.saturation.data());
  const int* val_bits = reinterpret_cast<const int*>(t.value.data());
  const __m256i round = _mm256_set1_epi32(1 << 11), zero = _mm256_setzero_si256();
  const __m256i one = _mm256_set1_epi32(1), c255 = _mm256_set1_epi32(255);
  const __m256i c256 = _mm256_set1_epi32(256);
  int i = 0;
  for (; i + 8 <= n && p + 3 * i + 32 <= end; i += 8) {
    const __m256i raw = _mm256_permutevar8x32_epi32(
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 3 * i)), spread);
    const __m256i b = _mm256_shuffle_epi8(raw, take_b), g = _mm256_shuffle_epi8(raw, take_g),
                  r = _mm256_shuffle_epi8(raw, take_r);
    const __m256i v = _mm256_max_epi32(_mm256_max_epi32(b, g), r);
    const __m256i diff = _mm256_sub_epi32(v, _mm256_min_epi32(_mm256_min_epi32(b, g), r));
    const __m256i vr = _mm256_cmpeq_epi32(v, r), vg = _mm256_cmpeq_epi32(v, g);
    const __m256i s = _mm256_srai_epi32(
        _mm256_add_epi32(_mm256_mullo_epi32(diff, _mm256_i32gather_epi32(sdiv, v, 4)), round), 12);
    // (vr & (g - b)) + (~vr & ((vg & (b - r + 2 diff)) + (~vg & (r - g + 4 diff))))
    const __m256i when_g = _mm256_add_epi32(_mm256_sub_epi32(b, r), _mm256_slli_epi32(diff, 1));
    const __m256i when_b = _mm256_add_epi32(_mm256_sub_epi32(r, g), _mm256_slli_epi32(diff, 2));
    const __m256i not_r = _mm256_add_epi32(_mm256_and_si256(vg, when_g), _mm256_andnot_si256(vg, when_b));
    __m256i h = _mm256_add_epi32(_mm256_and_si256(vr, _mm256_sub_epi32(g, b)), _mm256_andnot_si256(vr, not_r));
    h = _mm256_srai_epi32(_mm256_add_epi32(_mm256_mullo_epi32(h, _mm256_i32gather_epi32(hdiv, diff, 4)), round),
                          12);
    h = _mm256_add_epi32(h, _mm256_and_si256(_mm256_cmpgt_epi32(zero, h), c256));
    h = _mm256_min_epi32(h, c255);
    const __m256i hue = _mm256_i32gather_epi32(hue_bits, h, 4);
    const __m256i bits = _mm256_and_si256(
        _mm256_and_si256(hue, _mm256_i32gather_epi32(sat_bits, s, 4)), _mm256_i32gather_epi32(val_bits, v, 4));
    const __m256i none = _mm256_cmpeq_epi32(bits, zero);
    const __m256i label = _mm256_blendv_epi8(firstClassAvx2(bits), one, none);
    const __m256i hue_vote = _mm256_blendv_epi8(firstClassAvx2(hue), one, _mm256_cmpeq_epi32(hue, zero));
    const __m256i vote = _mm256_blendv_epi8(label, hue_vote, none);
    // Out: the HSV bytes, the labels and the votes.
    const __m256i packed = _mm256_shuffle_epi8(
        _mm256_or_si256(h, _mm256_or_si256(_mm256_slli_epi32(s, 8), _mm256_slli_epi32(v, 16))), pack3);
    const __m128i lo = _mm256_castsi256_si128(packed), hi = _mm256_extracti128_si256(packed, 1);
    std::uint8_t out[32];
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), lo);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 12), hi);
    std::memcpy(hsv + 3 * i, out, 24);
    const __m256i l8 = _mm256_shuffle_epi8(label, pack1), v8 = _mm256_shuffle_epi8(vote, pack1);
    const std::uint32_t l_lo = static_cast<std::uint32_t>(_mm256_extract_epi32(l8, 0)),
                        l_hi = static_cast<std::uint32_t>(_mm256_extract_epi32(l8, 4));
    const std::uint32_t v_lo = static_cast<std::uint32_t>(_mm256_extract_epi32(v8, 0)),
                        v_hi = static_cast<std::uint32_t>(_mm256_extract_epi32(v8, 4));
    std::memcpy(labels + i, &l_lo, 4);
    std::memcpy(labels + i + 4, &l_hi, 4);
    std::memcpy(votes + i, &v_lo, 4);
    std::memcpy(votes + i + 4, &v_hi, 4);
  }
  return i;
}
#endif

}  // namespace

void classifyRun(const std::uint8_t* bgr, int n, const std::uint8_t* end, const HsvFull& to_hsv,
                 const ClassTables& tables, std::uint8_t* hsv, std::uint8_t* labels, std::uint8_t* votes,
                 bool vector) {
  int x = 0;
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (vector && avx2) x = classifyRunAvx2(bgr, n, end, to_hsv, tables, hsv, labels, votes);
#else
  (void)end;
  (void)vector;
#endif
  for (; x < n; ++x) {
    const std::uint8_t* p = bgr + 3 * x;
    const Hsv8 h = to_hsv(p[0], p[1], p[2]);
    hsv[3 * x] = h.h;
    hsv[3 * x + 1] = h.s;
    hsv[3 * x + 2] = h.v;
    const ClassBits bits = tables.hue[h.h] & tables.saturation[h.s] & tables.value[h.v];
    if (!bits) {
      labels[x] = 1;
      // A pixel no class claims still votes for a class of its hue (the
      // shade or the highlight of that colour).
      const ClassBits hue_bits = tables.hue[h.h];
      votes[x] = hue_bits ? static_cast<std::uint8_t>(2 + __builtin_ctz(hue_bits)) : 1;
      continue;
    }
    labels[x] = static_cast<std::uint8_t>(2 + __builtin_ctz(bits));
    votes[x] = labels[x];
  }
}

namespace {

#if defined(__x86_64__) && defined(__GNUC__)
// The same test on 32 pixels at a time with AVX2, for the CPUs that have it
// (chosen at run time: the library's baseline is SSE2, whose 3-channel
// deinterleave takes most of the SSE pass). Returns the pixels done, a
// multiple of 32; the caller finishes the row.
// The row's mask goes to `bits` (pixel x: bit x % 64 of word x / 64), for
// the runs: no mask image is written.
__attribute__((target("avx2"))) int foregroundRowAvx2(const std::uint8_t* p, int cols, int k, int v_lo,
                                                      std::uint64_t* bits) {
  // Per 128-bit lane: 16 pixels' B, G and R bytes gathered from the three
  // 16-byte thirds of their 48 bytes (-1: a zero byte).
  struct Masks {
    alignas(32) std::int8_t m[3][3][32];
    constexpr Masks() : m{} {
      for (int channel = 0; channel < 3; ++channel)
        for (int third = 0; third < 3; ++third)
          for (int i = 0; i < 32; ++i) {
            const int source = 3 * (i % 16) + channel - 16 * third;
            m[channel][third][i] = source >= 0 && source < 16 ? static_cast<std::int8_t>(source) : -1;
          }
    }
  };
  static constexpr Masks kMasks;
  __m256i masks[3][3];
  for (int c = 0; c < 3; ++c)
    for (int t = 0; t < 3; ++t) masks[c][t] = _mm256_load_si256(reinterpret_cast<const __m256i*>(kMasks.m[c][t]));
  const __m256i vk = _mm256_set1_epi16(static_cast<short>(k));
  const __m256i vlo = _mm256_set1_epi16(static_cast<short>(v_lo - 1));
  const __m256i zero = _mm256_setzero_si256();
  int x = 0;
  for (; x + 32 <= cols; x += 32) {
    // Lane 0: pixels x .. x+15, lane 1: x+16 .. x+31.
    const std::uint8_t* a = p + 3 * x;
    const std::uint8_t* b = a + 48;
    __m256i third[3];
    for (int t = 0; t < 3; ++t)
      third[t] = _mm256_inserti128_si256(
          _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + 16 * t))),
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 16 * t)), 1);
    __m256i channel[3];
    for (int c = 0; c < 3; ++c)
      channel[c] = _mm256_or_si256(_mm256_or_si256(_mm256_shuffle_epi8(third[0], masks[c][0]),
                                                   _mm256_shuffle_epi8(third[1], masks[c][1])),
                                   _mm256_shuffle_epi8(third[2], masks[c][2]));
    const __m256i v = _mm256_max_epu8(_mm256_max_epu8(channel[0], channel[1]), channel[2]);
    const __m256i c = _mm256_sub_epi8(v, _mm256_min_epu8(_mm256_min_epu8(channel[0], channel[1]), channel[2]));
    // 16-bit halves (unpack and pack work per lane, so the order comes back).
    const __m256i v0 = _mm256_unpacklo_epi8(v, zero), v1 = _mm256_unpackhi_epi8(v, zero);
    const __m256i c0 = _mm256_unpacklo_epi8(c, zero), c1 = _mm256_unpackhi_epi8(c, zero);
    // c >= (k v) >> 8 and v >= v_lo; all values are below 2^15, so signed compares hold.
    const __m256i t0 = _mm256_srli_epi16(_mm256_mullo_epi16(vk, v0), 8);
    const __m256i t1 = _mm256_srli_epi16(_mm256_mullo_epi16(vk, v1), 8);
    const __m256i m0 = _mm256_andnot_si256(_mm256_cmpgt_epi16(t0, c0), _mm256_cmpgt_epi16(v0, vlo));
    const __m256i m1 = _mm256_andnot_si256(_mm256_cmpgt_epi16(t1, c1), _mm256_cmpgt_epi16(v1, vlo));
    const __m256i mask = _mm256_packs_epi16(m0, m1);
    bits[x >> 6] |= std::uint64_t{static_cast<std::uint32_t>(_mm256_movemask_epi8(mask))} << (x & 63);
  }
  return x;
}

// The runs of a row from its mask bits (cols bits; none set beyond).
void appendBitRuns(const std::uint64_t* bits, int cols, int y, std::vector<MaskRun>* runs) {
  bool in_run = false;
  int start = 0;
  for (int w = 0; 64 * w < cols; ++w) {
    const std::uint64_t word = bits[w];
    std::uint64_t look = in_run ? ~word : word;  // the next bit that ends the current state
    while (look) {
      const int t = __builtin_ctzll(look);
      if (in_run) {
        runs->push_back({y, start, 64 * w + t});
      } else {
        start = 64 * w + t;
      }
      in_run = !in_run;
      look = (in_run ? ~word : word) & (~std::uint64_t{0} << t);
    }
  }
  if (in_run) runs->push_back({y, start, cols});
}
#endif

// The coloured foreground: every pixel that some class may claim. With
// chroma C = max - min and value V = max of B, G, R, OpenCV's 8-bit saturation
// is S = round(255 C / V), so S >= s_min implies 255 (C + 1) > k V with
// k = floor(s_min - 1), hence C + 1 > k V / 256 and C >= floor(k V / 256):
// that test, with V >= v_min, admits all such pixels and a sliver more. Rows
// in SIMD lanes (AVX2 where the CPU has it, OpenCV's universal intrinsics
// otherwise), the only work on the whole image.
class Foreground {
 public:
  Foreground(const cv::Mat& bgr, const Palette& palette, cv::Mat* row_mask) : bgr_(bgr), row_mask_(row_mask) {
    double s_min = 255.0, v_min = 255.0;
    for (const ColorClass& c : palette.classes) {
      s_min = std::min(s_min, c.saturation[0]);
      v_min = std::min(v_min, c.value[0]);
    }
    k_ = static_cast<int>(std::floor(std::max(0.0, s_min - 1.0)));  // <= 254
    v_lo_ = static_cast<int>(std::ceil(v_min));
    row_mask->create(1, bgr.cols, CV_8U);
    bits_.resize(static_cast<std::size_t>((bgr.cols + 63) / 64));
  }

  bool at(int x, int y) const {
    const std::uint8_t* p = bgr_.ptr<std::uint8_t>(y) + 3 * x;
    const int v = std::max({p[0], p[1], p[2]}), c = v - std::min({p[0], p[1], p[2]});
    return c >= (k_ * v) >> 8 && v >= v_lo_;
  }

  // The runs of row y's pixels [x0, x1), appended.
  void runs(int y, int x0, int x1, std::vector<MaskRun>* runs) {
    const std::uint8_t* p = bgr_.ptr<std::uint8_t>(y) + 3 * x0;
    const int cols = x1 - x0;
    std::uint8_t* out = row_mask_->ptr<std::uint8_t>();
    const std::size_t first = runs->size();
    int x = 0;
#if defined(__x86_64__) && defined(__GNUC__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) {
      std::fill(bits_.begin(), bits_.end(), 0);
      x = foregroundRowAvx2(p, cols, k_, v_lo_, bits_.data());
    }
    const int avx2_end = x;
#endif
#if CV_SIMD
    const cv::v_uint16 vk = cv::vx_setall_u16(static_cast<std::uint16_t>(k_));
    const cv::v_uint16 vlo = cv::vx_setall_u16(static_cast<std::uint16_t>(v_lo_));
    for (; x + cv::v_uint8::nlanes <= cols; x += cv::v_uint8::nlanes) {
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
    for (; x < cols; ++x) {
      const int b = p[3 * x], g = p[3 * x + 1], r = p[3 * x + 2];
      const int v = std::max({b, g, r}), c = v - std::min({b, g, r});
      out[x] = c >= (k_ * v) >> 8 && v >= v_lo_ ? 255 : 0;
    }
#if defined(__x86_64__) && defined(__GNUC__)
    if (avx2) {
      for (int i = avx2_end; i < cols; ++i)
        if (out[i]) bits_[static_cast<std::size_t>(i >> 6)] |= std::uint64_t{1} << (i & 63);
      appendBitRuns(bits_.data(), cols, y, runs);
    } else {
      appendRowRuns(out, cols, y, runs);  // while the row is in cache
    }
#else
    appendRowRuns(out, cols, y, runs);
#endif
    for (std::size_t i = first; x0 && i < runs->size(); ++i) {
      (*runs)[i].x0 += x0;
      (*runs)[i].x1 += x0;
    }
  }

 private:
  const cv::Mat& bgr_;
  cv::Mat* row_mask_;
  int k_ = 0, v_lo_ = 0;
  std::vector<std::uint64_t> bits_;
};

}  // namespace

// The foreground's runs, row by row. Every other row is looked at whole; a
// row between two such rows only over the span of their runs, one pixel
// wider, with a run that reaches the span's end followed to its own end, and
// at every min_area_px-th pixel: a pixel outside that span has no coloured
// 8-neighbour above or below, so its blob is a single run of that row. Such a
// blob is kept (its box holds min_area_px pixels) only when it is as long,
// and then a sample finds it and the row is looked at whole; a shorter one is
// rejected and lies in no kept blob's hole (a hole lies within its blob's
// span on the rows above and below). So the runs of every kept blob, and of
// everything in its holes, are those of the whole image's pass.
void foregroundRuns(const cv::Mat& bgr, const Palette& palette, cv::Mat* row_mask, std::vector<MaskRun>* runs,
                    std::vector<int>* row_start, bool sparse) {
  Foreground fg(bgr, palette, row_mask);
  runs->clear();
  row_start->resize(static_cast<std::size_t>(bgr.rows) + 1);
  const int cols = bgr.cols, stride = sparse ? palette.min_area_px : 0;
  const auto whole = [&](int y) { fg.runs(y, 0, cols, runs); };
  // Below this stride the samples cost about as much as the row.
  constexpr int kMinStride = 32;
  std::vector<MaskRun> next;  // the runs of row y + 1, found before row y's
  for (int y = 0; y < bgr.rows; ++y) {
    (*row_start)[static_cast<std::size_t>(y)] = static_cast<int>(runs->size());
    if (y % 2 == 0 || stride < kMinStride) {
      whole(y);
      continue;
    }
    // Row y - 1's runs are the last ones appended; row y + 1's go to `next`.
    next.clear();
    if (y + 1 < bgr.rows) fg.runs(y + 1, 0, cols, &next);
    int lo = cols, hi = 0;
    for (int i = (*row_start)[static_cast<std::size_t>(y - 1)]; i < static_cast<int>(runs->size()); ++i) {
      lo = std::min(lo, (*runs)[static_cast<std::size_t>(i)].x0);
      hi = std::max(hi, (*runs)[static_cast<std::size_t>(i)].x1);
    }
    for (const MaskRun& r : next) {
      lo = std::min(lo, r.x0);
      hi = std::max(hi, r.x1);
    }
    const int x0 = std::max(lo - 1, 0), x1 = std::min(hi + 1, cols);
    bool sampled = false;
    for (int x = 0; x < cols && !sampled; x += stride) sampled = (x < x0 || x >= x1) && fg.at(x, y);
    if (sampled || (x0 == 0 && x1 == cols)) {
      whole(y);
    } else if (x0 < x1) {
      const std::size_t first = runs->size();
      fg.runs(y, x0, x1, runs);
      if (runs->size() > first) {
        MaskRun& left = (*runs)[first];
        if (left.x0 == x0)
          while (left.x0 > 0 && fg.at(left.x0 - 1, y)) --left.x0;
        MaskRun& right = runs->back();
        if (right.x1 == x1)
          while (right.x1 < cols && fg.at(right.x1, y)) ++right.x1;
      }
    }
    if (y + 1 < bgr.rows) {
      (*row_start)[static_cast<std::size_t>(y + 1)] = static_cast<int>(runs->size());
      runs->insert(runs->end(), next.begin(), next.end());
      ++y;
    }
  }
  row_start->back() = static_cast<int>(runs->size());
}


}  // namespace quadtrack::vision
