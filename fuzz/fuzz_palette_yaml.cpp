// The palette YAML reader (vision::parsePalette), as --palette files reach it.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/vision/vision_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  fuzz::expectContract([&] { vision::parsePalette(fuzz::text(data, size), "fuzz.yaml"); });
  return 0;
}
