// libFuzzer: the wire decoder of "redetect" messages (fuzz_wire.hpp).
#include "fuzz/fuzz_wire.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return quadtrack::fuzz::fuzzWire("redetect", data, size);
}
