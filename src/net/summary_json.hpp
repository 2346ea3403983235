#pragma once
// The JSON of what serve's and sim's summaries both hold (their schemas:
// docs/schemas/serve.schema.json, sim.schema.json): the dropped messages by
// why, and a latency's percentiles. Internal to src/net.

#include <nlohmann/json.hpp>
#include <optional>

#include "quadtrack/net/latency.hpp"
#include "quadtrack/net/wire.hpp"

namespace quadtrack::net {

inline nlohmann::json dropsJson(const DropCounts& b) {
  return {{"total", b.total()},
          {"malformed", b.malformed},
          {"oversized", b.oversized},
          {"wrong_version", b.wrong_version},
          {"duplicated", b.duplicated},
          {"out_of_order", b.out_of_order}};
}

inline nlohmann::json latencyJson(const LatencyStats& s) {
  return {{"p50", s.p50_ms}, {"p99", s.p99_ms}, {"max", s.max_ms}};
}

/// null: no sample (the caller's schema says when there is none).
inline nlohmann::json latencyJson(const std::optional<LatencyStats>& s) {
  return s ? latencyJson(*s) : nlohmann::json(nullptr);
}

}  // namespace quadtrack::net
