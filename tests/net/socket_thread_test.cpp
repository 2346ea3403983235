// A socket on a thread of its own (src/net/socket_thread.hpp), both ends of
// the robot link: what arrives reaches the owner in order; of the frames only
// the newest wait, and past the message bound the oldest go; the owner's
// tasks run on the thread in order; an end's timed work (BeforeWait) runs
// there before each wait, again at once when it asks; notify() ends the
// owner's wait early. Over ipc:// in one process; no test times anything:
// the bounds are orderings and counts.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "quadtrack/net/transport.hpp"
#include "src/net/socket_thread.hpp"
#include "support/scratch.hpp"

namespace quadtrack::net {
namespace {

std::string socketThreadEndpoint(const std::string& name) {
  return "ipc://" + test::scratchPath("socket-thread-" + name + "-" + std::to_string(::getpid())).string();
}

// The link's hello, once its connection (made in the background) takes it.
void helloFromLink(Link& link) {
  bool sent = false;
  for (int k = 0; k < 200 && !sent; ++k) {
    sent = link.sendRaw(kHelloKind, "");
    if (!sent) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  REQUIRE(sent);
}

// Waits (bounded: 10 s) until `done` holds.
template <class Done>
bool within10s(Done done) {
  for (int k = 0; k < 1000 && !done(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return done();
}

const std::string kFrameKind = kindName(MessageKind::kCameraFrame);
const std::string kStopKind = kindName(MessageKind::kStop);

}  // namespace

TEST_CASE("a socket thread hands what arrives to its owner in order, and sends what it is handed in order") {
  const std::string endpoint = socketThreadEndpoint("order");
  std::atomic<bool> has_peer{false};
  SocketThread<Port> port(kRobotLinkPriority, InboxLimits{}, {}, [&has_peer](Port& p) { has_peer = p.hasPeer(); },
                          "--bind", endpoint);
  Link link("--connect", endpoint);
  helloFromLink(link);
  REQUIRE(within10s([&] { return has_peer.load(); }));  // a hello registers; it reaches no owner
  CHECK_FALSE(port.receive(0));

  for (const char* bytes : {"a", "b", "c"}) REQUIRE(link.sendRaw(kStopKind, bytes));
  for (const char* bytes : {"a", "b", "c"}) {
    const std::optional<Received> r = port.receive(10000);
    REQUIRE(r);
    CHECK(r->kind == kStopKind);
    CHECK(r->bytes == bytes);
    CHECK(r->arrived.time_since_epoch().count() > 0);  // stamped by the thread as it took it
  }

  for (const char* bytes : {"1", "2", "3"})
    port.post([bytes](Port& p) { p.sendToLast(MessageKind::kStop, std::string(bytes)); });
  for (const char* bytes : {"1", "2", "3"}) {
    const std::optional<Received> r = link.receive(10000);
    REQUIRE(r);
    CHECK(r->bytes == bytes);
  }
  // call() runs on the thread, after what was posted before, and gives its result back.
  const std::thread::id owner = std::this_thread::get_id();
  CHECK(port.call([owner](Port&) { return std::this_thread::get_id() != owner; }));
  // What the call throws comes back to the caller; the thread runs on.
  CHECK_THROWS_WITH(port.call([](Port&) -> bool { throw std::runtime_error("thrown on the thread"); }),
                    "thrown on the thread");
  CHECK(port.call([](Port&) { return true; }));
}

TEST_CASE("of the frames only the newest wait, and past the message bound the oldest message goes") {
  const std::string endpoint = socketThreadEndpoint("bounds");
  // Three messages at most, one of them a frame.
  SocketThread<Port> port(kRobotLinkPriority, InboxLimits{3, 1}, {}, {}, "--bind", endpoint);
  Link link("--connect", endpoint);
  helloFromLink(link);
  for (const char* bytes : {"m1", "m2", "m3"}) REQUIRE(link.sendRaw(kStopKind, bytes));
  for (const char* bytes : {"f1", "f2"}) REQUIRE(link.sendRaw(kFrameKind, bytes));
  // f1 pushes m1 out (three at most); f2 replaces f1 (one frame at most).
  REQUIRE(within10s([&] { return port.framesReplaced() == 1; }));
  std::vector<std::string> got;
  while (const std::optional<Received> r = port.receive(0)) got.push_back(r->bytes);
  CHECK(got == std::vector<std::string>{"m2", "m3", "f2"});
}

TEST_CASE("two socket threads that share an inbox hand what arrives on either to the one owner") {
  const std::string control = socketThreadEndpoint("shared");
  const std::string frames = socketThreadEndpoint("shared-frames");
  SocketThread<Port> first(std::nullopt, InboxLimits{10, 1}, {}, {}, "--bind", control);
  SocketThread<Port> second(std::nullopt, first.inbox(), {}, {}, "--bind", frames, Port::robotFrames());
  Link to_first("--connect", control);
  Link to_second("--connect", frames, Link::serverFrames());
  helloFromLink(to_first);
  helloFromLink(to_second);
  REQUIRE(to_second.sendRaw(kFrameKind, "f1"));
  REQUIRE(to_first.sendRaw(kStopKind, "m1"));
  std::vector<std::string> got;
  for (int k = 0; k < 2; ++k)
    if (const std::optional<Received> r = first.receive(10000)) got.push_back(r->bytes);
  std::sort(got.begin(), got.end());  // two connections: no order between them
  CHECK(got == std::vector<std::string>{"f1", "m1"});
  // The frame bound is the shared inbox's: a frame over either replaces the one waiting.
  REQUIRE(to_second.sendRaw(kFrameKind, "f2"));
  const std::optional<Received> f2 = first.receive(10000);
  REQUIRE(f2);
  CHECK(f2->bytes == "f2");
  REQUIRE(to_first.sendRaw(kFrameKind, "f3"));
  REQUIRE(to_second.sendRaw(kFrameKind, "f4"));
  REQUIRE(within10s([&] { return first.framesReplaced() == 1; }));
  const std::optional<Received> last = second.receive(0);
  REQUIRE(last);
  CHECK((last->bytes == "f3" || last->bytes == "f4"));
  CHECK_FALSE(first.receive(0));
}

TEST_CASE("an end's timed work runs on the thread before each wait, at once again when it asks, and notify ends a wait") {
  const std::string endpoint = socketThreadEndpoint("timed");
  Port robot("--bind", endpoint);
  std::atomic<int> sends_left{0};
  // Sends one message each time it is asked in, and asks in again at once while any are left.
  auto sendOneDue = [&sends_left](Link& link) -> std::optional<int> {
    if (sends_left.load() == 0) return SocketThread<Link>::kIdleWaitMs;
    if (link.send(MessageKind::kStop, std::to_string(sends_left.load()))) --sends_left;
    return std::nullopt;
  };
  SocketThread<Link> server(kServerLinkPriority, InboxLimits{}, sendOneDue, {}, "--connect", endpoint);
  REQUIRE(within10s([&] { return server.call([](Link& l) { return l.sendRaw(kHelloKind, ""); }); }));
  sends_left = 3;
  server.post([](Link&) {});  // wakes the thread: its BeforeWait sees the sends
  std::vector<std::string> got;
  for (int k = 0; k < 3; ++k)
    if (const std::optional<Received> r = robot.receive(10000)) got.push_back(r->bytes);
  CHECK(got == std::vector<std::string>{"3", "2", "1"});

  std::thread notifier([&server] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    server.notify();
  });
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(server.receive(30000));  // notified, long before the timeout
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30));
  notifier.join();
  server.stop();
  server.stop();  // once stopped, stopping again is nothing
}

}  // namespace quadtrack::net
