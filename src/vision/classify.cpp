#include "src/vision/classify.hpp"

#include <cstring>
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

}  // namespace quadtrack::vision
