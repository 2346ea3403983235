// The link's latency histogram (net/latency.hpp): percentiles of a run of any
// length in constant memory, at 10 us below a second and 10 ms up to 100 s.
#include <doctest/doctest.h>

#include "quadtrack/net/latency.hpp"

namespace quadtrack::net {

TEST_CASE("latency percentiles are their bin's upper edge, never above the largest sample") {
  LatencyHistogram h;
  CHECK(h.stats().count == 0);
  for (int k = 1; k <= 100; ++k) h.add(k + 0.005);  // 1.005 .. 100.005 ms
  const LatencyStats s = h.stats();
  CHECK(s.count == 100);
  CHECK(s.p50_ms == doctest::Approx(50.01).epsilon(1e-9));  // the 50th sample's 10 us bin
  CHECK(s.p99_ms == doctest::Approx(99.01).epsilon(1e-9));
  CHECK(s.max_ms == doctest::Approx(100.005).epsilon(1e-12));
  LatencyHistogram one;
  one.add(0.004);
  CHECK(one.stats().p50_ms == doctest::Approx(0.004).epsilon(1e-12));  // the bin's edge 0.01 is above it
}

TEST_CASE("delays of seconds keep their percentiles (10 ms bins up to 100 s), longer ones their maximum") {
  LatencyHistogram h;
  for (int k = 0; k < 98; ++k) h.add(2500.0);
  h.add(61234.0);
  h.add(250000.0);  // beyond the last bin
  const LatencyStats s = h.stats();
  CHECK(s.p50_ms == doctest::Approx(2510.0).epsilon(1e-9));
  CHECK(s.p99_ms == doctest::Approx(61240.0).epsilon(1e-9));
  CHECK(s.max_ms == 250000.0);
}

}  // namespace quadtrack::net
