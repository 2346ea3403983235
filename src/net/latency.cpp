#include "quadtrack/net/latency.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack::net {

std::size_t LatencyHistogram::binOf(double ms) {
  ms = std::max(ms, 0.0);
  if (ms < kFineEndMs) return std::min(static_cast<std::size_t>(ms / kFineBinMs), kFineBins - 1);
  return std::min(kFineBins + static_cast<std::size_t>(std::min(ms - kFineEndMs, kCoarseEndMs) / kCoarseBinMs),
                  kBins - 1);
}

double LatencyHistogram::upperEdge(std::size_t bin) {
  if (bin < kFineBins) return (static_cast<double>(bin) + 1) * kFineBinMs;
  return kFineEndMs + (static_cast<double>(bin - kFineBins) + 1) * kCoarseBinMs;
}

void LatencyHistogram::add(double ms) {
  ++bins_[binOf(ms)];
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
    if ((seen += bins_[i]) >= rank) return std::min(upperEdge(i), max_);
  return max_;
}

}  // namespace quadtrack::net
