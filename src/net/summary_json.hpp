#pragma once
// What serve's and sim's summaries both hold, described once
// (quadtrack/common/output_fields.hpp) for their JSON and their schemas
// (docs/schemas/serve.schema.json, sim.schema.json): the dropped messages by
// why, and a latency's percentiles. Internal to src/net.

#include <optional>

#include "quadtrack/common/output_fields.hpp"
#include "quadtrack/net/latency.hpp"
#include "quadtrack/net/realtime_grant.hpp"
#include "quadtrack/net/wire.hpp"

namespace quadtrack::net {

/// The messages counted and dropped (docs/formats.md#wire-format), by why.
template <typename Archive>
void describeDrops(Archive& a, const DropCounts& b) {
  using outputs::field;
  a(field("total", b.total()).doc("the sum of the others"));
  a(field("malformed", b.malformed).doc("does not parse, unknown kind, inconsistent sizes, non-finite values"));
  a(field("oversized", b.oversized).doc("more bytes than its kind allows (not parsed)"));
  a(field("wrong_version", b.wrong_version).doc("another wire version than this build's"));
  a(field("duplicated", b.duplicated).doc("the last sequence number of its stream again"));
  a(field("out_of_order", b.out_of_order).doc("an older sequence number than the last of its stream"));
}

/// A latency's percentiles (LatencyHistogram: a percentile is its bin's upper
/// edge, never above the maximum; the unit is the enclosing key's, ms).
template <typename Archive>
void describeLatency(Archive& a, const LatencyStats& s) {
  using outputs::field;
  a(field("p50", s.p50_ms).nonNegative().doc("50th percentile (its histogram bin's upper edge)"));
  a(field("p99", s.p99_ms).nonNegative().doc("99th percentile (its histogram bin's upper edge)"));
  a(field("max", s.max_ms).nonNegative().doc("the largest sample, exactly"));
}

/// `key`: a latency's percentiles (describeLatency), null without a sample
/// (the caller's doc says when there is none).
template <typename Archive>
void describeLatencyOrNull(Archive& a, const char* key, const std::optional<LatencyStats>& s, const char* doc) {
  a(outputs::maybe(key, s, [](auto& l, const LatencyStats& v) { describeLatency(l, v); }).unit("ms").doc(doc));
}

/// `realtime`: what --realtime was granted, null without it; `sched_fifo_doc`
/// says which of the link's threads sched_fifo reports.
template <typename Archive>
void describeRealtime(Archive& a, const std::optional<RealtimeGrant>& g, const char* sched_fifo_doc) {
  a(outputs::maybe("realtime", g,
                   [sched_fifo_doc](auto& r, const RealtimeGrant& v) {
                     using outputs::field;
                     r(field("sched_fifo", v.sched_fifo).doc(sched_fifo_doc));
                     r(field("sched_fifo_refused", v.sched_fifo_refused)
                           .doc("why not, in the system's words; null when it does"));
                     r(field("memory_locked", v.memory_locked)
                           .doc("the process's memory is locked (mlockall, current and future pages)"));
                     r(field("memory_lock_refused", v.memory_lock_refused)
                           .doc("why not, in the system's words; null when it is"));
                   })
        .doc("what --realtime was granted (docs/commands/serve.md#real-time); null without --realtime"));
}

}  // namespace quadtrack::net
