#include "quadtrack/net/transport.hpp"

#include <cerrno>
#include <algorithm>
#include <map>
#include <vector>
#include <zmq.hpp>

#include "quadtrack/common/param_error.hpp"
#include "src/net/realtime.hpp"

namespace quadtrack::net {
namespace {

using Clock = std::chrono::steady_clock;

// One ZeroMQ context for each connection of the process (a context per
// socket would start I/O threads for each; one for both would have a command
// wait behind a frame's reading, net/transport.hpp's Connection). The I/O
// threads move every command and frame between the sockets and the wire, so
// they run under SCHED_FIFO when the process may (src/net/realtime.hpp)
// unless the process said otherwise before its first socket (serve and sim
// without --realtime); only then is it asked, as ZeroMQ aborts when the
// policy it is given cannot be set. Under SCHED_FIFO the frames' I/O thread
// is also held to one CPU (frameIoCpu): the kernel then wakes a real-time
// thread that would have waited for that CPU's long system call on another
// CPU, and on one machine both ends' frame threads share that CPU, so that
// neither's system calls outlast the socket's buffer. The control
// connection's is held to another (commandCpu), with the link's threads that
// hand it the commands or take them from it: a command's wake-ups stay on
// one CPU.
zmq::context_t makeContext(Connection connection) {
  zmq::context_t c(1);
  if (ioThreadRealtime() && realtimeAllowed()) {
    c.set(zmq::ctxopt::thread_sched_policy, SCHED_FIFO);
    c.set(zmq::ctxopt::thread_priority, kIoPriority);
    const std::optional<int> cpu = connection == Connection::kFrames ? frameIoCpu() : commandCpu();
    if (cpu) c.set(zmq::ctxopt::thread_affinity_cpu_add, *cpu);
  }
  return c;
}

zmq::context_t& context(Connection connection) {
  if (connection == Connection::kFrames) {
    static zmq::context_t frames = makeContext(Connection::kFrames);
    return frames;
  }
  static zmq::context_t control = makeContext(Connection::kControl);
  return control;
}

void configure(zmq::socket_t& s, const SocketParams& p) {
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::sndhwm, p.send_high_water_mark);
  s.set(zmq::sockopt::rcvhwm, p.receive_high_water_mark);
  s.set(zmq::sockopt::maxmsgsize, p.max_bytes);
}

// Receives every frame of one message (at most `keep` kept: a sender of more
// frames gets the message reported malformed, with an empty kind).
// With wake_fd >= 0, false as soon as that descriptor is readable.
bool receiveParts(zmq::socket_t& s, int timeout_ms, std::vector<std::string>& parts, std::size_t keep,
                  Clock::time_point& arrived, int wake_fd = -1) {
  zmq::pollitem_t items[2] = {{static_cast<void*>(s), 0, ZMQ_POLLIN, 0}, {nullptr, wake_fd, ZMQ_POLLIN, 0}};
  try {
    if (zmq::poll(items, wake_fd >= 0 ? 2 : 1, std::chrono::milliseconds(timeout_ms)) <= 0) return false;
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return false;  // a signal (SIGINT/SIGTERM ends the run): the caller looks at its flag
    throw;
  }
  if (!(items[0].revents & ZMQ_POLLIN)) return false;  // woken
  arrived = Clock::now();
  parts.clear();
  bool more = true;
  while (more) {
    zmq::message_t m;
    if (!s.recv(m, zmq::recv_flags::dontwait)) return !parts.empty();
    more = m.more();
    if (parts.size() <= keep) parts.emplace_back(static_cast<const char*>(m.data()), m.size());
  }
  return true;
}

bool sendParts(zmq::socket_t& s, const std::vector<const std::string*>& parts) {
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto flags = zmq::send_flags::dontwait | (i + 1 < parts.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    try {
      if (!s.send(zmq::buffer(*parts[i]), flags)) return false;
    } catch (const zmq::error_t&) {
      return false;  // EHOSTUNREACH: the peer has gone
    }
  }
  return true;
}

// As sendParts, the last part's bytes handed to ZeroMQ as they are (freed
// by its I/O thread once sent): a 3.7 MB frame is not copied again.
bool sendPartsOwningLast(zmq::socket_t& s, const std::vector<const std::string*>& head, std::string&& last) {
  auto* owned = new std::string(std::move(last));
  zmq::message_t m(owned->data(), owned->size(), [](void*, void* hint) { delete static_cast<std::string*>(hint); },
                   owned);
  for (const std::string* part : head) {
    try {
      if (!s.send(zmq::buffer(*part), zmq::send_flags::dontwait | zmq::send_flags::sndmore)) return false;
    } catch (const zmq::error_t&) {
      return false;
    }
  }
  try {
    return static_cast<bool>(s.send(m, zmq::send_flags::dontwait));
  } catch (const zmq::error_t&) {
    return false;
  }
}

}  // namespace

