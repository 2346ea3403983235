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
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>

#include "quadtrack/paper/paper.hpp"
#include "quadtrack/verify/certify.hpp"
#include "verify/certificate_check.hpp"
#include "support/second_order_samples.hpp"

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

CertifyReport patchCertificate(const ControllerParams& controller, double margin,
                               double target_speed = 0.0, bool cancelling_form = true) {
  CertifyRegion region;
  region.target_speed_m_s = target_speed;
  if (target_speed > 0.0) region.error_min_m = 0.008;  // a wider annulus than the default: a small tree
  region.sigma_min_m = 0.01;
  region.margin = margin;
  region.exclude_clamped = true;
  CertifySearch search;
  search.jobs = 1;
  search.keep_certificate = true;
  search.cancelling_form = cancelling_form;
  return certifyLyapunov(patchLeg(), controller, region, search);
}

// Empty when MPFI confirms the leaf, else why not: the checker's own rule
// (checker::checkLeaf) on MPFI.
std::string confirm(const checker::Claim<mp::Interval>& claim, const checker::CertificateLeaf& leaf) {
  return checker::checkLeaf(claim, leaf);
}

struct Sample {
  LegParams leg;
  ControllerParams controller;
  CertifyRegion region;
  std::string sha256;
  std::vector<checker::CertificateLeaf> leaves;
};

// tests/data/verify/paper_certificate_sample.txt: comment lines, the
// certificate's two header lines, then "line face lo0 hi0 ... lo5 hi5 kind value".
Sample readSample(const std::string& path) {
  std::ifstream in(path);
  REQUIRE_MESSAGE(in.good(), path);
  Sample s;
  s.controller = paper::controller();
  std::string line;
  while (std::getline(in, line) && line.rfind("#", 0) == 0)
    if (line.rfind("# sha256 ", 0) == 0) s.sha256 = line.substr(9, 64);
  REQUIRE(line == kCertificateMagic);
  REQUIRE(std::getline(in, line));
  const checker::json header = checker::json::parse(line);
  // The sample is of the paper leg's certificate (examples/config/paper_leg.yaml,
  // whose limits are the paper's rounded to 1.5708 and 3.1416 rad): the paper's
  // lengths and offsets, the file's limits, the paper's controller.
  s.leg = paper::leg();
  for (int i = 0; i < 3; ++i) {
    s.leg.q_min_rad(i) = header.at("leg").at("joint_limits").at(i).at(0).get<double>();
    s.leg.q_max_rad(i) = header.at("leg").at("joint_limits").at(i).at(1).get<double>();
  }
  CHECK(header.at("leg") == checker::legJson(s.leg));
  checker::json ctl = header.at("controller");
  s.controller.dt_s = ctl.at("dt").get<double>();
  ctl.erase("dt");
  CHECK(ctl == checker::controllerJson(paper::controller()));
  const checker::json& r = header.at("region");
  s.region.radius_m = r.at("radius").get<double>();
  s.region.sigma_min_m = r.at("sigma_min").get<double>();
  s.region.margin = r.at("margin").get<double>();
  s.region.exclude_clamped = r.at("exclude_clamped").get<bool>();
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    checker::CertificateLeaf leaf;  // u = [0, 0]: this certificate's target is fixed
    std::string kind, value;
    fields >> leaf.line >> leaf.face;
    for (int d = 0; d < 6; ++d) fields >> leaf.lo[static_cast<std::size_t>(d)] >> leaf.hi[static_cast<std::size_t>(d)];
    fields >> kind >> value;
    REQUIRE_MESSAGE(!fields.fail(), line);
    REQUIRE_MESSAGE((kind == "p" || kind == "x"), line);
    if (kind == "p") {
      leaf.stated = checker::Leaf::kProved;
      leaf.bound = std::stod(value);
    } else {
      leaf.stated = value == "sigma" ? checker::Leaf::kSigma
                    : value == "ball" ? checker::Leaf::kBall
                                      : checker::Leaf::kClamped;
      REQUIRE_MESSAGE(value == checker::exclusionName(leaf.stated), line);
    }
    s.leaves.push_back(leaf);
  }
  return s;
}

