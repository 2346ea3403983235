// The certificate checker of `verify check-certificate`: the enclosure of
// verify/certificate_check.hpp on Boost.Interval (its own range reduction for
// sin and cos, its own operations), not the search's step_enclosure.cpp.

#include <boost/numeric/interval.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <thread>

#include "verify/certificate_check.hpp"

namespace quadtrack::verify {

namespace {

// The checker's one step of a double's bit pattern outward
// (certificate_check.hpp, checker::stepUp). The prover has the same step
// (verify/interval.hpp, iv::nextUp); the checker keeps its own so that it
// shares no arithmetic with what it checks (docs/verification.md, "A second
// opinion on the arithmetic").
inline double up(double x) { return checker::stepUp(x); }
inline double down(double x) { return checker::stepDown(x); }

// Round-to-nearest results moved one ulp outward (two for glibc's cos, whose
// error is at most 1 ulp); Boost reduces the argument of cos with its own
// interval enclosure of pi.
struct OutwardRounding {
  using unprotected_rounding = OutwardRounding;
  void init() {}
  template <class U> double conv_down(const U& v) { return static_cast<double>(v); }
  template <class U> double conv_up(const U& v) { return static_cast<double>(v); }
  double add_down(double x, double y) { return down(x + y); }
  double add_up(double x, double y) { return up(x + y); }
  double sub_down(double x, double y) { return down(x - y); }
  double sub_up(double x, double y) { return up(x - y); }
  double mul_down(double x, double y) { return down(x * y); }
  double mul_up(double x, double y) { return up(x * y); }
  double div_down(double x, double y) { return down(x / y); }
  double div_up(double x, double y) { return up(x / y); }
  double median(double x, double y) { return (x + y) / 2; }
  double sqrt_down(double x) { return x <= 0.0 ? 0.0 : std::max(0.0, down(std::sqrt(x))); }
  double sqrt_up(double x) { return up(std::sqrt(x)); }
  double int_down(double x) { return std::floor(x); }
  double int_up(double x) { return std::ceil(x); }
  double cos_down(double x) { return std::max(-1.0, down(down(std::cos(x)))); }
  double cos_up(double x) { return std::min(1.0, up(up(std::cos(x)))); }
};

using I = boost::numeric::interval<
    double, boost::numeric::interval_lib::policies<OutwardRounding,
                                                   boost::numeric::interval_lib::checking_base<double>>>;

using BoostInterval = boost::numeric::interval<
    double, boost::numeric::interval_lib::policies<OutwardRounding,
                                                   boost::numeric::interval_lib::checking_base<double>>>;

// The product of two intervals (found by the enclosure's calls as sin and cos
// below are, ahead of Boost's template), the same bounds as Boost's: Boost
// picks the two products of its result by the factors' signs, nine cases of
// branches on the leaves' mixed signs (a fifth of the checker's time in perf,
// out of line). Rounding to nearest is monotone, so with finite bounds the smallest
// and largest of the four rounded products are the rounded extreme products
// Boost picks, moved outward alike (down and up send -0 and +0 to the same
// double). A factor of zeros only ([0, 0]) gives Boost's exact [0, 0]; a bound
// that is not finite (an empty interval's are NaN) goes to Boost's own product.
[[gnu::noinline]] BoostInterval boostProduct(const BoostInterval& x, const BoostInterval& y) {
  return boost::numeric::operator*(x, y);
}
[[maybe_unused, gnu::always_inline]] inline BoostInterval operator*(const BoostInterval& x,
                                                                 const BoostInterval& y) {
  const double xl = x.lower(), xu = x.upper(), yl = y.lower(), yu = y.upper();
  if (!(std::isfinite(xl) && std::isfinite(xu) && std::isfinite(yl) && std::isfinite(yu)))
    return boostProduct(x, y);
  if ((xl >= 0.0 && xu <= 0.0) || (yl >= 0.0 && yu <= 0.0)) return BoostInterval(0.0, 0.0);
  const double p1 = xl * yl, p2 = xl * yu, p3 = xu * yl, p4 = xu * yu;
  return BoostInterval(down(std::min(std::min(p1, p2), std::min(p3, p4))),
                       up(std::max(std::max(p1, p2), std::max(p3, p4))));
}

// sin and cos over an interval of the checker's type (found by the enclosure's
// calls through the rounding policy's namespace, ahead of Boost's templates):
// glibc's values at the two ends (at most 1 ulp off on x86-64) moved 2 ulps
// outward, and +-1 added wherever an extremum may lie in the interval: cos has
// them at k pi, sin at pi/2 + k pi, the value (-1)^k. An extremum within 1e-9
// rad of the interval counts, far beyond the rounding of (x -+ 1e-9) / pi near
// the joint angles (|x| < 1e6 here; otherwise, and for intervals 3 rad wide or
// more, Boost's own). Boost's reduction (fmod by an interval 2 pi, twice for
// angles in [pi, 2 pi), and sin as cos(x - pi/2)) was a third of the checker's
// time on the mean-value form's leaves (docs/verification.md, "Checking time").
BoostInterval endsAndExtrema(const BoostInterval& x, bool sine) {
  const double l = x.lower(), u = x.upper();
  if (!(std::abs(l) < 1e6 && std::abs(u) < 1e6 && u - l < 3.0))
    return sine ? boost::numeric::sin(x) : boost::numeric::cos(x);
  // A point (the affine form's centres) needs one call.
  const double fl = sine ? std::sin(l) : std::cos(l);
  const double fu = u == l ? fl : sine ? std::sin(u) : std::cos(u);
  double lo = down(down(std::min(fl, fu))), hi = up(up(std::max(fl, fu)));
  constexpr double kPi = 3.141592653589793;  // the double nearest pi (3.9e-17 relative below)
  const double phase = sine ? 0.5 : 0.0;
  const double first = std::ceil((l - 1e-9) / kPi - phase), last = std::floor((u + 1e-9) / kPi - phase);
  for (double k = first; k <= last; k += 1.0) {
    if (std::fmod(k, 2.0) == 0.0)
      hi = 1.0;
    else
      lo = -1.0;
  }
  return BoostInterval(std::max(-1.0, lo), std::min(1.0, hi));
}
[[maybe_unused]] BoostInterval sin(const BoostInterval& x) { return endsAndExtrema(x, true); }
[[maybe_unused]] BoostInterval cos(const BoostInterval& x) { return endsAndExtrema(x, false); }

}  // namespace

std::array<double, 2> checker::checkerSin(double lo, double hi) {
  const BoostInterval r = sin(BoostInterval(lo, hi));
  return {r.lower(), r.upper()};
}
std::array<double, 2> checker::checkerCos(double lo, double hi) {
  const BoostInterval r = cos(BoostInterval(lo, hi));
  return {r.lower(), r.upper()};
}

std::string certificateHeader(const LegParams& leg, const ControllerParams& controller,
                              const CertifyRegion& region, long leaves, double worst_bound,
                              bool rotation_symmetry, bool mirror_symmetry) {
  checker::json ctl = checker::controllerJson(controller);
  ctl["dt"] = controller.dt_s;
  checker::json r = {{"radius", region.radius_m},
                     {"sigma_min", region.sigma_min_m},
                     {"margin", region.margin},
                     {"exclude_clamped", region.exclude_clamped}};
  // A fixed target's claim keeps the first format's bytes (no new keys).
  const double error_min = region.error_min_m.value_or(0.0);
  if (region.target_speed_m_s > 0.0) r["target_speed"] = region.target_speed_m_s;
  if (region.target_speed_m_s > 0.0 || error_min > 0.0) r["error_min"] = error_min;
  checker::json header = {{"leg", checker::legJson(leg)},
                                {"controller", ctl},
                                {"region", r},
                                {"leaves", leaves},
                                {"worst_bound", worst_bound}};
  // Written only when used: other certificates keep the first format's bytes.
  if (rotation_symmetry) header["rotation_symmetry"] = true;
  if (mirror_symmetry) header["mirror_symmetry"] = true;
  return std::string(kCertificateMagic) + "\n" + header.dump() + "\n";
}

// Beside the checker, which validates the region a certificate states
// (the search validates its own with it too).
void validate(const CertifyRegion& region) {
  fields::validate(region, "");
  using R = CertifyRegion;
  if (region.error_min_m && !(*region.error_min_m < region.radius_m))
    throw ParamError(fields::keyOf(&R::error_min_m),
                     "a number below " + std::string(fields::keyOf(&R::radius_m)) + " = " +
                         formatNumber(region.radius_m) + " m",
                     formatNumber(*region.error_min_m));
  if (region.error_min_m && region.target_speed_m_s > 0.0 && !(*region.error_min_m > 0.0))
    throw ParamError(fields::keyOf(&R::error_min_m),
                     "a number > 0 with a moving target (the step's curvature leaves a moving "
                     "target behind near e = 0: docs/verification.md, \"A moving target\")",
                     formatNumber(*region.error_min_m));
}

CertificateCheck checkCertificate(const LegParams& leg, const ControllerParams& controller,
                                  const std::string& text, const CertificateCheckSettings& settings) {
  fields::validate(settings, "");
  const int jobs = settings.jobs > 0 ? settings.jobs
                                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return checker::checkCertificateWith<BoostInterval>(leg, controller, text, jobs, settings.batch);
}

}  // namespace quadtrack::verify
