#pragma once
// The wire format between the server (`quadtrack serve`) and the robot
// (`quadtrack sim`, or a real one): six messages (joint command, robot
// state, camera frame, status, stop, redetect) encoded with Protocol Buffers
// (src/net/wire.proto; docs/formats.md "Wire format"). On the socket each
// message is two ZeroMQ frames: its kind's name ("command", "state", "frame",
// "status", "stop", "redetect") and the encoded message. This header is plain C++: the
// generated protobuf code stays inside src/net/.
//
// Decoding never trusts the bytes: a message that does not parse, is larger
// than its kind allows, carries another version, repeats the last sequence
// number of its stream or goes back in it is counted (DropCounts) and
// dropped, never thrown.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace quadtrack::net {

/// The version every message carries; a message with another is dropped.
constexpr std::uint32_t kWireVersion = 1;

enum class MessageKind { kJointCommand, kRobotState, kCameraFrame, kStatus, kStop, kRedetect };
constexpr int kMessageKinds = 6;
/// "command", "state", "frame", "status", "stop", "redetect": the first ZeroMQ frame.
const char* kindName(MessageKind kind);
std::optional<MessageKind> kindFromName(std::string_view name);

/// What every message starts with. `session` is drawn by the sender when it
/// starts (a restarted peer has a new one); `sequence` grows within a session.
struct Header {
  std::uint64_t session = 0;
  std::uint64_t sequence = 0;
  double stamp_s = 0.0;  // the robot's clock [s]
};

struct JointCommandMsg {
  Header header;
  std::vector<double> q_rad;       // 3 per leg [rad]
  std::vector<double> qdot_rad_s;  // 3 per leg [rad/s]
  std::vector<bool> stance;        // per leg
  std::uint64_t frame_sequence = 0;  // the frame it was computed from
  bool last_for_frame = false;
};

struct RobotStateMsg {
  Header header;
  std::vector<double> q_rad, qdot_rad_s;  // 3 per leg
  std::vector<bool> contact;              // per leg
  bool holding = false;                   // the watchdog holds the posture
  /// A paced robot's clock when it sent this [s]; nullopt: its clock waits
  /// for the server (lockstep), which sends each frame's commands at once.
  std::optional<double> clock_s;
  double clock_rate = 1.0;  // robot seconds per wall second, when clock_s is given
};

struct CameraFrameMsg {
  Header header;
  double period_s = 0.0;  // the camera's frame period [s]
  std::uint32_t width = 0, height = 0;
  std::string pixels;     // BGR8: width * height * 3 bytes
};

enum class WalkState { kWaiting, kWalking, kStopped };

struct StatusMsg {
  Header header;
  WalkState state = WalkState::kWaiting;
  bool pose_seen = false;
  double x_m = 0.0, y_m = 0.0, heading_rad = 0.0;  // the filter's body pose in W
  double distance_to_goal_m = 0.0;
  std::uint64_t frames = 0, commands = 0;
  std::uint32_t replans = 0;
  std::string stopped_by;  // when kStopped
};

struct StopMsg {
  Header header;
  std::string reason;
};

/// A status client asks the server to find the goal and obstacles again.
struct RedetectMsg {
  Header header;
};

using Message = std::variant<JointCommandMsg, RobotStateMsg, CameraFrameMsg, StatusMsg, StopMsg, RedetectMsg>;
MessageKind kindOf(const Message& message);

/// The encoded message (version kWireVersion), ready for the second frame.
std::string encode(const JointCommandMsg& m);
std::string encode(const RobotStateMsg& m);
std::string encode(const CameraFrameMsg& m);
std::string encode(const StatusMsg& m);
std::string encode(const StopMsg& m);
std::string encode(const RedetectMsg& m);
std::string encode(const Message& m);

/// Why a message was dropped.
struct DropCounts {
  std::uint64_t malformed = 0;      // does not parse, unknown kind, inconsistent sizes, non-finite values
  std::uint64_t oversized = 0;      // more bytes than its kind allows (not parsed)
  std::uint64_t wrong_version = 0;  // another version than kWireVersion
  std::uint64_t duplicated = 0;     // the last sequence number of its stream again
  std::uint64_t out_of_order = 0;   // an older sequence number than the last of its stream
  std::uint64_t total() const { return malformed + oversized + wrong_version + duplicated + out_of_order; }
};

struct DecoderLimits {
  /// Legs a command or state must have (3 joints each); 0 accepts any count.
  std::size_t legs = 0;
  std::size_t max_frame_bytes = 64u << 20;    // a camera frame [bytes]
  std::size_t max_message_bytes = 64u << 10;  // any other message [bytes]
  std::uint32_t max_image_side_px = 8192;
};

/// Decodes messages of one peer, keeping the last sequence number of each
/// kind's stream (a new session starts them afresh).
class Decoder {
 public:
  explicit Decoder(const DecoderLimits& limits = {});
  /// The message, or nullopt when it is dropped (counted in drops()).
  std::optional<Message> decode(std::string_view kind, std::string_view bytes);
  const DropCounts& drops() const { return drops_; }
  /// Sessions seen after the first (the peer restarted).
  std::uint64_t restarts() const { return restarts_; }

 private:
  bool accept(MessageKind kind, const Header& header);
  DecoderLimits limits_;
  DropCounts drops_;
  std::uint64_t session_ = 0, restarts_ = 0;
  bool have_session_ = false;
  std::uint64_t last_[kMessageKinds] = {};
  bool seen_[kMessageKinds] = {};
};

/// A session number for a process that starts now (time and pid mixed).
std::uint64_t newSession();

}  // namespace quadtrack::net