std::string frameEndpoint(const std::string& flag, const std::string& endpoint) {
  validateEndpoint(flag, endpoint);
  if (endpoint.rfind("ipc://", 0) == 0) return endpoint + ".frames";
  const std::size_t colon = endpoint.rfind(':');
  const std::string digits = endpoint.substr(colon + 1);
  // At most 5 digits before the conversion: a longer number is no port.
  const long port = digits.size() <= 5 ? std::stol(digits) : 0;
  if (port < 1 || port > 65534)
    throw ParamError(flag, "a TCP port from 1 to 65534 (the robot's frames come at the next port)",
                     "'" + endpoint + "'");
  return endpoint.substr(0, colon + 1) + std::to_string(port + 1);
}

void validateEndpoint(const std::string& flag, const std::string& e) {
  const std::string expected = "an endpoint tcp://HOST:PORT or ipc://PATH";
  if (e.rfind("ipc://", 0) == 0) {
    if (e.size() > 6) return;
  } else if (e.rfind("tcp://", 0) == 0) {
    const std::size_t colon = e.rfind(':');
    if (colon > 6 && colon + 1 < e.size() &&
        std::all_of(e.begin() + static_cast<long>(colon) + 1, e.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return;
  }
  throw ParamError(flag, expected, "'" + e + "'");
}

// 1000 commands: 10 s of commands at 100 Hz, 100 frames' worth at 10 per frame.
constexpr int kCommandQueue = 1000;

SocketParams Port::robotSide() {
  SocketParams p;
  p.receive_high_water_mark = kCommandQueue;
  return p;
}

SocketParams Link::serverSide() {
  SocketParams p;
  p.send_high_water_mark = kCommandQueue;
  return p;
}

SocketParams Port::robotFrames() {
  SocketParams p;
  p.connection = Connection::kFrames;
  return p;
}

SocketParams Link::serverFrames() {
  SocketParams p;
  p.connection = Connection::kFrames;
  return p;
}

struct Port::Impl {
  explicit Impl(Connection c) : socket(context(c), zmq::socket_type::router) {}
  zmq::socket_t socket;
  SocketParams params;
  std::string endpoint;
  std::string last_peer;
  std::map<std::string, Clock::time_point> peers;  // heard at
  std::optional<Clock::time_point> last_sent;      // to last_peer
};

Port::Port(const std::string& flag, const std::string& endpoint, const SocketParams& params)
    : impl_(std::make_unique<Impl>(params.connection)) {
  validateEndpoint(flag, endpoint);
  impl_->params = params;
  impl_->endpoint = endpoint;
  configure(impl_->socket, params);
  // A message to a peer that has gone is dropped, not an error.
  impl_->socket.set(zmq::sockopt::router_mandatory, false);
  try {
    impl_->socket.bind(endpoint);
  } catch (const zmq::error_t& e) {
    throw ParamError(flag, "an endpoint that can be bound", "'" + endpoint + "' (" + e.what() + ")");
  }
}

Port::~Port() = default;

const std::string& Port::endpoint() const { return impl_->endpoint; }

std::optional<Received> Port::receive(int timeout_ms) { return receive(timeout_ms, -1); }

std::optional<Received> Port::receive(int timeout_ms, int wake_fd) {
  std::vector<std::string> parts;
  Clock::time_point arrived;
  const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 0));
  for (;;) {
    const int left = timeout_ms < 0 ? -1
                                    : static_cast<int>(std::max<long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(
                                                                             deadline - Clock::now()).count()));
    if (!receiveParts(impl_->socket, left, parts, 3, arrived, wake_fd)) return std::nullopt;
    if (parts.empty()) continue;
    impl_->last_peer = parts[0];
    impl_->peers[parts[0]] = Clock::now();
    if (impl_->peers.size() > 64) {  // bounded: forget the longest silent
      auto oldest = std::min_element(impl_->peers.begin(), impl_->peers.end(),
                                     [](const auto& a, const auto& b) { return a.second < b.second; });
      impl_->peers.erase(oldest);
    }
    if (parts.size() == 3 && parts[1] == kHelloKind) {
      if (timeout_ms == 0) return std::nullopt;
      continue;
    }
    if (parts.size() != 3) return Received{"", "", arrived};
    return Received{std::move(parts[1]), std::move(parts[2]), arrived};
  }
}

