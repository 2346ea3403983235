// The wire format's decoder (docs/formats.md "Wire format"): every message
// round-trips; malformed, oversized, wrong-version, duplicated and
// out-of-order messages are counted and dropped, never thrown.
#include <doctest/doctest.h>
#include <net_wire/wire.pb.h>

#include <cmath>
#include <random>

#include "quadtrack/net/wire.hpp"

namespace quadtrack::net {
namespace {

JointCommandMsg command(std::uint64_t sequence, std::size_t legs = 4) {
  JointCommandMsg c;
  c.header = Header{7, sequence, 0.01 * static_cast<double>(sequence)};
  for (std::size_t i = 0; i < 3 * legs; ++i) {
    c.q_rad.push_back(0.1 * static_cast<double>(i));
    c.qdot_rad_s.push_back(-0.2 * static_cast<double>(i));
  }
  c.stance.assign(legs, true);
  c.stance[1] = false;
  c.frame_sequence = 3;
  c.last_for_frame = true;
  return c;
}

CameraFrameMsg frame(std::uint64_t sequence, std::uint32_t w = 4, std::uint32_t h = 3) {
  CameraFrameMsg f;
  f.header = Header{7, sequence, 0.5};
  f.period_s = 1.0 / 30;
  f.width = w;
  f.height = h;
  f.pixels.assign(std::size_t{w} * h * 3, '\x7f');
  return f;
}

}  // namespace

TEST_CASE("every message decodes to what was encoded") {
  Decoder d;
  const JointCommandMsg c = command(1);
  const auto m = d.decode("command", encode(c));
  REQUIRE(m);
  const auto& back = std::get<JointCommandMsg>(*m);
  CHECK(back.header.session == 7);
  CHECK(back.header.sequence == 1);
  CHECK(back.header.stamp_s == c.header.stamp_s);
  CHECK(back.q_rad == c.q_rad);
  CHECK(back.qdot_rad_s == c.qdot_rad_s);
  CHECK(back.stance == c.stance);
  CHECK(back.frame_sequence == 3);
  CHECK(back.last_for_frame);

  const auto f = d.decode("frame", encode(frame(1)));
  REQUIRE(f);
  CHECK(std::get<CameraFrameMsg>(*f).pixels == frame(1).pixels);
  CHECK(std::get<CameraFrameMsg>(*f).period_s == doctest::Approx(1.0 / 30).epsilon(1e-15));

  RobotStateMsg s;
  s.header = Header{7, 1, 0.2};
  s.q_rad = {1, 2, 3};
  s.qdot_rad_s = {4, 5, 6};
  s.contact = {true};
  s.holding = true;
  const auto sm = d.decode("state", encode(s));
  REQUIRE(sm);
  CHECK(std::get<RobotStateMsg>(*sm).q_rad == s.q_rad);
  CHECK(std::get<RobotStateMsg>(*sm).holding);
  CHECK_FALSE(std::get<RobotStateMsg>(*sm).clock_s);  // a lockstep robot's: no clock
  s.header.sequence = 2;
  s.clock_s = 0.25;
  s.clock_rate = 4.0;
  const auto paced = d.decode("state", encode(s));
  REQUIRE(paced);
  CHECK(std::get<RobotStateMsg>(*paced).clock_s == 0.25);
  CHECK(std::get<RobotStateMsg>(*paced).clock_rate == 4.0);

  StatusMsg st;
  st.header = Header{7, 1, 0.3};
  st.state = WalkState::kStopped;
  st.stopped_by = "goal";
  st.x_m = 0.25;
  const auto stm = d.decode("status", encode(st));
  REQUIRE(stm);
  CHECK(std::get<StatusMsg>(*stm).state == WalkState::kStopped);
  CHECK(std::get<StatusMsg>(*stm).stopped_by == "goal");

  const auto rd = d.decode("redetect", encode(RedetectMsg{Header{7, 1, 0.6}}));
  REQUIRE(rd);
  CHECK(std::get<RedetectMsg>(*rd).header.stamp_s == 0.6);
  CHECK(std::get<StatusMsg>(*stm).x_m == 0.25);

  const auto stop = d.decode("stop", encode(StopMsg{Header{7, 1, 0.4}, "stop"}));
  REQUIRE(stop);
  CHECK(std::get<StopMsg>(*stop).reason == "stop");
  CHECK(d.drops().total() == 0);
}

TEST_CASE("duplicated and out-of-order messages are dropped and counted per stream") {
  Decoder d;
  CHECK(d.decode("command", encode(command(5))));
  CHECK_FALSE(d.decode("command", encode(command(5))));
  CHECK(d.drops().duplicated == 1);
  CHECK_FALSE(d.decode("command", encode(command(4))));
  CHECK(d.drops().out_of_order == 1);
  CHECK(d.decode("command", encode(command(9))));  // gaps are fine: messages may be lost
  // Another kind's stream has its own numbers.
  CHECK(d.decode("frame", encode(frame(1))));
  // A restarted peer (a new session) starts afresh.
  JointCommandMsg restarted = command(1);
  restarted.header.session = 8;
  CHECK(d.decode("command", encode(restarted)));
  CHECK(d.restarts() == 1);
  CHECK(d.drops().total() == 2);
}

TEST_CASE("messages of another version are dropped as wrong_version") {
  Decoder d;
  for (std::uint32_t version : {0u, 2u, 1000u}) {
    wire::JointCommand p;
    p.ParseFromString(encode(command(1)));
    p.set_version(version);
    CHECK_FALSE(d.decode("command", p.SerializeAsString()));
    wire::CameraFrame f;
    f.ParseFromString(encode(frame(1)));
    f.set_version(version);
    CHECK_FALSE(d.decode("frame", f.SerializeAsString()));
  }
  CHECK(d.drops().wrong_version == 6);
  CHECK(d.drops().total() == 6);
}

TEST_CASE("oversized messages are dropped before they are parsed") {
  DecoderLimits limits;
  limits.max_frame_bytes = 1000;
  limits.max_message_bytes = 100;
  Decoder d(limits);
  CHECK_FALSE(d.decode("frame", encode(frame(1, 20, 20))));  // 1200 pixel bytes
  CHECK_FALSE(d.decode("command", encode(command(1, 8))));   // 24 joints x 2 doubles
  CHECK(d.drops().oversized == 2);
  CHECK(d.decode("frame", encode(frame(2, 10, 10))));
}

TEST_CASE("malformed messages are dropped: garbage, unknown kinds, inconsistent sizes, non-finite values") {
  DecoderLimits limits;
  limits.legs = 4;
  Decoder d(limits);
  std::mt19937 rng(20261220);
  int dropped = 0;
  for (int k = 0; k < 200; ++k) {
    std::string junk(static_cast<std::size_t>(rng() % 200), '\0');
    for (char& c : junk) c = static_cast<char>(rng());
    for (const char* kind : {"command", "state", "frame", "status", "stop", "redetect"}) dropped += d.decode(kind, junk) ? 0 : 1;
  }
  // Random bytes may parse as some proto3 message, but never with version 1
  // and consistent fields by chance often; every one that was not dropped is
  // a valid message (checked by the decoder) and none threw.
  CHECK(dropped > 1080);
  const std::uint64_t before = d.drops().malformed;
  CHECK_FALSE(d.decode("nonsense", encode(command(1))));
  CHECK_FALSE(d.decode("", ""));
  CHECK_FALSE(d.decode("command", encode(command(1, 3))));  // 3 legs where the robot has 4
  JointCommandMsg c = command(2);
  c.q_rad.pop_back();
  CHECK_FALSE(d.decode("command", encode(c)));
  c = command(3);
  c.qdot_rad_s[2] = std::nan("");
  CHECK_FALSE(d.decode("command", encode(c)));
  CameraFrameMsg f = frame(1);
  f.pixels.pop_back();
  CHECK_FALSE(d.decode("frame", encode(f)));
  f = frame(2);
  f.period_s = 0;
  CHECK_FALSE(d.decode("frame", encode(f)));
  RobotStateMsg s;
  s.header = Header{7, 1, 0.2};
  s.clock_s = 0.2;
  s.clock_rate = 0.0;  // a clock that does not run
  CHECK_FALSE(d.decode("state", encode(s)));
  CHECK(d.drops().malformed == before + 8);
}

TEST_CASE("message kinds have one name each") {
  for (MessageKind k : {MessageKind::kJointCommand, MessageKind::kRobotState, MessageKind::kCameraFrame,
                        MessageKind::kStatus, MessageKind::kStop, MessageKind::kRedetect})
    CHECK(kindFromName(kindName(k)) == k);
  CHECK_FALSE(kindFromName("hello"));
  CHECK(newSession() != 0);
}

}  // namespace quadtrack::net
