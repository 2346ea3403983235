#include "quadtrack/net/latency.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack::net {

void LatencyHistogram::add(double ms) {
  const auto bin = static_cast<std::size_t>(std::min(std::max(ms, 0.0) / kBinMs, double(kBins - 1)));
  ++bins_[bin];
  ++count_;
  max_ = std::max(max_, ms);
}

LatencyStats LatencyHistogram::stats() const {
  LatencyStats s;
  s.count = count_;
  s.max_ms = max_;
  s.p50_ms = quantile(0.5);
  s.p99_ms = quantile(0.99);
  return s;
}

double LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBins; ++i)
    if ((seen += bins_[i]) >= rank) return std::min((static_cast<double>(i) + 1) * kBinMs, max_);  // the bin's upper edge
  return max_;
}

}  // namespace quadtrack::net
