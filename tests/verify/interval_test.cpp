// The interval arithmetic under the Lyapunov certificate: every operation must
// contain the exact result, checked on cases where round-to-nearest is known to
// lose (inexact sums, products, quotients, square roots, overflow, underflow,
// sin and cos at large arguments and at their extrema).

#include "verify/interval.hpp"
#include "verify/certificate_check.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>
#include "quadtrack/common/random.hpp"

using quadtrack::verify::iv::Interval;
using quadtrack::verify::iv::nextDown;
using quadtrack::verify::iv::nextUp;

namespace {
// a * b - x exactly has the sign of fma(a, b, -x) (one rounding keeps the sign).
bool productAtMost(double a, double b, double x) { return std::fma(a, b, -x) <= 0.0; }
bool productAtLeast(double a, double b, double x) { return std::fma(a, b, -x) >= 0.0; }

constexpr int kSinCosTrials = 20000;
// sinCos(lo, hi) = {sin lower, sin upper, cos lower, cos upper} over [lo, hi]
// must hold sinl and cosl at both ends and two points between, for random
// intervals up to max_width wide.
template <class SinCos>
void requireSinCosContain(unsigned seed, double max_width, SinCos&& sinCos) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> centre(-20.0, 20.0), width(0.0, max_width), unit(0.0, 1.0);
  for (int k = 0; k < kSinCosTrials; ++k) {
    const double lo = centre(rng);
    const double w = width(rng);  // before its fraction: one order on every compiler (common/random.hpp)
    const double hi = lo + w * unit(rng);
    const std::array<double, 4> b = sinCos(lo, hi);
    for (int j = 0; j < 4; ++j) {
      const double x = j == 0 ? lo : j == 1 ? hi : lo + (hi - lo) * unit(rng);
      const long double sx = sinl(static_cast<long double>(x));
      const long double cx = cosl(static_cast<long double>(x));
      REQUIRE(static_cast<long double>(b[0]) <= sx);
      REQUIRE(sx <= static_cast<long double>(b[1]));
      REQUIRE(static_cast<long double>(b[2]) <= cx);
      REQUIRE(cx <= static_cast<long double>(b[3]));
    }
  }
}
}  // namespace

TEST_CASE("nextUp and nextDown step one double, as std::nextafter does") {
  const double inf = std::numeric_limits<double>::infinity();
  for (double x : {0.0, -0.0, 1.0, -1.0, 0.1, -1e-310, DBL_MIN, DBL_TRUE_MIN, -DBL_TRUE_MIN,
                   DBL_MAX, -DBL_MAX, 3.0e300, M_PI}) {
    CHECK(nextUp(x) == std::nextafter(x, inf));
    CHECK(nextDown(x) == std::nextafter(x, -inf));
  }
  CHECK(nextUp(inf) == inf);
  CHECK(nextDown(-inf) == -inf);
  CHECK(std::isnan(nextUp(std::nan(""))));
}

