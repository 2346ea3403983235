#pragma once
// Timing percentiles of a run of any length in constant memory: the server's
// frame-to-commands latency (`serve --json` latency_ms), the robot side's
// frame-to-command delay and command period jitter (`sim --json`).

#include <cstdint>
#include <vector>

namespace quadtrack::net {

struct LatencyStats {
  double p50_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
  std::uint64_t count = 0;
};

/// A fixed histogram: 10 us bins up to 1 s, 10 ms bins from 1 s to 100 s (a
/// frame of the lit arena takes seconds to draw on a loaded machine); longer
/// times fall in the last bin, and the maximum is kept exactly. A percentile
/// is its bin's upper edge, never above the maximum.
class LatencyHistogram {
 public:
  void add(double ms);
  LatencyStats stats() const;
  std::uint64_t count() const { return count_; }

 private:
  double quantile(double q) const;
  std::vector<std::uint64_t> bins_ = std::vector<std::uint64_t>(kBins, 0);
  std::uint64_t count_ = 0;
  double max_ = 0.0;
  static constexpr double kFineBinMs = 0.01, kFineEndMs = 1000.0;
  static constexpr double kCoarseBinMs = 10.0, kCoarseEndMs = 100000.0;
  static constexpr std::size_t kFineBins = 100000, kBins = kFineBins + 9900;
  static std::size_t binOf(double ms);
  static double upperEdge(std::size_t bin);
};

}  // namespace quadtrack::net