// Certifies the region, walks the certificate's tree as the checker does (the
// boxes rebuilt from the splits) and re-checks on MPFI the first 20 proved
// leaves that the mean-value and direct forms do not prove: the affine form's.
void recheckAffineLeaves(const LegParams& leg, const ControllerParams& ctl, const CertifyRegion& region) {
  CertifySearch search;
  search.jobs = 1;
  search.keep_certificate = true;
  search.cancelling_form = false;  // the tree whose leaves need the affine form
  const CertifyReport r = certifyLyapunov(leg, ctl, region, search);
  REQUIRE(r.verdict == Verdict::kCertified);
  const checker::Claim<mp::Interval> claim = checker::makeClaim<mp::Interval>(leg, ctl, region);
  const checker::CertificateClaim header = checker::readClaim(leg, ctl, r.certificate);
  constexpr int kAffineLeaves = 20;
  int affine_only = 0, leaves = 0;
  checker::walkTree(leg, header, r.certificate, [&](const checker::CertificateLeaf& leaf) {
    if (affine_only >= kAffineLeaves) return;
    ++leaves;
    if (leaf.stated != checker::Leaf::kProved) return;
    const checker::LeafCheck without =
        checker::enclose(claim, leaf.lo, leaf.hi, leaf.face, leaf.bound, false, std::nullopt, false);
    if (without.leaf == checker::Leaf::kProved && without.bound <= leaf.bound + 1e-9) return;
    ++affine_only;
    CHECK(confirm(claim, leaf) == "");
  });
  MESSAGE(affine_only << " affine leaves re-checked among the first " << leaves);
  CHECK(affine_only == kAffineLeaves);
}

}  // namespace

