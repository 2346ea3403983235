// The camera YAML reader (vision::parseCamera), as --camera files reach it.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/vision/vision_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  fuzz::expectContract([&] { vision::parseCamera(fuzz::text(data, size), "fuzz.yaml"); });
  return 0;
}