TEST_CASE("sums, products, quotients and square roots contain the exact result") {
  // 0.1 + 0.2 is inexact in double; exact in long double (54 bits needed).
  const Interval s = Interval(0.1) + Interval(0.2);
  const long double exact = static_cast<long double>(0.1) + static_cast<long double>(0.2);
  CHECK(static_cast<long double>(s.lo) < exact);
  CHECK(exact < static_cast<long double>(s.hi));
  CHECK(static_cast<long double>(0.1 + 0.2) != exact);  // really a hard case: inexact

  // 1 / 3 and 2 / 3: lo * 3 <= 1 <= hi * 3 exactly.
  for (double num : {1.0, 2.0, -1.0}) {
    const Interval q = Interval(num) / Interval(3.0);
    CHECK(productAtMost(q.lo, 3.0, num));
    CHECK(productAtLeast(q.hi, 3.0, num));
  }
  // 0.1 * 3 (= 0.30000000000000004 rounded): its exact value lies inside.
  const Interval p = Interval(0.1) * Interval(3.0);
  CHECK(std::fma(0.1, 3.0, -p.lo) > 0.0);
  CHECK(std::fma(0.1, 3.0, -p.hi) < 0.0);
  // sqrt(2): lo^2 <= 2 <= hi^2 exactly.
  const Interval r = sqrt(Interval(2.0));
  CHECK(productAtMost(r.lo, r.lo, 2.0));
  CHECK(productAtLeast(r.hi, r.hi, 2.0));
  // Overflow: the exact 1e309 lies above DBL_MAX, inside [DBL_MAX, inf].
  const Interval big = Interval(1e308) * Interval(10.0);
  CHECK(big.lo == DBL_MAX);
  CHECK(big.hi == std::numeric_limits<double>::infinity());
  // Underflow: 1e-400 > 0 rounds to 0 but stays inside.
  const Interval tiny = Interval(1e-200) * Interval(1e-200);
  CHECK(tiny.lo <= 0.0);
  CHECK(tiny.hi > 0.0);
  // Dividing by an interval holding zero proves nothing.
  CHECK(!(Interval(1.0) / Interval(-1.0, 1.0)).isFinite());
  // sqr is tight and never negative.
  CHECK((sqr(Interval(-2.0, 1.0))).lo == 0.0);
  CHECK((Interval(-2.0, 1.0) * Interval(-2.0, 1.0)).lo < 0.0);
}

TEST_CASE("sin and cos contain the values at hard arguments and at their extrema") {
  // sin(1e22) and cos(1e22), correctly rounded (a classic argument-reduction test).
  const Interval s = sin(Interval(1e22)), c = cos(Interval(1e22));
  CHECK(s.contains(-0.8522008497671888));
  CHECK(c.contains(0.5232147853951389));
  // sin of the double nearest pi is 1.2246467991473532e-16 (not 0).
  CHECK(sin(Interval(M_PI)).contains(1.2246467991473532e-16));
  CHECK(sin(Interval(M_PI)).lo <= 1.2246467991473532e-16);
  // Extrema inside the interval: the bound is the extremum itself.
  CHECK(sin(Interval(1.0, 2.0)).hi == 1.0);
  CHECK(cos(Interval(3.0, 3.5)).lo == -1.0);
  CHECK(cos(Interval(-0.1, 0.1)).hi == 1.0);
  CHECK(sin(Interval(-7.0, 0.0)).lo == -1.0);
  CHECK(sin(Interval(0.0, 7.0)).lo == -1.0);  // 3 pi / 2 inside
  // Random intervals and points against long double sinl / cosl.
  requireSinCosContain(7, 3.0, [](double lo, double hi) {
    const Interval si = sin(Interval(lo, hi)), ci = cos(Interval(lo, hi));
    return std::array<double, 4>{si.lo, si.hi, ci.lo, ci.hi};
  });
}

TEST_CASE("the certificate checker's own sin and cos contain the values at their extrema and over random intervals") {
  using quadtrack::verify::checker::checkerCos;
  using quadtrack::verify::checker::checkerSin;
  // Extrema inside (or at) the interval: the bound is the extremum itself.
  CHECK(checkerSin(1.0, 2.0)[1] == 1.0);
  CHECK(checkerCos(3.0, 3.5)[0] == -1.0);
  CHECK(checkerCos(-0.1, 0.1)[1] == 1.0);
  CHECK(checkerSin(-2.0, -1.5)[0] == -1.0);
  CHECK(checkerSin(4.0, 5.0)[0] == -1.0);  // 3 pi / 2
  CHECK(checkerCos(M_PI, M_PI)[0] == -1.0);  // the double nearest pi, within 1e-9 rad of pi
  CHECK(checkerSin(M_PI / 2, M_PI / 2)[1] == 1.0);
  CHECK(checkerCos(-2 * M_PI, -2 * M_PI)[1] == 1.0);
  // sin of the double nearest pi is 1.2246467991473532e-16 (not 0).
  const std::array<double, 2> s_pi = checkerSin(M_PI, M_PI);
  CHECK(s_pi[0] <= 1.2246467991473532e-16);
  CHECK(1.2246467991473532e-16 <= s_pi[1]);
  // Wide and far intervals: Boost's own reduction (sin(1e22), correctly rounded).
  const std::array<double, 2> s_far = checkerSin(1e22, 1e22);
  CHECK(s_far[0] <= -0.8522008497671888);
  CHECK(-0.8522008497671888 <= s_far[1]);
  CHECK(checkerCos(0.0, 4.0)[0] == -1.0);
  // Random intervals (some wider than 3 rad: Boost's reduction) against long double sinl / cosl.
  requireSinCosContain(11, 3.5, [](double lo, double hi) {
    const std::array<double, 2> si = checkerSin(lo, hi), ci = checkerCos(lo, hi);
    return std::array<double, 4>{si[0], si[1], ci[0], ci[1]};
  });
}