TEST_CASE("MPFI confirms every box of a patch certificate, RK4 and Euler, as Boost.Interval does") {
  ControllerParams euler = paper::controller();
  euler.integrator = Integrator::kEuler;
  euler.dt_s = 0.01;
  for (const std::pair<ControllerParams, double>& c :
       {std::pair{paper::controller(), 0.009}, std::pair{euler, 0.05}}) {
    // Not a structured binding: clang's CAPTURE lambdas cannot capture one.
    const ControllerParams& controller = c.first;
    const double margin = c.second;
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

TEST_CASE("MPFI confirms every box of a moving target's patch certificate") {
  // With RK4's cancelling form (the patch's six roots) and without it (the
  // other forms' tree).
  for (const bool cancelling : {true, false}) {
    const CertifyReport r = patchCertificate(paper::controller(), 0.0, 0.1, cancelling);
    REQUIRE(r.verdict == Verdict::kCertified);
    const CertificateCheck boost = checkCertificate(patchLeg(), paper::controller(), r.certificate);
    const CertificateCheck mpfi =
        checker::checkCertificateWith<mp::Interval>(patchLeg(), paper::controller(), r.certificate);
    CHECK(mpfi.region.target_speed_m_s == 0.1);
    CHECK(mpfi.proved == boost.proved);
    CHECK(mpfi.excluded == boost.excluded);
    CHECK(mpfi.proved > 1);
    CHECK(mpfi.worst_bound == boost.worst_bound);
  }
}

TEST_CASE("MPFI confirms a sample of the paper leg's whole-box certificate") {
  const Sample s = readSample(QUADTRACK_TEST_DATA_DIR "/verify/paper_certificate_sample.txt");
  CHECK(s.sha256.size() == 64);
  const checker::Claim<mp::Interval> claim =
      checker::makeClaim<mp::Interval>(s.leg, s.controller, s.region);
  std::map<std::string, int> kinds;
  for (const checker::CertificateLeaf& leaf : s.leaves) {
    CAPTURE(leaf.line);
    CHECK(confirm(claim, leaf) == "");
    ++kinds[leaf.stated == checker::Leaf::kProved ? "proved" : checker::exclusionName(leaf.stated)];
  }
  // Not a vacuous sample: proved leaves and the certificate's exclusions (at
  // 1 ms no box of the paper's region is wholly clamped or outside the ball).
  CHECK(kinds["proved"] >= 300);
  CHECK(kinds["sigma"] >= 30);
}

TEST_CASE("MPFI does not confirm a box the certificate's claim does not hold on") {
  const Sample s = readSample(QUADTRACK_TEST_DATA_DIR "/verify/paper_certificate_sample.txt");
  const checker::Claim<mp::Interval> claim =
      checker::makeClaim<mp::Interval>(s.leg, s.controller, s.region);
  int tampered = 0;
  for (const checker::CertificateLeaf& leaf : s.leaves) {
    if (leaf.stated != checker::Leaf::kProved || tampered >= 20) continue;
    // A leaf with no state in the region takes any bound: only the others.
    if (checker::enclose(claim, leaf.lo, leaf.hi, leaf.face).leaf != checker::Leaf::kProved) continue;
    ++tampered;
    checker::CertificateLeaf lower = leaf;  // a bound below what the box allows
    lower.bound = 0.98;
    CHECK(confirm(claim, lower).find("is below the enclosure's") != std::string::npos);
    checker::CertificateLeaf wide = leaf;  // the box stretched over the whole error range and joint 3
    wide.lo[5] = 0.0;
    wide.hi[5] = s.region.radius_m;
    wide.lo[2] = s.leg.q_min_rad(2);
    wide.hi[2] = s.leg.q_max_rad(2);
    CHECK(confirm(claim, wide) != "");
    checker::CertificateLeaf excluded = leaf;  // a proved box claimed outside the region
    excluded.stated = checker::Leaf::kSigma;
    CHECK(confirm(claim, excluded) != "");
  }
  CHECK(tampered == 20);
}

TEST_CASE("MPFI confirms the leaves that only RK4's cancelling form proves") {
  // The patch around home at dt = 0.04 s with the rotation symmetry
  // (certify_test.cpp's cancelling case): each proved leaf that the other
  // forms without the affine one do not prove is re-checked on MPFI.
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.dt_s = 0.04;
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  CertifySearch search;
  search.jobs = 1;
  search.keep_certificate = true;
  search.rotation_symmetry = true;
  const CertifyReport r = certifyLyapunov(leg, ctl, region, search);
  REQUIRE(r.verdict == Verdict::kCertified);
  const checker::Claim<mp::Interval> claim = checker::makeClaim<mp::Interval>(leg, ctl, region);
  checker::Claim<mp::Interval> held = claim;
  held.symmetric = true;
  const checker::CertificateClaim header = checker::readClaim(leg, ctl, r.certificate);
  constexpr int kCancellingLeaves = 20;
  int only = 0;
  checker::walkTree(leg, header, r.certificate, [&](const checker::CertificateLeaf& leaf) {
    if (only >= kCancellingLeaves || leaf.stated != checker::Leaf::kProved) return;
    const checker::LeafCheck without =
        checker::enclose(held, leaf.lo, leaf.hi, leaf.face, leaf.bound, false, std::nullopt, false);
    if (without.leaf == checker::Leaf::kProved && without.bound <= leaf.bound + 1e-9) return;
    ++only;
    const checker::LeafCheck with = checker::enclose(held, leaf.lo, leaf.hi, leaf.face, leaf.bound, false);
    CHECK(with.leaf == checker::Leaf::kProved);
    CHECK(with.bound <= leaf.bound + 1e-9);
  });
  CHECK(only == kCancellingLeaves);
}

TEST_CASE("MPFI confirms the leaves that only the affine form proves") {
  // The certificate of a small patch at dt = 0.09 s (certify_test.cpp's
  // affine case): its tree rebuilt from the splits, and each proved leaf that
  // the mean-value and direct forms do not prove re-checked on MPFI with the
  // affine form.
  LegParams leg = paper::leg();
  leg.q_min_rad = leg.home_rad - Eigen::Vector3d::Constant(0.01);
  leg.q_max_rad = leg.home_rad + Eigen::Vector3d::Constant(0.01);
  ControllerParams ctl = paper::controller();
  ctl.dt_s = 0.09;
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  recheckAffineLeaves(leg, ctl, region);
}

TEST_CASE("MPFI confirms the affine leaves of an explicit Euler tree whose trial bisections used the affine form") {
  // A +-0.2 rad patch around home with explicit Euler at dt = 0.1 s: the
  // search scores the trial bisections of these steps with the affine form
  // (docs/verification.md, "The affine form"), so many leaves are its.
  LegParams leg = paper::leg();
  leg.q_min_rad = leg.home_rad - Eigen::Vector3d::Constant(0.2);
  leg.q_max_rad = leg.home_rad + Eigen::Vector3d::Constant(0.2);
  ControllerParams ctl = paper::controller();
  ctl.integrator = Integrator::kEuler;
  ctl.dt_s = 0.1;
  CertifyRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  recheckAffineLeaves(leg, ctl, region);
}

TEST_CASE("MPFI confirms the leaves that only the affine form of the damped law proves") {
  // certify_test.cpp's damped patch (sigma_min(J) in [0.002, 0.005) on the
  // whole patch, every stage damped): each proved leaf that the mean-value and
  // direct forms do not prove is re-checked on MPFI, whose sqrt and positive
  // part the damped form uses.
  LegParams leg = paper::leg();
  leg.q_min_rad = Eigen::Vector3d(-0.01, -0.37, -0.115);
  leg.q_max_rad = Eigen::Vector3d(0.01, -0.33, -0.095);
  leg.home_rad = Eigen::Vector3d(0.0, -0.35, -0.105);
  const ControllerParams ctl = paper::controller();
  CertifyRegion region;
  region.sigma_min_m = 0.002;
  region.exclude_clamped = true;
  recheckAffineLeaves(leg, ctl, region);
}

TEST_CASE("the checker's second-order form contains the exact value of every operation at sampled points of its box") {
  // SecondAff (the damped law's form): x0 + sum x_i e_i + sum_{1 <= i <= j} x_ij e_i e_j
  // must hold the exact value (long double) at every sampled point; symbol 0
  // (z here) stays first order, symbols 1 and 2 keep their products.
  using A = checker::SecondAff<mp::Interval>;
  const auto variable = [](double lo, double hi, int i) {
    A a(0.5 * lo + 0.5 * hi);
    a.x[static_cast<std::size_t>(i)] = checker::stepUp(std::max(hi - a.x0, a.x0 - lo));
    return a;
  };
  const int compared = quadtrack::testing::sampleSecondOrderBoxes(9, [&](const quadtrack::testing::SecondOrderBox& b) {
    const A x = variable(b.x_lo, b.x_hi, 1), y = variable(b.y_lo, b.y_hi, 2), z = variable(b.z_lo, b.z_hi, 0);
    const A third(mp::Interval(1.0) / mp::Interval(3.0));
    const std::array<A, 10> forms = {x * y,         x / y,               sin(x * y) * z, cos(x - y),
                                     sinc(x),       square(x) - 2.0 * y, sqrt(y),        positivePart(x - 0.1 * y),
                                     third * x + y, (x + z) * (y - z)};
    return [=](long double X, long double Y, long double Z, const std::array<long double, 10>& exact) {
      const long double e[6] = {(Z - z.x0) / z.x[0], (X - x.x0) / x.x[1], (Y - y.x0) / y.x[2], 0, 0, 0};
      for (std::size_t k = 0; k < forms.size(); ++k) {
        const A& f = forms[k];
        long double at = f.x0;
        for (int i = 0; i < 6; ++i) at += f.x[static_cast<std::size_t>(i)] * e[i];
        for (int i = 1, q = 0; i < 6; ++i)
          for (int j = i; j < 6; ++j, ++q) at += f.xx[static_cast<std::size_t>(q)] * e[i] * e[j];
        CHECK(std::abs(at - exact[k]) <= f.err + 1e-15L * (1.0L + std::abs(exact[k])));
        CHECK(f.range().lower() <= static_cast<double>(exact[k]) + 1e-15);
        CHECK(f.range().upper() >= static_cast<double>(exact[k]) - 1e-15);
      }
    };
  });
  CHECK(compared == 2000);
  // The product of two symbols is kept: x y's e_1 e_2 coefficient (pair 1 of the row
  // of symbol 1) is x_1 y_2, with only rounding in err.
  const A x = variable(0.5, 1.5, 1), y = variable(1.0, 3.0, 2);
  CHECK((x * y).xx[1] == x.x[1] * y.x[2]);
  CHECK((x * y).err < 1e-12);
}

TEST_CASE("the checker's affine form contains the exact value of every operation at sampled points of its box") {
  // Its centre and coefficients are doubles whose rounding errors go to err
  // (certificate_check.hpp): every form, evaluated at a point's symbols, must
  // contain the exact value (long double reference), on MPFI's values of the
  // functions at the centres.
  using A = checker::Aff<mp::Interval>;
  const auto variable = [](double lo, double hi, int i) {
    A a(0.5 * lo + 0.5 * hi);
    a.x[static_cast<std::size_t>(i)] = checker::stepUp(std::max(hi - a.x0, a.x0 - lo));
    return a;
  };
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  constexpr int kBoxes = 200, kPoints = 10;
  int compared = 0;
  for (int b = 0; b < kBoxes; ++b) {
    const double x_lo = 6.0 * unit(rng) - 3.0;
    const double y_lo = 0.5 + 2.0 * unit(rng);
    const double x_hi = x_lo + (b % 2 == 0 ? 0.5 : 1e-6) * unit(rng);
    const double y_hi = y_lo + 0.3 * unit(rng);
    const A x = variable(x_lo, x_hi, 0), y = variable(y_lo, y_hi, 1);
    const A third(mp::Interval(1.0) / mp::Interval(3.0));  // an interval constant
    const std::array<A, 9> forms = {x * y, x / y, sin(x * y), cos(x - y), sinc(x), square(x) - 2.0 * y,
                                    sqrt(y), positivePart(x - 0.1 * y), third * x + y};
    for (int p = 0; p < kPoints; ++p) {
      const double xv = x_lo + (x_hi - x_lo) * unit(rng);
      const double yv = y_lo + (y_hi - y_lo) * unit(rng);
      const long double ex = (static_cast<long double>(xv) - x.x0) / x.x[0];
      const long double ey = (static_cast<long double>(yv) - y.x0) / y.x[1];
      REQUIRE(std::abs(ex) <= 1.0L);
      REQUIRE(std::abs(ey) <= 1.0L);
      const long double X = xv, Y = yv;
      const std::array<long double, 9> exact = {X * Y, X / Y, std::sin(X * Y), std::cos(X - Y),
                                                X == 0 ? 1.0L : std::sin(X) / X, X * X - 2 * Y,
                                                std::sqrt(Y), std::max(0.0L, X - 0.1L * Y), X / 3 + Y};
      for (std::size_t k = 0; k < forms.size(); ++k) {
        const A& f = forms[k];
        const long double at = f.x0 + f.x[0] * ex + f.x[1] * ey;
        // The long double reference's own error, far below the forms' widths.
        const long double slack = 1e-15L * (1.0L + std::abs(exact[k]));
        CHECK(std::abs(at - exact[k]) <= f.err + slack);
        CHECK(f.range().lower() <= static_cast<double>(exact[k]) + 1e-15);
        CHECK(f.range().upper() >= static_cast<double>(exact[k]) - 1e-15);
      }
      ++compared;
    }
  }
  CHECK(compared == kBoxes * kPoints);
  // A narrow box's forms are tight: second order in the width plus a few ulps.
  const A x = variable(0.7, 0.7 + 1e-6, 0), y = variable(1.1, 1.1 + 1e-6, 1);
  CHECK(sin(x * y).err < 1e-11);
  CHECK(sinc(x).err < 1e-11);
  CHECK((x / y).err < 1e-11);
  CHECK(sqrt(y).err < 1e-11);
  // A constant stays exact: no symbol, no error.
  const A two(mp::Interval(2.0));
  CHECK(two.err == 0.0);
  CHECK((two * x).x[0] == 2.0 * x.x[0]);
}
