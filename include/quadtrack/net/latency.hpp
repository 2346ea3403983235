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

/// A fixed histogram of 10 us bins up to 1 s (longer times fall in the last
/// bin; the maximum is kept exactly). A percentile is its bin's upper edge.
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
  static constexpr double kBinMs = 0.01;
  static constexpr std::size_t kBins = 100000;
};

}  // namespace quadtrack::net
