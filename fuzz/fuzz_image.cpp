// Images through the decode path of `detect --image` and `calibrate camera
// --image` (vision::readColorImage / readGrayImage: file, header, bounds,
// OpenCV's codecs), colour or grey by the first byte.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/vision/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  const std::string path = fuzz::scratchFile(fuzz::text(data, size), ".img");
  const bool gray = size > 0 && (data[size - 1] & 1u) != 0;
  fuzz::expectContract([&] {
    const cv::Mat image = gray ? vision::readGrayImage(path) : vision::readColorImage(path);
    if (image.empty() || static_cast<std::int64_t>(image.cols) * image.rows > vision::kMaxImagePixels)
      std::abort();
  });
  return 0;
}
