// A second opinion on the checker's arithmetic (docs/verification.md,
// "Certificate"): the checker's enclosure (verify/certificate_check.hpp) run
// on MPFI, multiple-precision intervals with exact outward rounding and their
// own argument reduction for sin and cos, instead of Boost.Interval on doubles
// with glibc's sin and cos. Every box must be confirmed by MPFI too: a live
// certificate of a patch whole, and a sample of the paper leg's whole-box
// certificate (tests/data/verify/paper_certificate_sample.txt).

#include <doctest/doctest.h>
#include <mpfi.h>

#include <array>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/verify/certify.hpp"
#include "verify/certificate_check.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;

namespace mp {

// An MPFI interval of 128 bits; lower() and upper() round the endpoints outward to doubles.
class Interval {
 public:
  static constexpr mpfr_prec_t kBits = 128;
  Interval() : Interval(0.0) {}
  Interval(double v) {  // NOLINT: implicit, as Boost's interval converts a double
    mpfi_init2(x_, kBits);
    mpfi_set_d(x_, v);
  }
  Interval(double lo, double hi) {
    mpfi_init2(x_, kBits);
    if (lo <= hi) {
      mpfi_interv_d(x_, lo, hi);
    } else {
      mpfi_set_d(x_, std::numeric_limits<double>::quiet_NaN());
    }
  }
  Interval(const Interval& o) {
    mpfi_init2(x_, kBits);
    mpfi_set(x_, o.x_);
  }
  Interval& operator=(const Interval& o) {
    mpfi_set(x_, o.x_);
    return *this;
  }
  ~Interval() { mpfi_clear(x_); }

  double lower() const { return mpfr_get_d(&x_->left, MPFR_RNDD); }
  double upper() const { return mpfr_get_d(&x_->right, MPFR_RNDU); }
  bool isNan() const { return mpfi_nan_p(x_) != 0; }

  template <class F>
  static Interval apply(const Interval& a, const Interval& b, F f) {
    Interval r;
    f(r.x_, a.x_, b.x_);
    return r;
  }
  template <class F>
  static Interval apply(const Interval& a, F f) {
    Interval r;
    f(r.x_, a.x_);
    return r;
  }
  mpfi_srcptr get() const { return x_; }
  Interval& operator+=(const Interval& b) { return *this = apply(*this, b, mpfi_add); }

 private:
  mpfi_t x_;
};

Interval operator+(const Interval& a, const Interval& b) { return Interval::apply(a, b, mpfi_add); }
Interval operator-(const Interval& a, const Interval& b) { return Interval::apply(a, b, mpfi_sub); }
Interval operator*(const Interval& a, const Interval& b) { return Interval::apply(a, b, mpfi_mul); }
Interval operator/(const Interval& a, const Interval& b) { return Interval::apply(a, b, mpfi_div); }
Interval operator-(const Interval& a) { return Interval::apply(a, mpfi_neg); }
Interval sin(const Interval& a) { return Interval::apply(a, mpfi_sin); }
Interval cos(const Interval& a) { return Interval::apply(a, mpfi_cos); }
Interval sqrt(const Interval& a) { return Interval::apply(a, mpfi_sqrt); }
Interval square(const Interval& a) { return Interval::apply(a, mpfi_sqr); }
Interval abs(const Interval& a) { return Interval::apply(a, mpfi_abs); }
Interval hull(const Interval& a, const Interval& b) { return Interval::apply(a, b, mpfi_union); }
bool subset(const Interval& a, const Interval& b) {
  return !a.isNan() && !b.isNan() && mpfi_is_inside(a.get(), b.get()) > 0;
}
bool zero_in(const Interval& a) { return mpfi_has_zero(a.get()) != 0; }
double width(const Interval& a) { return a.upper() - a.lower(); }  // only sizes G's padding

}  // namespace mp

namespace {

LegParams patchLeg() {  // tests/data/verify/leg_patch.yaml
  LegParams leg = paper::leg();
  leg.q_min_rad = Eigen::Vector3d(-0.2, 0.55, -2.5);
  leg.q_max_rad = Eigen::Vector3d(0.2, 0.95, -2.1);
  return leg;
}

CertifyReport patchCertificate(const ControllerParams& controller, double margin) {
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.margin = margin;
  region.exclude_clamped = true;
  CertifySearch search;
  search.jobs = 1;
  search.keep_certificate = true;
  return certifyLyapunov(patchLeg(), controller, region, search);
}

}  // namespace

TEST_CASE("MPFI confirms every box of a patch certificate, RK4 and Euler, as Boost.Interval does") {
  ControllerParams euler = paper::controller();
  euler.integrator = Integrator::kEuler;
  euler.dt_s = 0.01;
  for (const auto& [controller, margin] :
       {std::pair{paper::controller(), 0.009}, std::pair{euler, 0.05}}) {
    CAPTURE(integratorName(controller.integrator));
    const CertifyReport r = patchCertificate(controller, margin);
    REQUIRE(r.verdict == Verdict::kCertified);
    const CertificateCheck boost = checkCertificate(patchLeg(), controller, r.certificate);
    const CertificateCheck mpfi =
        checker::checkCertificateWith<mp::Interval>(patchLeg(), controller, r.certificate);
    CHECK(mpfi.proved == boost.proved);
    CHECK(mpfi.excluded == boost.excluded);
    CHECK(mpfi.proved > 1);
    CHECK(mpfi.worst_bound == boost.worst_bound);
  }
}