TEST_CASE("sinc contains sin(x)/x over intervals through 0, near pi and beyond, and holds 1 at 0") {
  using quadtrack::verify::iv::sinc;
  CHECK(sinc(Interval(0.0)).contains(1.0));
  CHECK(sinc(Interval(0.0)).lo >= 1.0 - 1e-15);
  CHECK(sinc(Interval(-1e-300, 1e-300)).contains(1.0));
  // Its minimum, -0.2172336 at x = 4.4934, lies within the wide-interval bound.
  CHECK(sinc(Interval(4.0, 5.0)).lo <= -0.2172336282112217);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> centre(-6.0, 6.0), unit(0.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    const double w = k % 3 == 0 ? 1e-6 * unit(rng) : 2.0 * unit(rng) * unit(rng);
    const double lo = centre(rng) * (k % 5 == 0 ? 1e-3 : 1.0), hi = lo + w;
    const Interval s = sinc(Interval(lo, hi));
    REQUIRE(s.lo <= s.hi);
    for (int j = 0; j < 4; ++j) {
      const double x = j == 0 ? lo : j == 1 ? hi : lo + (hi - lo) * unit(rng);
      const long double v = x == 0.0 ? 1.0L : sinl(static_cast<long double>(x)) / x;
      REQUIRE(static_cast<long double>(s.lo) <= v);
      REQUIRE(v <= static_cast<long double>(s.hi));
    }
  }
}

TEST_CASE("intersect keeps the common part of two enclosures of one value") {
  using quadtrack::verify::iv::intersect;
  const Interval a = intersect(Interval(-1.0, 2.0), Interval(0.5, 3.0));
  CHECK(a.lo == 0.5);
  CHECK(a.hi == 2.0);
  const Interval disjoint = intersect(Interval(0.0, 1.0), Interval(2.0, 3.0));
  CHECK_FALSE(disjoint.lo <= disjoint.hi);  // the caller's signal that they cannot both hold
}

TEST_CASE("an interval times a point has the bounds, bit for bit, of the product with the point as an interval") {
  // The enclosures' trees (and so the certificates) must not depend on which
  // of the two products a line calls.
  constexpr int kTrials = 20000;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  const auto same = [](Interval x, Interval y) {
    return std::memcmp(&x.lo, &y.lo, sizeof x.lo) == 0 && std::memcmp(&x.hi, &y.hi, sizeof x.hi) == 0;
  };
  std::vector<std::pair<Interval, double>> cases = {
      {Interval(-1.0, 1.0), 0.0}, {Interval(-1.0, 1.0), -0.0}, {Interval(0.0, 0.0), -3.0},
      {Interval(-inf, 1.0), 0.0}, {Interval(1.0, inf), -2.0},  {Interval(-0.0, 0.0), 0.1}};
  // A mantissa in [0, 1) times 2^0..2^39; the exponent drawn first, as gcc's
  // right-to-left arguments did (common/random.hpp).
  const auto magnitude = [&] {
    const int exponent = static_cast<int>(40.0 * unit(rng));
    return std::ldexp(unit(rng), exponent);
  };
  for (int k = 0; k < kTrials; ++k) {
    const double a = magnitude();
    const double b = a + std::abs(magnitude());
    cases.push_back({Interval(a, b), magnitude()});
  }
  for (const std::pair<Interval, double>& c : cases) {
    const Interval x = c.first;  // not a structured binding: CAPTURE's lambdas (clang) cannot capture one
    const double s = c.second;
    CAPTURE(x.lo);
    CAPTURE(x.hi);
    CAPTURE(s);
    CHECK(same(x * s, x * Interval(s)));
    CHECK(same(s * x, Interval(s) * x));
  }
}

