#include "quadtrack/net/wire.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <net_wire/wire.pb.h>

namespace quadtrack::net {
namespace {

constexpr const char* kKindNames[kMessageKinds] = {"command", "state", "frame", "status", "stop", "redetect"};

template <typename Proto>
void putHeader(Proto& p, const Header& h) {
  p.set_version(kWireVersion);
  p.set_session(h.session);
  p.set_sequence(h.sequence);
  p.set_stamp_s(h.stamp_s);
}

template <typename Proto>
Header getHeader(const Proto& p) {
  return Header{p.session(), p.sequence(), p.stamp_s()};
}

template <typename Repeated>
bool allFinite(const Repeated& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

template <typename Proto>
std::string serialized(const Proto& p) {
  std::string out;
  p.SerializeToString(&out);
  return out;
}

wire::Status::State toProto(WalkState s) {
  switch (s) {
    case WalkState::kWaiting: return wire::Status::WAITING;
    case WalkState::kWalking: return wire::Status::WALKING;
    case WalkState::kStopped: return wire::Status::STOPPED;
  }
  return wire::Status::STATE_UNSPECIFIED;
}

}  // namespace

const char* kindName(MessageKind kind) { return kKindNames[static_cast<int>(kind)]; }

std::optional<MessageKind> kindFromName(std::string_view name) {
  for (int i = 0; i < kMessageKinds; ++i)
    if (name == kKindNames[i]) return static_cast<MessageKind>(i);
  return std::nullopt;
}

MessageKind kindOf(const Message& message) { return static_cast<MessageKind>(message.index()); }

std::string encode(const JointCommandMsg& m) {
  wire::JointCommand p;
  putHeader(p, m.header);
  for (double v : m.q_rad) p.add_q_rad(v);
  for (double v : m.qdot_rad_s) p.add_qdot_rad_s(v);
  for (bool v : m.stance) p.add_stance(v);
  p.set_frame_sequence(m.frame_sequence);
  p.set_last_for_frame(m.last_for_frame);
  return serialized(p);
}

std::string encode(const RobotStateMsg& m) {
  wire::RobotState p;
  putHeader(p, m.header);
  for (double v : m.q_rad) p.add_q_rad(v);
  for (double v : m.qdot_rad_s) p.add_qdot_rad_s(v);
  for (bool v : m.contact) p.add_contact(v);
  p.set_holding(m.holding);
  if (m.clock_s) {
    p.set_clock_s(*m.clock_s);
    p.set_clock_rate(m.clock_rate);
  }
  return serialized(p);
}

std::string encode(const CameraFrameMsg& m) {
  wire::CameraFrame p;
  putHeader(p, m.header);
  p.set_period_s(m.period_s);
  p.set_encoding(wire::CameraFrame::BGR8);
  p.set_width(m.width);
  p.set_height(m.height);
  p.set_pixels(m.pixels);
  return serialized(p);
}

std::string encode(const StatusMsg& m) {
  wire::Status p;
  putHeader(p, m.header);
  p.set_state(toProto(m.state));
  p.set_pose_seen(m.pose_seen);
  p.set_x_m(m.x_m);
  p.set_y_m(m.y_m);
  p.set_heading_rad(m.heading_rad);
  p.set_distance_to_goal_m(m.distance_to_goal_m);
  p.set_frames(m.frames);
  p.set_commands(m.commands);
  p.set_replans(m.replans);
  p.set_stopped_by(m.stopped_by);
  return serialized(p);
}

std::string encode(const StopMsg& m) {
  wire::Stop p;
  putHeader(p, m.header);
  p.set_reason(m.reason);
  return serialized(p);
}

std::string encode(const RedetectMsg& m) {
  wire::Redetect p;
  putHeader(p, m.header);
  return serialized(p);
}

std::string encode(const Message& m) {
  return std::visit([](const auto& x) { return encode(x); }, m);
}

Decoder::Decoder(const DecoderLimits& limits) : limits_(limits) {}

bool Decoder::accept(MessageKind kind, const Header& h) {
  if (!have_session_ || h.session != session_) {
    if (have_session_) ++restarts_;
    have_session_ = true;
    session_ = h.session;
    for (bool& s : seen_) s = false;
  }
  const int k = static_cast<int>(kind);
  if (seen_[k] && h.sequence == last_[k]) return ++drops_.duplicated, false;
  if (seen_[k] && h.sequence < last_[k]) return ++drops_.out_of_order, false;
  seen_[k] = true;
  last_[k] = h.sequence;
  return true;
}

std::optional<Message> Decoder::decode(std::string_view kind_name, std::string_view bytes) {
  const std::optional<MessageKind> kind = kindFromName(kind_name);
  if (!kind) return ++drops_.malformed, std::nullopt;
  const std::size_t limit = *kind == MessageKind::kCameraFrame ? limits_.max_frame_bytes : limits_.max_message_bytes;
  if (bytes.size() > limit) return ++drops_.oversized, std::nullopt;
  // Parsed on its own first, so that a wrong version is told apart from a bad body.
  auto parse = [&](auto& proto) -> bool {
    if (!proto.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) return ++drops_.malformed, false;
    if (proto.version() != kWireVersion) return ++drops_.wrong_version, false;
    return true;
  };
  const std::size_t legs = limits_.legs;
  auto jointsOk = [legs](int q, int qdot, int flags) {
    if (q % 3 != 0 || q != qdot || flags * 3 != q) return false;
    return legs == 0 || static_cast<std::size_t>(flags) == legs;
  };
  switch (*kind) {
    case MessageKind::kJointCommand: {
      wire::JointCommand p;
      if (!parse(p)) return std::nullopt;
      if (!jointsOk(p.q_rad_size(), p.qdot_rad_s_size(), p.stance_size()) || !allFinite(p.q_rad()) ||
          !allFinite(p.qdot_rad_s()) || !std::isfinite(p.stamp_s()))
        return ++drops_.malformed, std::nullopt;
      if (!accept(*kind, getHeader(p))) return std::nullopt;
      JointCommandMsg m;
      m.header = getHeader(p);
      m.q_rad.assign(p.q_rad().begin(), p.q_rad().end());
      m.qdot_rad_s.assign(p.qdot_rad_s().begin(), p.qdot_rad_s().end());
      m.stance.assign(p.stance().begin(), p.stance().end());
      m.frame_sequence = p.frame_sequence();
      m.last_for_frame = p.last_for_frame();
      return Message(std::move(m));
    }
    case MessageKind::kRobotState: {
      wire::RobotState p;
      if (!parse(p)) return std::nullopt;
      if (!jointsOk(p.q_rad_size(), p.qdot_rad_s_size(), p.contact_size()) || !allFinite(p.q_rad()) ||
          !allFinite(p.qdot_rad_s()) || !std::isfinite(p.stamp_s()) ||
          (p.has_clock_s() && (!std::isfinite(p.clock_s()) || !(p.clock_rate() > 0) || !std::isfinite(p.clock_rate()))))
        return ++drops_.malformed, std::nullopt;
      if (!accept(*kind, getHeader(p))) return std::nullopt;
      RobotStateMsg m;
      m.header = getHeader(p);
      m.q_rad.assign(p.q_rad().begin(), p.q_rad().end());
      m.qdot_rad_s.assign(p.qdot_rad_s().begin(), p.qdot_rad_s().end());
      m.contact.assign(p.contact().begin(), p.contact().end());
      m.holding = p.holding();
      if (p.has_clock_s()) {
        m.clock_s = p.clock_s();
        m.clock_rate = p.clock_rate();
      }
      return Message(std::move(m));
    }
    case MessageKind::kCameraFrame: {
      wire::CameraFrame p;
      if (!parse(p)) return std::nullopt;
      const std::uint64_t w = p.width(), h = p.height();
      if (p.encoding() != wire::CameraFrame::BGR8 || w == 0 || h == 0 || w > limits_.max_image_side_px ||
          h > limits_.max_image_side_px || p.pixels().size() != w * h * 3 || !std::isfinite(p.stamp_s()) ||
          !(p.period_s() > 0) || !std::isfinite(p.period_s()))
        return ++drops_.malformed, std::nullopt;
      if (!accept(*kind, getHeader(p))) return std::nullopt;
      CameraFrameMsg m;
      m.header = getHeader(p);
      m.period_s = p.period_s();
      m.width = p.width();
      m.height = p.height();
      m.pixels = std::move(*p.mutable_pixels());
      return Message(std::move(m));
    }
    case MessageKind::kStatus: {
      wire::Status p;
      if (!parse(p)) return std::nullopt;
      if (p.state() == wire::Status::STATE_UNSPECIFIED || !wire::Status::State_IsValid(p.state()))
        return ++drops_.malformed, std::nullopt;
      if (!accept(*kind, getHeader(p))) return std::nullopt;
      StatusMsg m;
      m.header = getHeader(p);
      m.state = p.state() == wire::Status::WAITING   ? WalkState::kWaiting
                : p.state() == wire::Status::WALKING ? WalkState::kWalking
                                                     : WalkState::kStopped;
      m.pose_seen = p.pose_seen();
      m.x_m = p.x_m();
      m.y_m = p.y_m();
      m.heading_rad = p.heading_rad();
      m.distance_to_goal_m = p.distance_to_goal_m();
      m.frames = p.frames();
      m.commands = p.commands();
      m.replans = p.replans();
      m.stopped_by = p.stopped_by();
      return Message(std::move(m));
    }
    case MessageKind::kStop: {
      wire::Stop p;
      if (!parse(p)) return std::nullopt;
      if (!accept(*kind, getHeader(p))) return std::nullopt;
      return Message(StopMsg{getHeader(p), p.reason()});
    }
    case MessageKind::kRedetect: {
      wire::Redetect p;
      if (!parse(p)) return std::nullopt;
      if (!accept(*kind, getHeader(p))) return std::nullopt;
      return Message(RedetectMsg{getHeader(p)});
    }
  }
  return ++drops_.malformed, std::nullopt;
}

std::uint64_t newSession() {
  const auto now = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  std::uint64_t x = now ^ (static_cast<std::uint64_t>(::getpid()) << 32) ^ 0x9e3779b97f4a7c15ULL;
  // splitmix64's finaliser: nearby times and pids give unrelated sessions.
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return (x ^ (x >> 31)) | 1;  // never 0, the proto3 default of a sender that sets none
}

}  // namespace quadtrack::net
