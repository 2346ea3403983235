#pragma once
// The default walking robot: the paper's leg (Tables II/III: a = 2, 6, 10 cm,
// home (0, pi/4, -3pi/4)) at four hips. The paper gives no hip layout, body or
// gait; these are ours, and examples/config/robot.yaml writes them out.
//
// Hips at the corners of a 0.20 m square, each hip frame turned by yaw = +-45
// or +-135 degrees so the leg points diagonally outward (an "X" layout, as
// Hirose's PV II, the paper's reference [2]): the feet then stand at the
// corners of a 0.288 m square, the support polygon is the same seen from
// every multiple of 90 degrees, and no crab direction beta is privileged --
// the paper's path turns through beta from about 0 to pi/2. Mounting z_down
// (DH frame 0 turned by pi about its x axis) puts the home foot 5.76 cm below
// its hip (eq. 9 at home gives +5.76 cm, above), so the hips stand 5.76 cm
// above the floor. Body 1.5 kg, its CoM at the body origin (the centre of the
// hips). Servos: a standard hobby servo's 6.16 rad/s and 0.922 N m
// (ServoParams). Gait: duty 0.86, 2.2 s cycles of one 2 cm crab step (Table
// II's r; the servos allow 1.78-1.79 s), 2 cm swing apex, sway on with a 2 cm
// margin. Controller: the paper's K = 5 I at 1 kHz (RK4), paper::controller(),
// its rate limit the servos' speed.

#include "quadtrack/walk/walk.hpp"

namespace quadtrack {

RobotDescription defaultRobot();

}  // namespace quadtrack
