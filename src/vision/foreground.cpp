#include "src/vision/foreground.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core/hal/intrin.hpp>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace quadtrack::vision {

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

// The same test on 64 pixels at a time with AVX-512 (BW for the byte and
// word lanes, VBMI for the byte permutes that take each channel out of the
// 192 bytes in two steps), for the CPUs that have it: half the AVX2 pass's
// steps, the compares on bytes, and the mask comes out of them as bits (the
// row function's share of BM_Detect_720p's time: 11 % in AVX2, 6 % in
// AVX-512).
__attribute__((target("avx512f,avx512bw,avx512vbmi"))) int foregroundRowAvx512(const std::uint8_t* p, int cols,
                                                                                int k, int v_lo,
                                                                                std::uint64_t* bits) {
  // Channel c of pixel i is byte 3 i + c of the 192: from the first two
  // registers (a 7-bit index) when below 128, else from the third.
  struct Indices {
    alignas(64) std::uint8_t low[3][64], high[3][64];
    std::uint64_t from_high[3];
    constexpr Indices() : low{}, high{}, from_high{} {
      for (int c = 0; c < 3; ++c)
        for (int i = 0; i < 64; ++i) {
          const int source = 3 * i + c;
          low[c][i] = static_cast<std::uint8_t>(source & 127);
          high[c][i] = static_cast<std::uint8_t>(source & 63);
          if (source >= 128) from_high[c] |= std::uint64_t{1} << i;
        }
    }
  };
  static constexpr Indices kIdx;
  __m512i low[3], high[3];
  for (int c = 0; c < 3; ++c) {
    low[c] = _mm512_load_si512(kIdx.low[c]);
    high[c] = _mm512_load_si512(kIdx.high[c]);
  }
  const __m512i vk = _mm512_set1_epi16(static_cast<short>(k));
  const __m512i vlo = _mm512_set1_epi8(static_cast<char>(v_lo));
  const __m512i zero = _mm512_setzero_si512();
  int x = 0;
  for (; x + 64 <= cols; x += 64) {
    const std::uint8_t* a = p + 3 * x;
    const __m512i a0 = _mm512_loadu_si512(a), a1 = _mm512_loadu_si512(a + 64), a2 = _mm512_loadu_si512(a + 128);
    __m512i channel[3];
    for (int c = 0; c < 3; ++c)
      channel[c] = _mm512_mask_permutexvar_epi8(_mm512_permutex2var_epi8(a0, low[c], a1), kIdx.from_high[c],
                                                high[c], a2);
    const __m512i v = _mm512_max_epu8(_mm512_max_epu8(channel[0], channel[1]), channel[2]);
    const __m512i ch = _mm512_sub_epi8(v, _mm512_min_epu8(_mm512_min_epu8(channel[0], channel[1]), channel[2]));
    // (k v) >> 8 as the high word of (v << 8) k, back in bytes (pack undoes
    // unpack's order; k v >> 8 <= 253 fits), then c >= it and v >= v_lo.
    const __m512i t = _mm512_packus_epi16(_mm512_mulhi_epu16(_mm512_unpacklo_epi8(zero, v), vk),
                                          _mm512_mulhi_epu16(_mm512_unpackhi_epi8(zero, v), vk));
    const std::uint64_t mask = _mm512_cmpge_epu8_mask(ch, t) & _mm512_cmpge_epu8_mask(v, vlo);
    // x is a multiple of 64: the word is the row's.
    bits[x >> 6] = mask;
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

}  // namespace

// The coloured foreground: every pixel that some class may claim. With
// chroma C = max - min and value V = max of B, G, R, OpenCV's 8-bit saturation
// is S = round(255 C / V), so S >= s_min implies 255 (C + 1) > k V with
// k = floor(s_min - 1), hence C + 1 > k V / 256 and C >= floor(k V / 256):
// that test, with V >= v_min, admits all such pixels and a sliver more. One
// pass of OpenCV's universal intrinsics (AVX2 or AVX-512 where the CPU has
// them), the only work on the whole image.
void foregroundRuns(const cv::Mat& bgr, const Palette& palette, cv::Mat* row_mask, std::vector<MaskRun>* runs,
                    std::vector<int>* row_start, ForegroundLanes widest) {
  double s_min = 255.0, v_min = 255.0;
  for (const ColorClass& c : palette.classes) {
    s_min = std::min(s_min, c.saturation[0]);
    v_min = std::min(v_min, c.value[0]);
  }
  const int k = static_cast<int>(std::floor(std::max(0.0, s_min - 1.0)));  // <= 254
  const int v_lo = static_cast<int>(std::ceil(v_min));
  row_mask->create(1, bgr.cols, CV_8U);
  runs->clear();
  row_start->resize(static_cast<std::size_t>(bgr.rows) + 1);
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool cpu_avx2 = __builtin_cpu_supports("avx2");
  static const bool cpu_avx512 = __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vbmi");
  const bool avx2 = cpu_avx2 && widest >= ForegroundLanes::kAvx2;
  const bool avx512 = avx2 && cpu_avx512 && widest >= ForegroundLanes::kAvx512;
#else
  (void)widest;
#endif
  std::vector<std::uint64_t> bits(static_cast<std::size_t>((bgr.cols + 63) / 64));
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(y);
    std::uint8_t* out = row_mask->ptr<std::uint8_t>();
    (*row_start)[static_cast<std::size_t>(y)] = static_cast<int>(runs->size());
    int x = 0;
#if defined(__x86_64__) && defined(__GNUC__)
    if (avx2) {
      std::fill(bits.begin(), bits.end(), 0);
      x = avx512 ? foregroundRowAvx512(p, bgr.cols, k, v_lo, bits.data()) : 0;
      x += foregroundRowAvx2(p + 3 * x, bgr.cols - x, k, v_lo, bits.data() + x / 64);
    }
    const int avx2_end = x;
#endif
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
#if defined(__x86_64__) && defined(__GNUC__)
    if (avx2) {
      for (int i = avx2_end; i < bgr.cols; ++i)
        if (out[i]) bits[static_cast<std::size_t>(i >> 6)] |= std::uint64_t{1} << (i & 63);
      appendBitRuns(bits.data(), bgr.cols, y, runs);
      continue;
    }
#endif
    appendRowRuns(out, bgr.cols, y, runs);  // while the row is in cache
  }
  row_start->back() = static_cast<int>(runs->size());
}

}  // namespace quadtrack::vision
