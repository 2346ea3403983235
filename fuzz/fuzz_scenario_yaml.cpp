// The scenario YAML reader (io::parseScenario), as --scenario files reach it.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/io/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  fuzz::expectContract([&] { io::parseScenario(fuzz::text(data, size), "fuzz.yaml"); });
  return 0;
}
