// The planner YAML reader (io::parsePlannerConfig), as --planner files reach it.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/io/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  fuzz::expectContract([&] { io::parsePlannerConfig(fuzz::text(data, size), "fuzz.yaml"); });
  return 0;
}
