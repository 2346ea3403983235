#pragma once
// What `serve --realtime` or `sim --realtime` was granted (their --json's
// `realtime`; docs/commands/serve.md "Real time").

#include <optional>
#include <string>
#include <utility>

namespace quadtrack::net {

struct RealtimeGrant {
  /// The link's thread (serve: the one that sends the commands; sim: the one
  /// that takes them in) runs under SCHED_FIFO.
  bool sched_fifo = false;
  /// Why not, in the system's words; nullopt when it does.
  std::optional<std::string> sched_fifo_refused;
  /// The process's memory is locked (mlockall, current and future pages).
  bool memory_locked = false;
  /// Why not, in the system's words; nullopt when it is.
  std::optional<std::string> memory_lock_refused;

  /// From the refusals (nullopt: granted).
  static RealtimeGrant of(std::optional<std::string> sched_fifo_refused,
                          std::optional<std::string> memory_lock_refused) {
    RealtimeGrant g;
    g.sched_fifo = !sched_fifo_refused;
    g.sched_fifo_refused = std::move(sched_fifo_refused);
    g.memory_locked = !memory_lock_refused;
    g.memory_lock_refused = std::move(memory_lock_refused);
    return g;
  }
  /// The text report's words: "SCHED_FIFO granted; memory locked", or each
  /// refusal's reason.
  std::string text() const {
    return (sched_fifo ? std::string("SCHED_FIFO granted") : "refused " + sched_fifo_refused.value_or("")) + "; " +
           (memory_locked ? std::string("memory locked") : "refused " + memory_lock_refused.value_or(""));
  }
};

}  // namespace quadtrack::net
