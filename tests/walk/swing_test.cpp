#include <doctest/doctest.h>

#include <cmath>

#include "quadtrack/walk/swing.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;

namespace {
constexpr double kDiffStep = 1e-6;          // [s]
constexpr double kDiffTolerance = 1e-6;     // [m/s], relative to speeds of order 0.1-1
constexpr double kEndVelocity = 1e-12;      // [m/s]
}  // namespace

TEST_CASE("the swing curve is C1: its velocity matches central differences and vanishes at both ends") {
  test::checkProperty("swing velocity", [] {
    const Eigen::Vector3d p0(*rc::gen::inRange(-100, 100) / 1000.0, *rc::gen::inRange(-100, 100) / 1000.0, 0.0);
    const Eigen::Vector3d p1(*rc::gen::inRange(-100, 100) / 1000.0, *rc::gen::inRange(-100, 100) / 1000.0, 0.0);
    const double h = *rc::gen::inRange(1, 100) / 1000.0;
    const double T = *rc::gen::inRange(50, 1000) / 1000.0;
    const double t = *rc::gen::inRange(1, 999) / 1000.0 * T;
    const SwingPoint s = swingPoint(p0, p1, h, T, t);
    const Eigen::Vector3d fd =
        (swingPoint(p0, p1, h, T, t + kDiffStep).p_W - swingPoint(p0, p1, h, T, t - kDiffStep).p_W) /
        (2 * kDiffStep);
    RC_ASSERT((s.v_W - fd).norm() <= kDiffTolerance);
    RC_ASSERT(swingPoint(p0, p1, h, T, 0.0).v_W.norm() <= kEndVelocity);
    RC_ASSERT(swingPoint(p0, p1, h, T, T).v_W.norm() <= kEndVelocity);
    RC_ASSERT((swingPoint(p0, p1, h, T, 0.0).p_W - p0).norm() <= 1e-15);
    RC_ASSERT((swingPoint(p0, p1, h, T, T).p_W - p1).norm() <= 1e-15);
  });
}

TEST_CASE("the swing's apex is the swing height above the floor, half way") {
  const Eigen::Vector3d p0(0, 0, 0), p1(0.02, 0.01, 0);
  const SwingPoint mid = swingPoint(p0, p1, 0.03, 0.2, 0.1);
  CHECK(mid.p_W.z() == doctest::Approx(0.03));
  CHECK(mid.v_W.z() == doctest::Approx(0.0));
  CHECK((mid.p_W.head<2>() - 0.5 * p1.head<2>()).norm() < 1e-15);
  for (int k = 0; k <= 100; ++k) CHECK(swingPoint(p0, p1, 0.03, 0.2, 0.002 * k).p_W.z() <= 0.03 + 1e-15);
}

TEST_CASE("the swing foot rises and comes down straight for kSwingClearPhase of the swing") {
  const Eigen::Vector3d p0(0.01, -0.02, 0), p1(0.03, 0.01, 0);
  constexpr double h = 0.02, T = 0.3;
  const double clear_m = h * 64.0 * std::pow(kSwingClearPhase * (1.0 - kSwingClearPhase), 3);
  for (int k = 0; k <= 100; ++k) {
    const double s = kSwingClearPhase * k / 100.0;
    for (const double t : {s * T, (1.0 - s) * T}) {
      const SwingPoint p = swingPoint(p0, p1, h, T, t);
      CHECK(p.v_W.head<2>().norm() == 0.0);
      CHECK((p.p_W.head<2>() - (t < T / 2 ? p0 : p1).head<2>()).norm() <= 1e-15);
    }
  }
  // Where it starts and ends moving across it is 0.133 h above the floor.
  CHECK(swingPoint(p0, p1, h, T, kSwingClearPhase * T).p_W.z() == doctest::Approx(clear_m));
  CHECK(clear_m == doctest::Approx(0.133 * h).epsilon(0.01));
  CHECK(swingPoint(p0, p1, h, T, (1.0 - kSwingClearPhase) * T).p_W.z() == doctest::Approx(clear_m));
}
