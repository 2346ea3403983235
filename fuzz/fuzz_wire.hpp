#pragma once
// The wire format's decoders (include/quadtrack/net/wire.hpp): any bytes
// under a kind's name are a message or a counted drop, never a crash, an
// exception or a sanitizer report; a decoded message encodes and decodes back
// to itself.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "quadtrack/net/wire.hpp"

namespace quadtrack::fuzz {

inline int fuzzWire(const char* kind, const std::uint8_t* data, std::size_t size) {
  net::DecoderLimits limits;
  limits.max_frame_bytes = 1 << 20;
  net::Decoder decoder(limits);
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const auto m = decoder.decode(kind, bytes);
  if (m) {
    net::Decoder again(limits);
    const auto back = again.decode(kind, net::encode(*m));
    if (!back || net::encode(*back) != net::encode(*m)) std::abort();
  } else if (decoder.drops().total() != 1) {
    std::abort();  // a drop is counted exactly once
  }
  return 0;
}

}  // namespace quadtrack::fuzz
