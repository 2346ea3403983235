#include "quadtrack/vision/circle_fit.hpp"
#include "quadtrack/common/random.hpp"

#include <doctest/doctest.h>

#include <random>

#include "support/finite_diff.hpp"
#include "support/rc_doctest.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

constexpr double kGradientTolerance = 1e-7;

std::vector<Eigen::Vector2d> arc(const Eigen::Vector2d& c, double r, double from, double to, int n,
                                 double noise, std::mt19937& rng) {
  std::normal_distribution<double> e(0.0, noise);
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < n; ++k) {
    const double a = from + (to - from) * k / n;
    pts.push_back(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)) +
                  drawVector<2>(e, rng));
  }
  return pts;
}

}  // namespace

TEST_CASE("the residual's gradient matches central differences") {
  const Eigen::Vector2d p(3.0, -1.0);
  for (const Eigen::Vector3d& circle :
       {Eigen::Vector3d(0.5, 0.2, 2.0), Eigen::Vector3d(-4.0, 3.0, 1.0)}) {
    Eigen::Vector3d g;
    circleResidual(p, circle, &g);
    const auto f = [&](const Eigen::Vector3d& c) { return circleResidual(p, c); };
    CHECK((g - test::centralGradient<3>(f, circle)).norm() < kGradientTolerance);
  }
}

TEST_CASE("exact points on a circle give it back exactly, from the algebraic fit on") {
  test::checkProperty("fit(circle points) = circle", [] {
    const Eigen::Vector2d c(*rc::gen::inRange(-1000, 1000) * 0.5,
                            *rc::gen::inRange(-1000, 1000) * 0.5);
    const double r = *rc::gen::inRange(5, 500) * 1.0;
    std::mt19937 rng(1);
    const auto pts = arc(c, r, 0.0, 2.0 * M_PI, 64, 0.0, rng);
    const CircleFit algebraic = algebraicCircleFit(pts);
    RC_ASSERT(algebraic.ok);
    RC_ASSERT((algebraic.center - c).norm() < 1e-8 * r);
    const CircleFit fit = fitCircle(pts, {});
    RC_ASSERT(fit.ok);
    RC_ASSERT((fit.center - c).norm() < 1e-8 * r);
    RC_ASSERT(std::abs(fit.radius - r) < 1e-8 * r);
  });
}

TEST_CASE("a notch of a fifth of the rim does not bend the robust circle") {
  // Edges of a disc with a highlight that eats into its rim: a fifth of the
  // edge points lie 4 px inside the true circle.
  std::mt19937 rng(5);
  std::vector<Eigen::Vector2d> pts = arc({100.0, 80.0}, 30.0, 0.0, 1.6 * M_PI, 160, 0.1, rng);
  const auto notch = arc({100.0, 80.0}, 26.0, 1.6 * M_PI, 2.0 * M_PI, 40, 0.1, rng);
  pts.insert(pts.end(), notch.begin(), notch.end());
  const CircleFit fit = fitCircle(pts, {});
  REQUIRE(fit.ok);
  CHECK((fit.center - Eigen::Vector2d(100.0, 80.0)).norm() < 0.05);
  CHECK(fit.radius == doctest::Approx(30.0).epsilon(0.002));
  CHECK(fit.inliers <= 170);
  CHECK(fit.rms < 0.2);
  // Plain least squares is pulled in by the notch.
  const CircleFit plain = algebraicCircleFit(pts);
  CHECK((plain.center - Eigen::Vector2d(100.0, 80.0)).norm() > 0.3);
}

TEST_CASE("a quarter arc, as seen of a disc cut by the image border, fixes the whole circle") {
  std::mt19937 rng(9);
  const auto pts = arc({-10.0, 50.0}, 40.0, -0.25 * M_PI, 0.25 * M_PI, 60, 0.1, rng);
  const CircleFit fit = fitCircle(pts, {});
  REQUIRE(fit.ok);
  CHECK((fit.center - Eigen::Vector2d(-10.0, 50.0)).norm() < 0.5);
  CHECK(fit.radius == doctest::Approx(40.0).epsilon(0.01));
}

TEST_CASE("too few or collinear points have no circle") {
  CHECK_FALSE(fitCircle({{0, 0}, {1, 1}}, {}).ok);
  CHECK_FALSE(fitCircle({{0, 0}, {1, 1}, {2, 2}, {3, 3}}, {}).ok);
  CHECK_FALSE(fitCircle({}, {}).ok);
}
