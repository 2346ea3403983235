// The ZeroMQ transport (net/transport.hpp) over ipc:// in one process: the
// robot's Port learns its server from its first message, answers it, and
// passes garbage on for the decoder to count; an endpoint that cannot be
// bound is a one-line ParamError.
#include <doctest/doctest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/net/transport.hpp"
#include "support/scratch.hpp"

namespace quadtrack::net {
namespace {

std::string ipcEndpoint(const std::string& name) {
  return "ipc://" + test::scratchPath(name + "-" + std::to_string(::getpid())).string();
}

// Receives within a bounded time (the messages cross an I/O thread).
template <typename Socket>
std::optional<Received> receiveWithin(Socket& s, int ms = 2000) {
  return s.receive(ms);
}

}  // namespace

TEST_CASE("a port answers the link that spoke last, and garbage reaches the decoder as malformed") {
  const std::string endpoint = ipcEndpoint("port");
  Port port("--bind", endpoint);
  Link link("--connect", endpoint);
  CHECK_FALSE(port.hasPeer());
  CHECK_FALSE(port.sendToLast(MessageKind::kStop, encode(StopMsg{})));
  // The link's hello (its connection completes in the background first).
  bool sent = false;
  for (int k = 0; k < 200 && !sent; ++k) {
    sent = link.sendRaw(kHelloKind, "");
    if (!sent) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  REQUIRE(sent);
  CHECK_FALSE(port.receive(500));  // a hello registers, it is no message
  CHECK(port.hasPeer());
  StopMsg stop{Header{1, 1, 0.0}, "goal"};
  REQUIRE(port.sendToLast(MessageKind::kStop, encode(stop)));
  const auto r = receiveWithin(link);
  REQUIRE(r);
  Decoder d;
  const auto m = d.decode(r->kind, r->bytes);
  REQUIRE(m);
  CHECK(std::get<StopMsg>(*m).reason == "goal");

  REQUIRE(link.sendRaw("command", std::string("\xff\xff\xff garbage", 12)));
  const auto g = receiveWithin(port);
  REQUIRE(g);
  Decoder robot;
  CHECK_FALSE(robot.decode(g->kind, g->bytes));
  CHECK(robot.drops().malformed == 1);
}

TEST_CASE("the frame connection's endpoint is the robot's with .frames or the next TCP port") {
  CHECK(frameEndpoint("--bind", "ipc://walk.ipc") == "ipc://walk.ipc.frames");
  CHECK(frameEndpoint("--connect", "tcp://127.0.0.1:5555") == "tcp://127.0.0.1:5556");
  CHECK(frameEndpoint("--connect", "tcp://robot.local:1") == "tcp://robot.local:2");
  CHECK_THROWS_WITH_AS(frameEndpoint("--bind", "tcp://127.0.0.1:65535"), doctest::Contains("key '--bind'"), ParamError);
  CHECK_THROWS_WITH_AS(frameEndpoint("--bind", "tcp://127.0.0.1:0"), doctest::Contains("from 1 to 65534"), ParamError);
  CHECK_THROWS_AS(frameEndpoint("--bind", "tcp://127.0.0.1:0000099999"), ParamError);
  CHECK_THROWS_AS(frameEndpoint("--connect", "nonsense"), ParamError);
}

TEST_CASE("an endpoint that cannot be bound or parsed is a ParamError naming the flag") {
  const std::string endpoint = ipcEndpoint("twice");
  Port first("--bind", endpoint);
  CHECK_THROWS_WITH_AS(Port("--bind", "tcp://127.0.0.1:notaport"), doctest::Contains("key '--bind'"), ParamError);
  CHECK_THROWS_AS(Port("--bind", "udp://127.0.0.1:5555"), ParamError);
  // Loopback only: an ipc path in a folder that does not exist.
  CHECK_THROWS_WITH_AS(Port("--bind", ipcEndpoint("no-such-folder") + "/robot.ipc"), doctest::Contains("can be bound"),
                       ParamError);
  CHECK_THROWS_AS(Link("--connect", "nonsense"), ParamError);
}

}  // namespace quadtrack::net
