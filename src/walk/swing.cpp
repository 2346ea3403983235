#include "quadtrack/walk/swing.hpp"

#include <algorithm>

namespace quadtrack {

double smoothStep(double s) { return s * s * s * (10.0 + s * (-15.0 + 6.0 * s)); }

double smoothStepDerivative(double s) { return 30.0 * s * s * (1.0 - s) * (1.0 - s); }

SwingPoint swingPoint(const Eigen::Vector3d& p0_W, const Eigen::Vector3d& p1_W, double height_m,
                      double duration_s, double t_s) {
  const double s = std::clamp(t_s / duration_s, 0.0, 1.0);
  const double u = 1.0 - s;
  // Horizontally the quintic runs over [a, 1 - a] of the swing (swing.hpp).
  constexpr double a = kSwingClearPhase;
  const double sh = std::clamp((s - a) / (1.0 - 2.0 * a), 0.0, 1.0);
  const Eigen::Vector3d across(p1_W.x() - p0_W.x(), p1_W.y() - p0_W.y(), 0.0);
  const Eigen::Vector3d up(0.0, 0.0, p1_W.z() - p0_W.z());
  SwingPoint point;
  point.p_W = p0_W + smoothStep(sh) * across + smoothStep(s) * up;
  point.v_W = smoothStepDerivative(sh) / ((1.0 - 2.0 * a) * duration_s) * across +
              smoothStepDerivative(s) / duration_s * up;
  // 64 s^3 (1 - s)^3 and its derivative 192 s^2 (1 - s)^2 (1 - 2 s).
  point.p_W.z() += height_m * 64.0 * s * s * s * u * u * u;
  point.v_W.z() += height_m * 192.0 * s * s * u * u * (1.0 - 2.0 * s) / duration_s;
  return point;
}

}  // namespace quadtrack
