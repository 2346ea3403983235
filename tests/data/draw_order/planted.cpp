// Planted for cmake/check_draw_order.py: the four calls marked FOUND are
// findings, everything else is allowed. Not compiled.
#include <random>

void planted(std::mt19937_64& twister) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d a(u(twister), u(twister), u(twister));           // FOUND
  const double b = std::ldexp(u(twister), static_cast<int>(u(twister)));  // FOUND
  place({u(twister), u(twister)}, turn(twister));                         // FOUND (the list against the turn)
  f(randomLeg(twister), drawVector<2>(u, twister));                       // FOUND
  // Allowed:
  const double x = u(twister), y = u(twister);  // declarators are sequenced
  const Eigen::Vector2d p{u(twister), u(twister)};  // a braced list is sequenced
  const Eigen::Vector3d q = drawVector<3>(u, twister);
  const double z = k % 2 == 0 ? u(twister) : 2.0 * u(twister);  // one branch runs
  g(x, y, "u(twister), u(twister)");  // a string
  h(u(twister), 3.0);  // one drawing argument /* u(twister), u(twister) */
}