TEST_CASE("sinCos of an interval has the bounds of sin and cos bit for bit") {
  // The search calls sinCos (glibc's sincos at each end) where it needs both:
  // its trees must be those of sin and cos called apart.
  constexpr int kTrials = 200000;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  const auto same = [](Interval x, Interval y) {
    return std::memcmp(&x.lo, &y.lo, sizeof x.lo) == 0 && std::memcmp(&x.hi, &y.hi, sizeof x.hi) == 0;
  };
  std::vector<Interval> cases = {Interval(0.0), Interval(-0.0, 0.0), Interval(M_PI), Interval(1e22),
                                 Interval(-inf, 1.0), Interval(0.0, 7.0), Interval(-1e6, 1e6)};
  for (int k = 0; k < kTrials; ++k) {
    const double span = k % 3 == 0 ? 4.0 : k % 3 == 1 ? 40.0 : 1e6;
    const double lo = span * (2.0 * unit(rng) - 1.0);
    const int exponent = -static_cast<int>(40.0 * unit(rng));
    const double mantissa = unit(rng);
    cases.push_back(Interval(lo, k % 5 == 0 ? lo : lo + std::ldexp(mantissa, exponent)));
  }
  for (const Interval& x : cases) {
    CAPTURE(x.lo);
    CAPTURE(x.hi);
    const quadtrack::verify::iv::SinCos sc = quadtrack::verify::iv::sinCos(x);
    CHECK(same(sc.s, sin(x)));
    CHECK(same(sc.c, cos(x)));
  }
}

TEST_CASE("the SSE2 sums differences and products have the scalar operations' bounds bit for bit") {
  // Both ends in one register must not move a tree: every pair of intervals
  // made of signed zeros, denormals, the extremes, infinities and NaN (in
  // either order), and random ones, against the operations one end at a time.
  namespace iv = quadtrack::verify::iv;
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const auto same = [](Interval x, Interval y) {
    return std::memcmp(&x.lo, &y.lo, sizeof x.lo) == 0 && std::memcmp(&x.hi, &y.hi, sizeof x.hi) == 0;
  };
  const std::vector<double> values = {0.0,     -0.0,     DBL_TRUE_MIN, -DBL_TRUE_MIN, DBL_MIN, -DBL_MIN,
                                      1.0,     -1.0,     0.1,          -0.1,          3.0,     -3.0,
                                      DBL_MAX, -DBL_MAX, inf,          -inf,          nan};
  std::vector<Interval> cases;
  for (double l : values)
    for (double h : values) cases.push_back(Interval(l, h));  // lo > hi too: an empty intersection
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    const int exponent = static_cast<int>(60.0 * unit(rng));
    const double a = std::ldexp(unit(rng), exponent);
    const double w = std::ldexp(std::abs(unit(rng)), exponent);
    cases.push_back(Interval(a, a + w));
  }
  for (const Interval& x : cases) {
    for (const Interval& y : cases) {
      CAPTURE(x.lo);
      CAPTURE(x.hi);
      CAPTURE(y.lo);
      CAPTURE(y.hi);
      REQUIRE(same(x + y, iv::scalar::add(x, y)));
      REQUIRE(same(x - y, iv::scalar::sub(x, y)));
      REQUIRE(same(x * y, iv::scalar::mul(x, y)));
      REQUIRE(same(x * y.lo, iv::scalar::mulPoint(x, y.lo)));
    }
  }
}
