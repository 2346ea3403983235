// The correspondences CSV loader of `calibrate camera --points`, from a file.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/vision/vision_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  const std::string path = fuzz::scratchFile(fuzz::text(data, size), ".csv");
  fuzz::expectContract([&] { vision::loadPointsCsv(path); });
  return 0;
}