bool Port::hasPeer() const { return !impl_->last_peer.empty(); }

Connection Port::connection() const { return impl_->params.connection; }

bool Port::sendToLast(MessageKind kind, const std::string& bytes) {
  if (impl_->last_peer.empty()) return false;
  const std::string name = kindName(kind);
  impl_->last_sent = Clock::now();
  return sendParts(impl_->socket, {&impl_->last_peer, &name, &bytes});
}

bool Port::sendToLast(MessageKind kind, std::string&& bytes) {
  if (impl_->last_peer.empty()) return false;
  const std::string name = kindName(kind);
  impl_->last_sent = Clock::now();
  return sendPartsOwningLast(impl_->socket, {&impl_->last_peer, &name}, std::move(bytes));
}

bool Port::helloToLast() {
  if (impl_->last_peer.empty()) return false;
  const std::string name = kHelloKind, empty;
  impl_->last_sent = Clock::now();
  return sendParts(impl_->socket, {&impl_->last_peer, &name, &empty});
}

std::optional<Clock::time_point> Port::lastSent() const { return impl_->last_sent; }

int Port::sendToAll(MessageKind kind, const std::string& bytes) {
  const std::string name = kindName(kind);
  const Clock::time_point now = Clock::now();
  int sent = 0;
  for (auto it = impl_->peers.begin(); it != impl_->peers.end();) {
    if (std::chrono::duration<double>(now - it->second).count() > impl_->params.peer_timeout_s) {
      it = impl_->peers.erase(it);
      continue;
    }
    sent += sendParts(impl_->socket, {&it->first, &name, &bytes}) ? 1 : 0;
    ++it;
  }
  return sent;
}

struct Link::Impl {
  explicit Impl(Connection c) : socket(context(c), zmq::socket_type::dealer), connection(c) {}
  zmq::socket_t socket;
  Connection connection;
  std::optional<Clock::time_point> last_received;
};

Link::Link(const std::string& flag, const std::string& endpoint, const SocketParams& params)
    : impl_(std::make_unique<Impl>(params.connection)) {
  validateEndpoint(flag, endpoint);
  configure(impl_->socket, params);
  // Only to a completed connection: nothing queues for a robot that is not there.
  impl_->socket.set(zmq::sockopt::immediate, true);
  try {
    impl_->socket.connect(endpoint);
  } catch (const zmq::error_t& e) {
    throw ParamError(flag, "an endpoint that can be connected to", "'" + endpoint + "' (" + e.what() + ")");
  }
}

Link::~Link() = default;

std::optional<Received> Link::receive(int timeout_ms) { return receive(timeout_ms, -1); }

std::optional<Received> Link::receive(int timeout_ms, int wake_fd) {
  std::vector<std::string> parts;
  Clock::time_point arrived;
  if (!receiveParts(impl_->socket, timeout_ms, parts, 2, arrived, wake_fd)) return std::nullopt;
  impl_->last_received = arrived;
  if (parts.size() != 2) return Received{"", "", arrived};
  return Received{std::move(parts[0]), std::move(parts[1]), arrived};
}

bool Link::send(MessageKind kind, const std::string& bytes) { return sendRaw(kindName(kind), bytes); }

bool Link::sendRaw(const std::string& kind, const std::string& bytes) {
  return sendParts(impl_->socket, {&kind, &bytes});
}

std::optional<Clock::time_point> Link::lastReceived() const { return impl_->last_received; }

Connection Link::connection() const { return impl_->connection; }

}  // namespace quadtrack::net
