#pragma once
// The robot file's `link` section (optional; absent keys keep the defaults):
// how the robot and the server talk (docs/commands/serve.md "Robot file").
//   link:
//     control_rate: 100   # joint commands per second the server sends [Hz]
//     watchdog: 0.2       # the robot holds its posture after this long without a command [s]
//     pose_timeout: 1.0   # the server stops the walk when the camera has lost the robot this long [s]
//     send_lead: 0.002    # a paced robot's commands leave the server this long before they are due [s]
//
// The keys are declared once, in LinkParams::Describe: the reader, the
// validation, the schema and the docs table come from it.

#include <string>

#include "quadtrack/common/fields.hpp"

namespace quadtrack::net {

/// Bounds: a servo bus takes commands at up to 1 kHz; a watchdog or timeout
/// beyond a minute no longer guards anything.
constexpr double kMaxControlRate_hz = 1000.0;
constexpr double kMaxLinkTimeout_s = 60.0;

struct LinkParams {
  double control_rate_hz = 100.0;
  double watchdog_s = 0.2;
  double pose_timeout_s = 1.0;
  double send_lead_s = 0.002;

  template <typename Archive>
  static void Describe(Archive& a) {
    using fields::field;
    using L = LinkParams;
    a(field("control_rate", &L::control_rate_hz).unit("Hz")
          .interval(0.0, kMaxControlRate_hz, true, false).noun("a rate").optional()
          .doc("joint commands per second of robot time (a whole number of controller.dt steps per command)"));
    a(field("watchdog", &L::watchdog_s).unit("s").interval(0.0, kMaxLinkTimeout_s, true, false)
          .noun("a time").optional()
          .doc("the robot holds its posture after this long without a command"));
    a(field("pose_timeout", &L::pose_timeout_s).unit("s")
          .interval(0.0, kMaxLinkTimeout_s, true, false).noun("a time").optional()
          .doc("the server stops the walk when the camera has lost the robot this long"));
    a(field("send_lead", &L::send_lead_s).unit("s").in(0.0, 1.0).noun("a time").optional()
          .doc("a paced robot's commands leave the server this long before they are due on its clock "
               "(its way over the link; 0 for a robot that applies each command as it comes)"));
  }
};

/// Throws ParamError naming the key (link.control_rate, ...) for a value
/// outside its range.
void validate(const LinkParams& params);

/// Throws io::InputError naming the file, line and key for an unknown key
/// or a bad value.
LinkParams loadLinkParams(const std::string& robot_path);
LinkParams parseLinkParams(const std::string& yaml_text, const std::string& source);

}  // namespace quadtrack::net
