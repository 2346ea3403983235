#pragma once
// The transport of the wire format: ZeroMQ (docs/commands/serve.md "Sockets").
// The robot binds a ROUTER (Port) where the server connects a DEALER (Link),
// twice: at its endpoint for the control connection (commands, state, stop)
// and at frameEndpoint() for its camera's frames (docs/formats.md
// "Connections"), each connection with an I/O thread of its own;
// the server's --status endpoint is a Port too, to which status clients
// connect DEALERs. A Port answers whoever spoke last (the robot's server) or
// every peer that said anything in the last `peer_timeout_s` (status
// clients), so that a restarted peer is picked up at its first message.
// Queues are bounded (high-water marks of a few messages: a camera frame the
// other side has no room for is dropped by ZeroMQ, never queued without
// end); a message larger than max_bytes closes its sender's connection.
//
// ZeroMQ stays inside src/net/: this header is plain C++.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "quadtrack/net/wire.hpp"

namespace quadtrack::net {

/// Throws ParamError(flag) unless the endpoint is tcp://HOST:PORT or
/// ipc://PATH (the forms the docs and tests use).
void validateEndpoint(const std::string& flag, const std::string& endpoint);

/// The frame connection's endpoint beside a robot's `endpoint` (docs/formats.md
/// "Connections"): ipc://PATH.frames for ipc://PATH, tcp://HOST:(PORT + 1) for
/// tcp://HOST:PORT. Throws ParamError(flag) as validateEndpoint does, and for
/// a TCP port of 0 (a port the system picks has no next one) or 65535.
std::string frameEndpoint(const std::string& flag, const std::string& endpoint);

/// Which of the robot link's connections a socket is. Each has its own
/// ZeroMQ context, so its own I/O thread: a 3.7 MB camera frame is taken off
/// (or put on) its socket in system calls of milliseconds that a kernel
/// without full preemption does not interrupt, and no command may wait behind
/// one (docs/commands/serve.md "Timing"). Status clients use the control one.
enum class Connection { kControl, kFrames };

/// One message off a socket: its kind's name and its bytes (not yet decoded).
/// A message that is not two frames arrives with an empty kind (malformed).
struct Received {
  std::string kind;
  std::string bytes;
  /// When it was taken off the socket (before it was copied out).
  std::chrono::steady_clock::time_point arrived{};
};

struct SocketParams {
  // Messages queued each way. Few frames (a robot's camera outpaces a slow
  // server: only the newest matters), many commands (a frame's worth is
  // control_rate / frame_rate of them, all small).
  int send_high_water_mark = 4;
  int receive_high_water_mark = 4;
  std::int64_t max_bytes = (64 << 20) + 4096;  // a larger message closes its connection
  double peer_timeout_s = 5.0;               // Port: a peer silent this long is forgotten
  Connection connection = Connection::kControl;
};

/// The name a status client sends to register without sending anything else;
/// the server says it to the robot while the robot is silent, and the robot
/// to the server while it has nothing else to say (docs/formats.md): a
/// message of no content that says the sender is there.
constexpr const char* kHelloKind = "hello";

class Port {
 public:
  /// The robot's: frames out (few), commands in (many).
  static SocketParams robotSide();
  /// The robot's frame connection: frames out, only hellos in.
  static SocketParams robotFrames();
  /// Binds. Throws ParamError(flag, ...) naming the endpoint when it cannot.
  Port(const std::string& flag, const std::string& endpoint, const SocketParams& params = robotSide());
  ~Port();
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  /// The next message within timeout_ms (0: only what has arrived; -1: wait).
  std::optional<Received> receive(int timeout_ms);
  /// The same, returning nullopt early when the file descriptor wake_fd
  /// becomes readable (another thread's Wakeup; the caller clears it).
  std::optional<Received> receive(int timeout_ms, int wake_fd);
  /// To the peer that spoke last; false when there is none (or its queue is full).
  bool sendToLast(MessageKind kind, const std::string& bytes);
  /// The same, handing the bytes to ZeroMQ without a copy (a camera frame).
  bool sendToLast(MessageKind kind, std::string&& bytes);
  /// To every peer heard within peer_timeout_s; how many it went to.
  int sendToAll(MessageKind kind, const std::string& bytes);
  /// A hello to the peer that spoke last; false when there is none.
  bool helloToLast();
  /// When a message last went to the last peer (a hello too); nullopt before the first.
  std::optional<std::chrono::steady_clock::time_point> lastSent() const;
  bool hasPeer() const;
  const std::string& endpoint() const;
  Connection connection() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class Link {
 public:
  /// The server's: commands out (many), frames in (few).
  static SocketParams serverSide();
  /// The server's frame connection: frames in, only hellos out.
  static SocketParams serverFrames();
  /// Connects (ZeroMQ connects in the background: a peer that is not there
  /// yet, or restarts, is reached when it binds). Throws ParamError(flag, ...)
  /// for an endpoint ZeroMQ refuses.
  Link(const std::string& flag, const std::string& endpoint, const SocketParams& params = serverSide());
  ~Link();
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;

  std::optional<Received> receive(int timeout_ms);
  /// As Port's: nullopt early when wake_fd becomes readable.
  std::optional<Received> receive(int timeout_ms, int wake_fd);
  /// false when the queue towards the peer is full (nothing connected).
  bool send(MessageKind kind, const std::string& bytes);
  /// A raw two-frame message (the fault tests send garbage through it).
  bool sendRaw(const std::string& kind, const std::string& bytes);
  /// When a message last came off the socket; nullopt before the first.
  std::optional<std::chrono::steady_clock::time_point> lastReceived() const;
  Connection connection() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadtrack::net
