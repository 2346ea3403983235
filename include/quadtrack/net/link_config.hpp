#pragma once
// The robot file's `link` section (optional; absent keys keep the defaults):
// how the robot and the server talk (docs/commands/serve.md "Robot file").
//   link:
//     control_rate: 100   # joint commands per second the server sends [Hz]
//     watchdog: 0.2       # the robot holds its posture after this long without a command [s]
//     pose_timeout: 1.0   # the server stops the walk when the camera has lost the robot this long [s]
//
// The keys are declared once, in kLinkFields (link_config.cpp): the reader,
// the validation and the docs table come from it.

#include <string>

namespace quadtrack::net {

struct LinkParams {
  double control_rate_hz = 100.0;  // > 0
  double watchdog_s = 0.2;         // > 0
  double pose_timeout_s = 1.0;     // > 0
};

/// Throws ParamError naming the key (control_rate, watchdog, pose_timeout)
/// for a value that is not finite and > 0.
void validate(const LinkParams& params);

/// Throws io::InputError naming the file, line and key for an unknown key
/// or a bad value.
LinkParams loadLinkParams(const std::string& robot_path);
LinkParams parseLinkParams(const std::string& yaml_text, const std::string& source);

}  // namespace quadtrack::net
