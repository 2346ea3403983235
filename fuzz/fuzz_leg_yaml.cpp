// The leg YAML reader (io::parseLegConfig), as --leg files reach it.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/io/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  fuzz::expectContract([&] { io::parseLegConfig(fuzz::text(data, size), "fuzz.yaml"); });
  return 0;
}
