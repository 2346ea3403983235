#include "quadtrack/net/transport.hpp"

#include <cerrno>
#include <algorithm>
#include <map>
#include <vector>
#include <zmq.hpp>

#include "quadtrack/common/param_error.hpp"

namespace quadtrack::net {
namespace {

using Clock = std::chrono::steady_clock;

// One ZeroMQ context for the process (a context per socket would start I/O
// threads for each).
zmq::context_t& context() {
  static zmq::context_t ctx(1);
  return ctx;
}

void configure(zmq::socket_t& s, const SocketParams& p) {
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::sndhwm, p.send_high_water_mark);
  s.set(zmq::sockopt::rcvhwm, p.receive_high_water_mark);
  s.set(zmq::sockopt::maxmsgsize, p.max_bytes);
}

// Receives every frame of one message (at most `keep` kept: a sender of more
// frames gets the message reported malformed, with an empty kind).
bool receiveParts(zmq::socket_t& s, int timeout_ms, std::vector<std::string>& parts, std::size_t keep) {
  zmq::pollitem_t item{static_cast<void*>(s), 0, ZMQ_POLLIN, 0};
  try {
    if (zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms)) <= 0) return false;
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return false;  // a signal (SIGINT/SIGTERM ends the run): the caller looks at its flag
    throw;
  }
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

}  // namespace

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

struct Port::Impl {
  zmq::socket_t socket{context(), zmq::socket_type::router};
  SocketParams params;
  std::string endpoint;
  std::string last_peer;
  std::map<std::string, Clock::time_point> peers;  // heard at
};

Port::Port(const std::string& flag, const std::string& endpoint, const SocketParams& params)
    : impl_(std::make_unique<Impl>()) {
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

std::optional<Received> Port::receive(int timeout_ms) {
  std::vector<std::string> parts;
  const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 0));
  for (;;) {
    const int left = timeout_ms < 0 ? -1
                                    : static_cast<int>(std::max<long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(
                                                                             deadline - Clock::now()).count()));
    if (!receiveParts(impl_->socket, left, parts, 3)) return std::nullopt;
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
    if (parts.size() != 3) return Received{"", ""};
    return Received{std::move(parts[1]), std::move(parts[2])};
  }
}

bool Port::hasPeer() const { return !impl_->last_peer.empty(); }

bool Port::sendToLast(MessageKind kind, const std::string& bytes) {
  if (impl_->last_peer.empty()) return false;
  const std::string name = kindName(kind);
  return sendParts(impl_->socket, {&impl_->last_peer, &name, &bytes});
}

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
  zmq::socket_t socket{context(), zmq::socket_type::dealer};
};

Link::Link(const std::string& flag, const std::string& endpoint, const SocketParams& params)
    : impl_(std::make_unique<Impl>()) {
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

std::optional<Received> Link::receive(int timeout_ms) {
  std::vector<std::string> parts;
  if (!receiveParts(impl_->socket, timeout_ms, parts, 2)) return std::nullopt;
  if (parts.size() != 2) return Received{"", ""};
  return Received{std::move(parts[0]), std::move(parts[1])};
}

bool Link::send(MessageKind kind, const std::string& bytes) { return sendRaw(kindName(kind), bytes); }

bool Link::sendRaw(const std::string& kind, const std::string& bytes) {
  return sendParts(impl_->socket, {&kind, &bytes});
}

}  // namespace quadtrack::net
