#pragma once
// Each coloured pixel's 8-bit HSV, class label and vote (the detector's step
// 2, docs/commands/vision.md "quadtrack detect"), in SIMD lanes where the CPU
// has AVX2 and the same bytes as the scalar arithmetic everywhere.

#include <array>
#include <cstdint>

#include "quadtrack/vision/hsv.hpp"
#include "quadtrack/vision/palette.hpp"

namespace quadtrack::vision {

using ClassBits = std::uint32_t;

// Bit k set when class k admits the channel value (8-bit HSV_FULL, hue 0-255).
struct ClassTables {
  std::array<ClassBits, 256> hue{}, saturation{}, value{};
};

ClassTables classTables(const Palette& palette);

// The n pixels at bgr (B, G, R bytes): their HSV into hsv (3 bytes each), their
// labels (1: no class, 2 + k: class k; classes do not overlap) and their votes
// (the label, or for a pixel of no class 2 + the first class whose hue range
// holds its hue, else 1). `end` is the end of the image's data: the vector
// path reads up to 8 bytes beyond a step's pixels, never beyond `end`. With
// `vector` false, the scalar arithmetic alone (what the vector path must equal).
void classifyRun(const std::uint8_t* bgr, int n, const std::uint8_t* end, const HsvFull& to_hsv,
                 const ClassTables& tables, std::uint8_t* hsv, std::uint8_t* labels, std::uint8_t* votes,
                 bool vector = true);

}  // namespace quadtrack::vision
