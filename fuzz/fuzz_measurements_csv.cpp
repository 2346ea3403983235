// The measurements CSV loader of `calibrate leg --measurements`, from a file.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/tune/measurements.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  const std::string path = fuzz::scratchFile(fuzz::text(data, size), ".csv");
  fuzz::expectContract([&] {
    std::vector<int> lines;
    const std::vector<tune::LegMeasurement> rows = tune::loadMeasurementsCsv(path, &lines);
    if (rows.size() != lines.size()) std::abort();
  });
  return 0;
}
