// certifyLyapunov and its certificate: certified where the decrease holds,
// refuted with a concrete state where it does not, unknown when the budget
// runs out; a certificate re-checks, and any tampering fails the check.

#include "quadtrack/verify/certify.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <optional>
#include <random>
#include <sstream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/random.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/walk/default_robot.hpp"
#include "quadtrack/walk/walk.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;
using Eigen::Vector3d;

namespace {
constexpr int kSampledStates = 20000;
constexpr double kAffinePatchHalfWidth_rad = 0.01;
constexpr double kAffinePatchDt_s = 0.09;

// The paper's leg on a patch of joint space around home (tests/data/verify/leg_patch.yaml).
LegParams patchLeg() {
  LegParams leg = paper::leg();
  leg.q_min_rad = Vector3d(-0.2, 0.55, -2.5);
  leg.q_max_rad = Vector3d(0.2, 0.95, -2.1);
  return leg;
}

CertifyRegion patchRegion(double margin) {
  CertifyRegion r;
  r.radius_m = 0.02;
  r.sigma_min_m = 0.01;
  r.margin = margin;
  r.exclude_clamped = true;
  return r;
}

CertifySearch fastSearch() {
  CertifySearch s;
  s.max_boxes = 200000;
  s.time_limit_s = 120.0;
  s.jobs = 1;
  s.keep_certificate = true;
  return s;
}

// For the tests of the tree's mechanics (budgets, subtrees, tampering, hints,
// symmetries): without RK4's cancelling form, which proves the patch's six
// roots at once (docs/verification.md, "The cancelling form").
CertifySearch treeSearch() {
  CertifySearch s = fastSearch();
  s.cancelling_form = false;
  return s;
}

std::string replaceLine(const std::string& text, int line, const std::string& by) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string l;
  for (int n = 1; std::getline(in, l); ++n) out << (n == line ? by : l) << "\n";
  return out.str();
}

// The text with the first `from` replaced by `to` (which must be there).
std::string replaceFirst(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE_MESSAGE(at != std::string::npos, from);
  return text.replace(at, from.size(), to);
}

// The line number of the tree's first node of this kind ('s' a split, 'p' a
// proved leaf, 'x' an excluded one).
int firstNode(const std::string& certificate, char kind) {
  std::istringstream in(certificate);
  std::string l;
  for (int n = 1; std::getline(in, l); ++n)
    if (n > 2 && !l.empty() && l[0] == kind) return n;
  FAIL("no node '" << kind << "' in the certificate");
  return 0;
}

// The checker accepts the report's certificate with the search's counts and worst bound.
CertificateCheck recheck(const LegParams& leg, const ControllerParams& ctl, const CertifyReport& r) {
  const CertificateCheck check = checkCertificate(leg, ctl, r.certificate);
  CHECK(check.proved == r.proved);
  CHECK(check.excluded == r.excluded);
  CHECK(check.worst_bound == r.worst_proved_bound);
  return check;
}

// The checker rejects the text with a message holding `what`, at line `line`
// when one is given; on 1 thread and on 2 threads checking batches of 5 leaves
// (the report does not depend on how the leaves are checked).
void checkFails(const LegParams& leg, const ControllerParams& ctl, const std::string& text,
                const std::string& what, int line = -1) {
  CertificateCheckSettings two;
  two.jobs = 2;
  two.batch = 5;
  for (const CertificateCheckSettings& settings : {CertificateCheckSettings{}, two}) {
    CAPTURE(settings.jobs);
    try {
      checkCertificate(leg, ctl, text, settings);
      FAIL("accepted: " << what);
    } catch (const CertificateError& e) {
      CHECK_MESSAGE(std::string(e.what()).find(what) != std::string::npos, e.what());
      if (line >= 0) CHECK(e.line() == line);
    }
  }
}
}  // namespace

TEST_CASE("a patch of the paper leg is certified, and no sampled state exceeds the proved bound") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.009), fastSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  CHECK(r.proved > 1);  // the margin forces bisection
  CHECK(r.undecided == 0);
  CHECK(r.proved_volume_fraction == doctest::Approx(1.0));
  CHECK(r.worst_proved_bound < 1.0 - 0.009);
  CHECK(!r.counterexample);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst = 0.0;
  for (int k = 0; k < kSampledStates; ++k) {
    Vector3d q;
    for (int i = 0; i < 3; ++i) q(i) = leg.q_min_rad(i) + (leg.q_max_rad(i) - leg.q_min_rad(i)) * unit(rng);
    const Vector3d e = 2 * drawVector<3>(unit, rng) - Vector3d::Ones();
    if (e.norm() > 1.0 || e.norm() < 1e-3) continue;
    const LyapunovState s = evaluateState(leg, ctl, q, footPosition(leg, q) + 0.02 * e);
    if (s.clamped || s.sigma_min_m < 0.01) continue;
    worst = std::max(worst, s.ratio);
  }
  CHECK(worst > 0.98);  // the samples did exercise the step
  CHECK(worst <= r.worst_proved_bound);
}

TEST_CASE("explicit Euler with dt lambda_max(K) > 2 is refuted with a state the falsifier rejects") {
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.integrator = Integrator::kEuler;
  ctl.dt_s = 0.5;  // 0.5 * 5 = 2.5
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.0), fastSearch());
  REQUIRE(r.verdict == Verdict::kRefuted);
  REQUIRE(r.counterexample);
  const LyapunovState& s = r.counterexample->state;
  CHECK(s.ratio > 1.0);
  CHECK(r.counterexample->ratio_lower_bound > 1.0);  // the enclosure confirms it
  const LyapunovState again = evaluateState(leg, ctl, s.q_rad, s.p_d_H);
  CHECK(again.ratio == s.ratio);
  CHECK(again.ratio >= 1.0);  // the falsifier's test of a violation
  CHECK(r.certificate.empty());
}

TEST_CASE("dt well above the falsifier's largest dt is refuted, the certified max dt is below it") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  LyapunovSearch falsifier;
  falsifier.samples = 2000;
  falsifier.starts = 4;
  falsifier.max_evaluations = 300;
  LyapunovRegion fregion;
  fregion.radius_m = 0.02;
  fregion.sigma_min_m = 0.01;
  fregion.exclude_clamped = true;
  const MaxDtResult f = findMaxDt(leg, ctl, fregion, falsifier);
  REQUIRE(f.max_dt_s);
  ControllerParams big = ctl;
  big.dt_s = 2.0 * *f.max_dt_s;
  const CertifyReport r = certifyLyapunov(leg, big, patchRegion(0.0), fastSearch());
  REQUIRE(r.verdict == Verdict::kRefuted);
  CHECK(evaluateState(leg, big, r.counterexample->state.q_rad, r.counterexample->state.p_d_H).ratio >= 1.0);

  // A budget of 4000 boxes a run from dt = 8 ms: a certified max dt in a few
  // seconds (the runs above it spend the whole budget), still below the falsifier's.
  CertifySearch quick = fastSearch();
  quick.max_boxes = 4000;
  ControllerParams from = ctl;
  from.dt_s = 0.008;
  const CertifiedMaxDt m = findMaxCertifiedDt(leg, from, patchRegion(0.0), quick, falsifier);
  REQUIRE(m.certified_max_dt_s);
  REQUIRE(m.falsified_max_dt_s);
  CHECK(*m.certified_max_dt_s <= *m.falsified_max_dt_s * (1.0 + 1e-3));
  ControllerParams at = ctl;
  at.dt_s = *m.certified_max_dt_s;
  CHECK(certifyLyapunov(leg, at, patchRegion(0.0), quick).verdict == Verdict::kCertified);
}

TEST_CASE("a budget that runs out gives unknown with the proved fraction and the undecided boxes") {
  CertifySearch tiny = treeSearch();
  tiny.max_boxes = 30;
  const CertifyReport r = certifyLyapunov(patchLeg(), paper::controller(), patchRegion(0.0099), tiny);
  CHECK(r.verdict == Verdict::kUnknown);
  CHECK(r.total == 30);
  CHECK(r.undecided > 0);
  CHECK(r.undecided_by_reason[verify::UndecidedReason::kBudget] > 0);
  CHECK(!r.undecided_boxes.empty());
  CHECK(r.proved_volume_fraction < 1.0);
  CHECK(r.certificate.empty());
}

TEST_CASE("the box tree does not depend on the number of threads") {
  CertifySearch one = fastSearch(), two = fastSearch();
  two.jobs = 2;
  const CertifyReport a = certifyLyapunov(patchLeg(), paper::controller(), patchRegion(0.0095), one);
  const CertifyReport b = certifyLyapunov(patchLeg(), paper::controller(), patchRegion(0.0095), two);
  CHECK(a.verdict == Verdict::kCertified);
  CHECK(a.total == b.total);
  CHECK(a.worst_proved_bound == b.worst_proved_bound);
  CHECK(a.certificate == b.certificate);
}

TEST_CASE("the frontier's subtrees make the tree of one depth-first search from the roots") {
  // frontier 1: the six roots are the subtrees, each searched depth first (the
  // search of one process before the frontier); 256: the default, the boxes
  // pending after a breadth-first start (dealt over the MPI ranks); 100000: the
  // breadth-first start runs until its cap of boxes.
  const CertifyRegion region = patchRegion(0.0097);
  std::vector<CertifyReport> reports;
  for (const int frontier : {1, 256, 100000}) {
    CertifySearch s = treeSearch();
    s.frontier = frontier;
    s.jobs = frontier == 256 ? 2 : 1;
    reports.push_back(certifyLyapunov(patchLeg(), paper::controller(), region, s));
  }
  const CertifyReport& one = reports.front();
  REQUIRE(one.verdict == Verdict::kCertified);
  CHECK(one.total > 2048);  // more than the breadth-first start encloses
  for (const CertifyReport& r : reports) {
    CHECK(r.verdict == Verdict::kCertified);
    CHECK(r.total == one.total);
    CHECK(r.proved == one.proved);
    CHECK(r.excluded == one.excluded);
    CHECK(r.worst_proved_bound == one.worst_proved_bound);
    CHECK(r.proved_volume_fraction == one.proved_volume_fraction);
    CHECK(r.certificate == one.certificate);
  }
  CHECK(checkCertificate(patchLeg(), paper::controller(), reports[1].certificate).proved == one.proved);
}

TEST_CASE("the box budget is global over the subtrees: exactly the tree's boxes certify, one fewer does not") {
  const CertifyRegion region = patchRegion(0.0097);
  const long needed = certifyLyapunov(patchLeg(), paper::controller(), region, fastSearch()).total;
  for (const int frontier : {1, 256}) {
    CertifySearch s = fastSearch();
    s.frontier = frontier;
    s.max_boxes = needed;
    CHECK(certifyLyapunov(patchLeg(), paper::controller(), region, s).verdict == Verdict::kCertified);
    s.max_boxes = needed - 1;
    const CertifyReport r = certifyLyapunov(patchLeg(), paper::controller(), region, s);
    CHECK(r.verdict == Verdict::kUnknown);
    CHECK(r.total == needed - 1);
    CHECK(r.undecided == r.undecided_by_reason[verify::UndecidedReason::kBudget]);  // budget only
    CHECK(r.undecided >= 1);
    CHECK(r.proved_volume_fraction < 1.0);
  }
}

TEST_CASE("a certificate re-checks, and a tampered one fails naming the line") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.009), treeSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  const CertificateCheck ok = recheck(leg, ctl, r);
  CHECK(ok.region.margin == 0.009);
  CertificateCheckSettings two;  // 2 threads, batches of 5 leaves: the same report
  two.jobs = 2;
  two.batch = 5;
  const CertificateCheck parallel = checkCertificate(leg, ctl, r.certificate, two);
  CHECK(parallel.proved == ok.proved);
  CHECK(parallel.excluded == ok.excluded);
  CHECK(parallel.worst_bound == ok.worst_bound);
  two.jobs = 257;
  CHECK_THROWS_WITH_AS(checkCertificate(leg, ctl, r.certificate, two), doctest::Contains("jobs"), ParamError);

  const int split_line = firstNode(r.certificate, 's'), leaf_line = firstNode(r.certificate, 'p');
  const auto fails = [&](const std::string& text, const std::string& what, int line = -1) {
    checkFails(leg, ctl, text, what, line);
  };
  fails(replaceLine(r.certificate, leaf_line, "p 0.5"), "below the enclosure", leaf_line);
  fails(replaceLine(r.certificate, leaf_line, "p 1.5"), "not below 1 - margin", leaf_line);
  fails(replaceLine(r.certificate, split_line, "p 0.99"), "");  // a subtree becomes one leaf
  fails(replaceLine(r.certificate, split_line, "s 9"), "split coordinate", split_line);
  fails(replaceLine(r.certificate, leaf_line, "x sigma"), "not outside the region", leaf_line);
  // A failing leaf is reported before a malformed line after it, however the
  // leaves are batched.
  const int last_line = static_cast<int>(std::count(r.certificate.begin(), r.certificate.end(), '\n'));
  REQUIRE(last_line > leaf_line + 10);
  fails(replaceLine(replaceLine(r.certificate, leaf_line, "p 0.5"), last_line, "q 1"), "below the enclosure",
        leaf_line);
  fails(replaceLine(r.certificate, last_line, "q 1"), "expected 's', 'p' or 'x'", last_line);
  fails(r.certificate + "p 0.9\n", "lines after the last box", last_line + 1);
  fails(r.certificate.substr(0, r.certificate.rfind('p')), "ends before every box");
  fails(replaceFirst(r.certificate, "\"margin\":0.009", "\"margin\":0.012"), "");
  fails("not a certificate\n", "first line", 1);
  const std::string leaves_key = "\"leaves\":" + std::to_string(r.proved + r.excluded);
  REQUIRE(r.certificate.find(leaves_key) != std::string::npos);
  for (const char* leaves : {"1e300", "-3", "2.5", "\"7\""})
    fails(replaceFirst(r.certificate, leaves_key, std::string("\"leaves\":") + leaves), "leaves: expected a count", 2);

  ControllerParams other = ctl;
  other.K(2, 2) = 6.0;
  try {
    checkCertificate(leg, other, r.certificate);
    FAIL("accepted for another K");
  } catch (const CertificateError& e) {
    CHECK(std::string(e.what()).find("another controller: controller.K") != std::string::npos);
  }
  LegParams longer = leg;
  longer.a_m(2) = 0.11;
  CHECK_THROWS_WITH_AS(checkCertificate(longer, ctl, r.certificate),
                       doctest::Contains("another leg: leg.a"), CertificateError);
}

TEST_CASE("bad certify inputs name the field") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  CertifyRegion region = patchRegion(0.0);
  region.radius_m = 0.0;
  CHECK_THROWS_WITH(certifyLyapunov(leg, ctl, region, fastSearch()), doctest::Contains("key 'radius'"));
  region = patchRegion(1.0);
  CHECK_THROWS_WITH(certifyLyapunov(leg, ctl, region, fastSearch()), doctest::Contains("margin"));
  region = patchRegion(-0.1);
  CHECK_THROWS_WITH(certifyLyapunov(leg, ctl, region, fastSearch()), doctest::Contains("margin"));
  region = patchRegion(0.0);
  region.sigma_min_m = 0.5;  // above every sigma of the joint box
  CHECK_THROWS_WITH(certifyLyapunov(leg, ctl, region, fastSearch()),
                    doctest::Contains("the region is empty"));
  CertifySearch s = fastSearch();
  s.max_boxes = 0;
  CHECK_THROWS_WITH(certifyLyapunov(leg, ctl, patchRegion(0.0), s), doctest::Contains("max_boxes"));
  s = fastSearch();
  s.frontier = 0;
  CHECK_THROWS_WITH(certifyLyapunov(leg, ctl, patchRegion(0.0), s), doctest::Contains("frontier"));
}

namespace {
// +-0.01 rad around home, and the paper's controller at dt = 0.09 s.
LegParams largeStepLeg() {
  LegParams leg = paper::leg();
  leg.q_min_rad = leg.home_rad - Vector3d::Constant(kAffinePatchHalfWidth_rad);
  leg.q_max_rad = leg.home_rad + Vector3d::Constant(kAffinePatchHalfWidth_rad);
  return leg;
}
ControllerParams largeStepController() {
  ControllerParams ctl = paper::controller();
  ctl.dt_s = kAffinePatchDt_s;
  return ctl;
}
}  // namespace

TEST_CASE("a patch at a large step is certified with the affine form, and the checker re-checks it") {
  // +-0.01 rad around home at dt = 0.09 s: the RK4 stages move the joints by
  // up to a few tenths of a radian, and the leaves are proved by the affine
  // form (certificate_mpfi_test.cpp re-checks them on MPFI; without the form
  // the tree is 7792 boxes instead of 4132, BM_Certify_large_step).
  const LegParams leg = largeStepLeg();
  const ControllerParams ctl = largeStepController();
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.0), fastSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  const CertificateCheck check = checkCertificate(leg, ctl, r.certificate);
  CHECK(check.proved == r.proved);
  CHECK(check.worst_bound == r.worst_proved_bound);
  // A leaf bound lowered below what the affine form gives is refused.
  const int leaf_line = firstNode(r.certificate, 'p');
  checkFails(leg, ctl, replaceLine(r.certificate, leaf_line, "p 0.01"), "below the enclosure", leaf_line);
}

TEST_CASE("RK4's cancelling form: a patch certified in fewer boxes re-checks and a lowered bound fails") {
  // The patch around home at dt = 0.04 s with the rotation symmetry: the
  // cancelling form proves most leaves (678 boxes instead of 3 442 without it).
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.dt_s = 0.04;
  CertifySearch search = fastSearch();
  search.rotation_symmetry = true;
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.0), search);
  search.cancelling_form = false;
  const CertifyReport before = certifyLyapunov(leg, ctl, patchRegion(0.0), search);
  REQUIRE(r.verdict == Verdict::kCertified);
  REQUIRE(before.verdict == Verdict::kCertified);
  CHECK(2 * r.total < before.total);
  MESSAGE("patch at dt = 0.04 s: " << r.total << " boxes with the cancelling form, " << before.total << " without");
  recheck(leg, ctl, r);
  const int leaf_line = firstNode(r.certificate, 'p');
  checkFails(leg, ctl, replaceLine(r.certificate, leaf_line, "p 0.5 m"), "below the enclosure", leaf_line);
  // The same tree does not prove a longer step.
  ControllerParams longer = ctl;
  longer.dt_s = 0.08;
  checkFails(leg, longer, replaceFirst(r.certificate, "\"dt\":0.04", "\"dt\":0.08"), "enclosure");
}

TEST_CASE("explicit Euler at a large step: the trial bisections use the affine form, and the checker re-checks the tree") {
  // The +-0.2 rad patch at dt = 0.1 s (steps of tenths of a radian): the
  // halves of every trial bisection of a large undamped Euler step are tried
  // with the affine form too (so the split chosen is the one that lets it
  // prove them), and the leaves it proves re-check.
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.integrator = Integrator::kEuler;
  ctl.dt_s = 0.1;
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.0), fastSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  recheck(leg, ctl, r);
  // The first leaf the affine form proved, its bound lowered, is refused.
  std::istringstream in(r.certificate);
  std::string l;
  int affine_leaf = 0;
  for (int n = 1; std::getline(in, l) && affine_leaf == 0; ++n)
    if (n > 2 && l.size() > 2 && l[0] == 'p' && l.compare(l.size() - 2, 2, " a") == 0) affine_leaf = n;
  REQUIRE(affine_leaf > 0);
  checkFails(leg, ctl, replaceLine(r.certificate, affine_leaf, "p 0.05 a"), "below the enclosure", affine_leaf);
}

namespace {
// The certificate with every proved leaf's form replaced by `form` (empty: no form).
std::string withForm(const std::string& text, const std::string& form) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string l;
  for (int n = 1; std::getline(in, l); ++n) {
    if (n > 2 && l.size() > 2 && l[0] == 'p' && l[l.size() - 2] == ' ') l.resize(l.size() - 2);
    out << l << (n > 2 && !l.empty() && l[0] == 'p' && !form.empty() ? " " + form : "") << "\n";
  }
  return out.str();
}
}  // namespace

TEST_CASE("a leaf's form is a hint: every form named, or none, checks alike, and a lowered bound fails whatever it names") {
  // +-0.01 rad around home at dt = 0.09 s: leaves of all three forms.
  const LegParams leg = largeStepLeg();
  const ControllerParams ctl = largeStepController();
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.0), treeSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  for (const char* form : {"m", "d", "a"})
    CHECK_MESSAGE(r.certificate.find(std::string(" ") + form + "\n") != std::string::npos, form);
  const CertificateCheck ok = checkCertificate(leg, ctl, r.certificate);
  CHECK(ok.proved == r.proved);
  CHECK(ok.worst_bound == r.worst_proved_bound);
  for (const std::string form : {"", "m", "d", "a"}) {
    CAPTURE(form);
    const std::string text = withForm(r.certificate, form);
    const CertificateCheck check = checkCertificate(leg, ctl, text);
    CHECK(check.proved == ok.proved);
    CHECK(check.excluded == ok.excluded);
    CHECK(check.worst_bound == ok.worst_bound);
    // A planted unsound leaf (its bound lowered) fails whatever form it names.
    const int leaf_line = firstNode(text, 'p');
    checkFails(leg, ctl, replaceLine(text, leaf_line, "p 0.01" + (form.empty() ? "" : " " + form)),
               "below the enclosure", leaf_line);
  }
  const int leaf_line = firstNode(r.certificate, 'p'), split_line = firstNode(r.certificate, 's');
  checkFails(leg, ctl, replaceLine(r.certificate, leaf_line, "p 0.999 z"), "expected a form m, d, a or q",
             leaf_line);
  checkFails(leg, ctl, replaceLine(r.certificate, leaf_line, "p 0.999 a a"), "expected 's D'", leaf_line);
  checkFails(leg, ctl, replaceLine(r.certificate, split_line, "s 3 a"), "expected 's D'", split_line);
}

TEST_CASE("a patch of the damped band is certified with the affine form of the damped law, and the checker re-checks it") {
  // sigma_min(J) in [0.002, 0.005) on the whole patch (the elbow near
  // stretched): every stage uses the damped inverse, where the mean-value form
  // does not apply and the direct form alone leaves the patch open.
  LegParams leg = paper::leg();
  leg.q_min_rad = Vector3d(-0.01, -0.37, -0.115);
  leg.q_max_rad = Vector3d(0.01, -0.33, -0.095);
  leg.home_rad = Vector3d(0.0, -0.35, -0.105);
  const ControllerParams ctl = paper::controller();
  CertifyRegion region = patchRegion(0.0);
  region.sigma_min_m = 0.002;
  const CertifyReport r = certifyLyapunov(leg, ctl, region, fastSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  CHECK(r.total < 4000);
  CHECK(r.excluded_by_reason[ExcludedReason::kSigma] == 0);
  CertifySearch without = fastSearch();
  without.affine_form = false;
  without.max_boxes = 20000;
  CHECK(certifyLyapunov(leg, ctl, region, without).verdict == Verdict::kUnknown);
  const CertificateCheck check = checkCertificate(leg, ctl, r.certificate);
  CHECK(check.proved == r.proved);
  CHECK(check.worst_bound == r.worst_proved_bound);
  const int leaf_line = firstNode(r.certificate, 'p');
  checkFails(leg, ctl, replaceLine(r.certificate, leaf_line, "p 0.01"), "below the enclosure", leaf_line);
  // The second-order form of the damped law proved leaves (766 boxes with the
  // first-order form alone): the checker's own re-checks them under any name,
  // and a lowered bound fails under its name.
  CHECK(r.total < 400);
  CHECK(r.certificate.find(" q\n") != std::string::npos);
  for (const std::string form : {"", "a", "q"}) {
    CAPTURE(form);
    const std::string text = withForm(r.certificate, form);
    const CertificateCheck renamed = checkCertificate(leg, ctl, text);
    CHECK(renamed.proved == check.proved);
    CHECK(renamed.worst_bound == check.worst_bound);
  }
  const std::string named = withForm(r.certificate, "q");
  const int q_line = firstNode(named, 'p');
  checkFails(leg, ctl, replaceLine(named, q_line, "p 0.01 q"), "below the enclosure", q_line);
}

// --- a moving target (docs/verification.md, "A moving target") ---------------

namespace {
constexpr double kTargetSpeed_m_s = 0.1;
// Wider than the second-order e_min (3.1 mm on the patch) so that the proof
// takes a thousand boxes, not the 2.6e5 of the default annulus (a figure of
// docs/verification.md, not a CI test).
constexpr double kTestErrorMin_m = 0.008;

CertifyRegion movingRegion(std::optional<double> error_min = kTestErrorMin_m) {
  CertifyRegion r = patchRegion(0.0);
  r.target_speed_m_s = kTargetSpeed_m_s;
  r.error_min_m = error_min;
  return r;
}

// A state of the patch with |e| in [e_min, radius] and |v| <= V, or none.
std::optional<LyapunovState> movingState(const LegParams& leg, const ControllerParams& ctl,
                                         double error_min, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Vector3d q, e, u;
  for (int i = 0; i < 3; ++i) q(i) = leg.q_min_rad(i) + (leg.q_max_rad(i) - leg.q_min_rad(i)) * unit(*rng);
  for (int i = 0; i < 3; ++i) e(i) = 2 * unit(*rng) - 1;
  for (int i = 0; i < 3; ++i) u(i) = 2 * unit(*rng) - 1;
  e *= 0.02;
  if (e.norm() > 0.02 || e.norm() < error_min || u.norm() > 1.0) return std::nullopt;
  const LyapunovState s = evaluateState(leg, ctl, q, footPosition(leg, q) + e, kTargetSpeed_m_s * u);
  if (s.clamped || s.sigma_min_m < 0.01) return std::nullopt;
  return s;
}
}  // namespace

TEST_CASE("errorMinBound: 0 for a fixed target, grows with the speed and dt, none when too fast") {
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  CHECK(*errorMinBound(leg, ctl, 0.01, 0.0, 0.0) == 0.0);
  const double slow = *errorMinBound(leg, ctl, 0.01, 0.05, 0.0);
  const double fast = *errorMinBound(leg, ctl, 0.01, 0.1, 0.0);
  CHECK(slow > 0.0);
  CHECK(fast > 3.9 * slow);  // about V^2 at small V
  CHECK(fast < 0.02);
  ctl.dt_s = 0.002;
  CHECK(*errorMinBound(leg, ctl, 0.01, 0.1, 0.0) > fast);
  CHECK(!errorMinBound(leg, ctl, 0.01, 10.0, 0.0));  // no annulus
  CHECK(!errorMinBound(leg, ctl, 0.0, 0.1, 0.0));    // J^-1 unbounded
  CHECK(*resolveRegion(leg, paper::controller(), movingRegion(std::nullopt)).error_min_m == fast);
  CHECK(*resolveRegion(leg, paper::controller(), movingRegion()).error_min_m == kTestErrorMin_m);
  CertifyRegion too_fast = movingRegion(std::nullopt);
  too_fast.target_speed_m_s = 10.0;
  CHECK_THROWS_WITH(resolveRegion(leg, paper::controller(), too_fast), doctest::Contains("error_min"));
}

TEST_CASE("a moving target: the patch is certified on the annulus, and no sampled state exceeds the bound") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  // Without the cancelling form, which proves the patch's roots at once (the
  // test below): the tree then bisects the target's velocity.
  CertifySearch search = fastSearch();
  search.cancelling_form = false;
  const CertifyReport r = certifyLyapunov(leg, ctl, movingRegion(), search);
  REQUIRE(r.verdict == Verdict::kCertified);
  const double error_min = kTestErrorMin_m;
  std::mt19937_64 rng(5);
  double worst = 0.0;
  int states = 0;
  for (int k = 0; k < kSampledStates; ++k) {
    if (const std::optional<LyapunovState> s = movingState(leg, ctl, error_min, &rng)) {
      worst = std::max(worst, s->ratio);
      ++states;
    }
  }
  CHECK(states > 500);
  CHECK(worst > 0.98);
  CHECK(worst <= r.worst_proved_bound);

  // The target's velocity is bisected like the other coordinates (a split
  // names coordinate 6, 7 or 8).
  const bool splits_velocity = r.certificate.find("\ns 6\n") != std::string::npos ||
                               r.certificate.find("\ns 7\n") != std::string::npos ||
                               r.certificate.find("\ns 8\n") != std::string::npos;
  CHECK(splits_velocity);
  // The certificate states the target and the annulus, and re-checks.
  CHECK(r.certificate.find("\"target_speed\":0.1") != std::string::npos);
  const CertificateCheck check = checkCertificate(leg, ctl, r.certificate);
  CHECK(check.proved == r.proved);
  CHECK(check.worst_bound == r.worst_proved_bound);
  CHECK(check.region.target_speed_m_s == kTargetSpeed_m_s);
  CHECK(*check.region.error_min_m == error_min);
}

TEST_CASE("a moving target's certificate fails when tampered: a faster target, a smaller annulus") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  const CertifyReport r = certifyLyapunov(leg, ctl, movingRegion(), fastSearch());
  REQUIRE(r.verdict == Verdict::kCertified);
  REQUIRE(checkCertificate(leg, ctl, r.certificate).proved == r.proved);
  const auto fails = [&](const std::string& text, const std::string& from, const std::string& to) {
    checkFails(leg, ctl, replaceFirst(text, from, to), "");
  };
  fails(r.certificate, "\"target_speed\":0.1", "\"target_speed\":1.0");
  std::ostringstream em;
  em.precision(17);
  em << "\"error_min\":";
  const std::size_t at = r.certificate.find(em.str());
  REQUIRE(at != std::string::npos);
  const std::size_t end = r.certificate.find_first_of(",}", at);
  fails(r.certificate, r.certificate.substr(at, end - at), "\"error_min\":1e-05");
  fails(r.certificate, r.certificate.substr(at, end - at) + ",", "");  // no error_min at all
}

TEST_CASE("a moving target with RK4's cancelling form: the patch on its default annulus re-checks and a lowered bound fails") {
  // nu cancels in the form's identities (docs/verification.md, "A moving
  // target"): the patch's roots are proved at once where the other forms take
  // over a thousand boxes to reach the annulus' inner edge.
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  CertifySearch search = fastSearch();
  const CertifyReport r = certifyLyapunov(leg, ctl, movingRegion(std::nullopt), search);
  search.cancelling_form = false;
  const CertifyReport before = certifyLyapunov(leg, ctl, movingRegion(std::nullopt), search);
  REQUIRE(r.verdict == Verdict::kCertified);
  REQUIRE(before.verdict == Verdict::kCertified);
  CHECK(10 * r.total < before.total);
  MESSAGE("moving target: " << r.total << " boxes with the cancelling form, " << before.total << " without");
  recheck(leg, ctl, r);
  const int leaf_line = firstNode(r.certificate, 'p');
  checkFails(leg, ctl, replaceLine(r.certificate, leaf_line, "p 0.5 m"), "below the enclosure", leaf_line);
}

TEST_CASE("a moving target across sigma_min = S at its inner edge: the patch is certified and re-checks") {
  // A thin patch at the stretched elbow whose q3 range crosses sigma_min(P) =
  // S, errors from the default e_min to 6 mm: where the joint rates J^-1 v are
  // largest and the annulus' inner edge cuts rho. Main before the joint-rate
  // form and the bisections without trials (docs/verification.md, "A moving
  // target") left 0.05 % of it open after 60 000 boxes; here 11 944 (without
  // the cancelling form, which proves it without cutting at the boundary).
  LegParams leg = paper::leg();
  leg.q_min_rad = Vector3d(-0.2, -1.2, 0.24);
  leg.q_max_rad = Vector3d(0.2, -1.195, 0.32);
  leg.home_rad = Vector3d(0.0, -1.1975, 0.28);
  const ControllerParams ctl = paper::controller();
  CertifyRegion region = movingRegion(std::nullopt);
  region.radius_m = 0.006;
  CertifySearch search = fastSearch();
  search.rotation_symmetry = true;
  search.cancelling_form = false;
  search.max_boxes = 30000;
  const CertifyReport r = certifyLyapunov(leg, ctl, region, search);
  REQUIRE(r.verdict == Verdict::kCertified);
  CHECK(*errorMinBound(leg, ctl, region.sigma_min_m, kTargetSpeed_m_s, 0.0) > 0.003);  // the annulus' inner edge
  CHECK(r.excluded_by_reason.counts[fields::EnumCounts<ExcludedReason>::index(ExcludedReason::kSigma)] > 0);
  CHECK(r.total < 20000);
  const CertificateCheck check = checkCertificate(leg, ctl, r.certificate);
  CHECK(check.proved == r.proved);
  CHECK(check.worst_bound == r.worst_proved_bound);
}

TEST_CASE("the falsifier with the same target: holds on the annulus, violated where e_min is too small") {
  // Explicit Euler, for which e_min is a theorem (docs/verification.md): with
  // the computed e_min the falsifier finds no violation; at 1e-5 m it does,
  // with the target moving and the error below e_min.
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.integrator = Integrator::kEuler;
  LyapunovRegion region;
  region.radius_m = 0.02;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  region.target_speed_m_s = kTargetSpeed_m_s;
  LyapunovSearch search;
  search.samples = 20000;
  search.starts = 8;
  search.max_evaluations = 600;
  const double error_min = *resolveRegion(leg, ctl, region).error_min_m;
  const LyapunovReport holds = verifyLyapunov(leg, ctl, region, search);
  CHECK(holds.holds);
  region.error_min_m = 1e-5;
  const LyapunovReport violated = verifyLyapunov(leg, ctl, region, search);
  CHECK(!violated.holds);
  REQUIRE(violated.worst);
  CHECK(violated.worst->e_H.norm() < error_min);
  CHECK(violated.worst->pdot_d_H.norm() > 0.0);
  CHECK(violated.worst->cause == DecreaseCause::kIntegration);
}

TEST_CASE("the moving target's step is the walk's: integrateStep on p_d + t v, as simulateStep runs it") {
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.duration_s = ctl.dt_s;  // one step
  const Vector3d q = leg.home_rad + Vector3d(0.05, -0.1, 0.07);
  const Vector3d p_d = footPosition(leg, q) + Vector3d(0.004, -0.003, 0.002);
  const Vector3d v(0.06, 0.05, -0.04);
  const LyapunovState s = evaluateState(leg, ctl, q, p_d, v);
  const TrackResult run = simulateStep(leg, ctl, q, [&](double t) { return FootTarget{p_d + t * v, v}; });
  REQUIRE(run.samples.size() == 2);
  CHECK(s.q_next_rad == run.samples[1].q_rad);
  CHECK((s.e_next_H - run.samples[1].e_H).norm() < 1e-15);
  CHECK(s.ratio < 1.0);
}

TEST_CASE("the walk's step is the certified map wherever its target is linear in time over the step") {
  // Walker::step calls integrateStep with the gait's trajectory; evaluateState
  // (the certifier's and the falsifier's map) with p_d + t v, v = pdot_d at t_k.
  // They are one map where the gait's target is linear over the step (a stance
  // foot on a linear body segment); the quintic swing and the smooth body
  // segments are not (docs/verification.md, "A moving target").
  const RobotDescription d = defaultRobot();
  Walker walker(d, planGait(d, straightWalkPlan(2, 0.02, 1.0)));
  const double h = d.controller.dt_s;
  int linear = 0, curved = 0;
  double worst_curved = 0.0;
  for (int k = 0; k < 1500 && !walker.finished(); ++k) {
    const double t = walker.time();
    const WalkSample before = walker.sample();
    const Walker::Targets at = walker.targets(t), mid = walker.targets(t + 0.5 * h), end = walker.targets(t + h);
    walker.step();
    for (int i = 0; i < kWalkLegs; ++i) {
      const FootTarget& f = at.feet_H[static_cast<std::size_t>(i)];
      const auto off = [&](const Walker::Targets& x, double s) {
        const FootTarget& g = x.feet_H[static_cast<std::size_t>(i)];
        return std::max((g.p_d_H - (f.p_d_H + s * f.pdot_d_H)).norm(), s * (g.pdot_d_H - f.pdot_d_H).norm());
      };
      const LyapunovState s =
          evaluateState(d.robot.legs[static_cast<std::size_t>(i)].leg, d.controller, before.legs[i].q_rad, f.p_d_H, f.pdot_d_H);
      const double gap = (s.q_next_rad - walker.sample().legs[i].q_rad).norm();
      if (std::max(off(mid, 0.5 * h), off(end, h)) <= 1e-15) {
        CHECK(gap <= 1e-12);
        ++linear;
      } else {
        worst_curved = std::max(worst_curved, gap);
        ++curved;
      }
    }
  }
  CHECK(linear > 1000);
  CHECK(curved > 100);
  MESSAGE("leg steps with a linear target: " << linear << ", curved: " << curved
                                             << ", the largest joint gap on a curved one " << worst_curved << " rad");
}

TEST_CASE("--find-max-dt with a moving target: a dt whose second-order bound leaves no annulus is not a decrease") {
  const LegParams leg = patchLeg();
  ControllerParams ctl = paper::controller();
  ctl.integrator = Integrator::kEuler;
  LyapunovRegion region;
  region.sigma_min_m = 0.01;
  region.exclude_clamped = true;
  region.target_speed_m_s = kTargetSpeed_m_s;
  LyapunovSearch search;
  search.samples = 2000;
  search.starts = 2;
  search.max_evaluations = 200;
  const MaxDtResult m = findMaxDt(leg, ctl, region, search);  // does not throw
  REQUIRE(m.max_dt_s);
  ControllerParams at = ctl;
  at.dt_s = *m.max_dt_s;
  CHECK(errorMinBound(leg, at, 0.01, kTargetSpeed_m_s, 0.0));
  CHECK(m.violated_dt_s > *m.max_dt_s);
}

namespace {
// Rz(a) x: the rotation about the first joint's axis (the hip's z axis).
Vector3d rotateZ(double a, const Vector3d& x) {
  return Vector3d(std::cos(a) * x(0) - std::sin(a) * x(1), std::sin(a) * x(0) + std::cos(a) * x(1), x(2));
}

// Calls check(controller, q, e, v) at 300 states drawn over the leg's joint box
// (|e_i| <= 2 cm; every other state a target moving at |v_i| <= 0.1 m/s) for
// each of RK4 and explicit Euler, dt = 1 ms and 0.05 s, without and with a
// joint-speed limit of 2 rad/s: the symmetries' equivariance tests.
template <class Check>
void forSampledStates(const LegParams& leg, unsigned seed, Check&& check) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  for (Integrator integrator : {Integrator::kRk4, Integrator::kEuler}) {
    for (double dt : {0.001, 0.05}) {
      for (bool limited : {false, true}) {
        ControllerParams ctl = paper::controller();
        ctl.integrator = integrator;
        ctl.dt_s = dt;
        if (limited) ctl.max_joint_speed_rad_s = 2.0;
        for (int k = 0; k < 300; ++k) {
          const Vector3d box = drawVector<3>(unit, rng);
          const Vector3d q = leg.q_min_rad + (leg.q_max_rad - leg.q_min_rad).cwiseProduct(box);
          const Vector3d e = 0.02 * drawVector<3>(sym, rng);
          const Vector3d v = k % 2 == 0 ? Vector3d::Zero() : Vector3d(0.1 * drawVector<3>(sym, rng));
          CAPTURE(k);
          check(ctl, q, e, v);
        }
      }
    }
  }
}
}  // namespace

TEST_CASE("the step is equivariant under the rotation about the first joint's axis, which --rotation-symmetry uses") {
  // docs/verification.md, "Rotational symmetry": the step of (q, e, v) is that of
  // (q + a e_1, Rz(a) e, Rz(a) v) rotated, for a K that commutes with Rz: the
  // same joint motion and the same V ratio. Sampled over the whole joint box,
  // both integrators, a large step, a moving target, the damped branch (small
  // sigma) and a finite speed limit; a K with K_xx != K_yy breaks it.
  const LegParams leg = paper::leg();
  const double reading = 0.5 * leg.q_min_rad(0) + 0.5 * leg.q_max_rad(0);
  double worst_anisotropic = 0.0;
  int compared = 0;
  forSampledStates(leg, 17, [&](const ControllerParams& ctl, const Vector3d& q, const Vector3d& e, const Vector3d& v) {
    ControllerParams skew = ctl;
    skew.K(1, 1) = 6.0;
    const double a = reading - q(0);
    const Vector3d q_reduced(reading, q(1), q(2));
    const LyapunovState s = evaluateState(leg, ctl, q, footPosition(leg, q) + e, v);
    const LyapunovState r = evaluateState(leg, ctl, q_reduced, footPosition(leg, q_reduced) + rotateZ(a, e),
                                          rotateZ(a, v));
    if (s.clamped || r.clamped) return;
    CHECK(std::abs(s.ratio - r.ratio) <= 1e-9 * (1.0 + s.ratio));
    CHECK(((s.q_next_rad - s.q_rad) - (r.q_next_rad - r.q_rad)).norm() <= 1e-9);
    CHECK((rotateZ(a, s.e_next_H) - r.e_next_H).norm() <= 1e-12);
    CHECK(s.speed_limited == r.speed_limited);
    const LyapunovState sk = evaluateState(leg, skew, q, footPosition(leg, q) + e, v);
    const LyapunovState rk = evaluateState(leg, skew, q_reduced, footPosition(leg, q_reduced) + rotateZ(a, e),
                                           rotateZ(a, v));
    if (!sk.clamped && !rk.clamped) worst_anisotropic = std::max(worst_anisotropic, std::abs(sk.ratio - rk.ratio));
    ++compared;
  });
  CHECK(compared > 1500);
  CHECK(worst_anisotropic > 1e-3);
}

TEST_CASE("--rotation-symmetry: the patch is certified at one first-joint reading and the checker re-checks it") {
  const LegParams leg = patchLeg();
  const ControllerParams ctl = paper::controller();
  CertifySearch search = treeSearch();
  const CertifyReport full = certifyLyapunov(leg, ctl, patchRegion(0.009), search);
  search.rotation_symmetry = true;
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.009), search);
  REQUIRE(r.verdict == Verdict::kCertified);
  CHECK(r.rotation_symmetry);
  CHECK(r.total < full.total);
  MESSAGE("patch at G = 0.009: " << r.total << " boxes with the symmetry, " << full.total << " without");
  const CertificateCheck ok = checkCertificate(leg, ctl, r.certificate);
  CHECK(ok.rotation_symmetry);
  CHECK(ok.proved == r.proved);
  CHECK(ok.worst_bound == r.worst_proved_bound);
  CHECK(!checkCertificate(leg, ctl, full.certificate).rotation_symmetry);
  // The header's key is what makes the checker hold the first joint: without it the
  // boxes span the joint's limits again (here +-1.5 rad, the same reading 0) and
  // the tree no longer proves them (at dt = 0.01 s: at 1 ms RK4's cancelling
  // form proves even those six roots).
  LegParams wide = leg;
  wide.q_min_rad(0) = -1.5;
  wide.q_max_rad(0) = 1.5;
  ControllerParams longer = ctl;
  longer.dt_s = 0.01;
  const CertifyReport rw = certifyLyapunov(wide, longer, patchRegion(0.0), search);
  REQUIRE(rw.verdict == Verdict::kCertified);
  const std::string without = replaceFirst(rw.certificate, ",\"rotation_symmetry\":true", "");
  checkFails(wide, longer, without, "the enclosure does not prove this box");
  // The symmetry needs a K that commutes with the rotation and a region without clamped states.
  checkFails(leg, ctl, replaceFirst(r.certificate, "\"exclude_clamped\":true", "\"exclude_clamped\":false"),
             "rotation_symmetry without exclude_clamped", 2);
  ControllerParams skew = ctl;
  skew.K(1, 1) = 6.0;
  const std::string skewed_header = replaceFirst(r.certificate, "[0.0,5.0,0.0]", "[0.0,6.0,0.0]");
  checkFails(leg, skew, skewed_header, "does not commute with the rotation", 2);
  // A split of the held joint is a split of a zero-width box.
  checkFails(leg, ctl, replaceLine(r.certificate, firstNode(r.certificate, 's'), "s 0"),
             "a split of a box too narrow to split", firstNode(r.certificate, 's'));
}

TEST_CASE("--rotation-symmetry is refused for a K that does not commute with the rotation, and with clamped states") {
  const LegParams leg = patchLeg();
  ControllerParams skew = paper::controller();
  skew.K(0, 0) = 4.0;
  CertifySearch search = fastSearch();
  search.rotation_symmetry = true;
  try {
    certifyLyapunov(leg, skew, patchRegion(0.0), search);
    FAIL("accepted an anisotropic K");
  } catch (const ParamError& e) {
    CHECK(std::string(e.what()).find("rotation_symmetry") != std::string::npos);
    CHECK(std::string(e.what()).find("K_xx = K_yy") != std::string::npos);
  }
  CertifyRegion clamped = patchRegion(0.0);
  clamped.exclude_clamped = false;
  try {
    certifyLyapunov(leg, paper::controller(), clamped, search);
    FAIL("accepted clamped states");
  } catch (const ParamError& e) {
    CHECK(std::string(e.what()).find("exclude_clamped") != std::string::npos);
  }
}

TEST_CASE("the step is equivariant under the two reflections that --mirror-symmetry uses") {
  // docs/verification.md, "Mirror symmetry": with limits symmetric about 0, no
  // offsets and a diagonal K, the step of (q, e, v) is that of (q1, -q2, -q3;
  // Se; Sv), S = diag(1, 1, -1), and of (-q1, q2, q3; Me; Mv), M = diag(1, -1,
  // 1), reflected: the same V ratio, the joints moving by D dq. Sampled over
  // the whole joint box, both integrators, a large step, a moving target, the
  // damped branch and a speed limit; K with K_xz != 0 breaks the first.
  const LegParams leg = paper::leg();
  const Vector3d S(1.0, 1.0, -1.0), M(1.0, -1.0, 1.0);
  const Vector3d D_elbow(1.0, -1.0, -1.0), D_plane(-1.0, 1.0, 1.0);
  double worst_coupled = 0.0;
  int compared = 0;
  forSampledStates(leg, 23, [&](const ControllerParams& ctl, const Vector3d& q, const Vector3d& e, const Vector3d& v) {
    ControllerParams coupled = ctl;
    coupled.K(0, 2) = coupled.K(2, 0) = 2.0;
    const LyapunovState s = evaluateState(leg, ctl, q, footPosition(leg, q) + e, v);
    if (s.clamped) return;
    for (const auto& [R, D] : {std::pair(S, D_elbow), std::pair(M, D_plane)}) {
      const Vector3d qr = D.cwiseProduct(q);
      const LyapunovState r = evaluateState(leg, ctl, qr, footPosition(leg, qr) + R.cwiseProduct(e), R.cwiseProduct(v));
      CHECK(!r.clamped);
      CHECK(std::abs(s.ratio - r.ratio) <= 1e-9 * (1.0 + s.ratio));
      CHECK((D.cwiseProduct(s.q_next_rad - s.q_rad) - (r.q_next_rad - r.q_rad)).norm() <= 1e-9);
      CHECK((R.cwiseProduct(s.e_next_H) - r.e_next_H).norm() <= 1e-12);
      CHECK(s.speed_limited == r.speed_limited);
    }
    const Vector3d qe = D_elbow.cwiseProduct(q);
    const LyapunovState sc = evaluateState(leg, coupled, q, footPosition(leg, q) + e, v);
    const LyapunovState rc =
        evaluateState(leg, coupled, qe, footPosition(leg, qe) + S.cwiseProduct(e), S.cwiseProduct(v));
    if (!sc.clamped && !rc.clamped) worst_coupled = std::max(worst_coupled, std::abs(sc.ratio - rc.ratio));
    ++compared;
  });
  CHECK(compared > 1500);
  CHECK(worst_coupled > 1e-3);
}

namespace {
// The paper leg on a joint box symmetric about 0 (the elbow's stretched pose
// q3 = 0 inside, outside the region by sigma_min).
LegParams symmetricPatchLeg() {
  LegParams leg = paper::leg();
  leg.q_min_rad = Vector3d(-0.2, -0.4, -2.5);
  leg.q_max_rad = Vector3d(0.2, 0.4, 2.5);
  leg.home_rad = Vector3d(0.0, 0.0, 2.0);
  return leg;
}
}  // namespace

TEST_CASE("--mirror-symmetry: a symmetric box is certified on its half and the checker re-checks it") {
  const LegParams leg = symmetricPatchLeg();
  const ControllerParams ctl = paper::controller();
  CertifySearch search = treeSearch();
  search.rotation_symmetry = true;
  const CertifyReport full = certifyLyapunov(leg, ctl, patchRegion(0.0), search);
  search.mirror_symmetry = true;
  const CertifyReport r = certifyLyapunov(leg, ctl, patchRegion(0.0), search);
  REQUIRE(full.verdict == Verdict::kCertified);
  REQUIRE(r.verdict == Verdict::kCertified);
  CHECK(r.mirror_symmetry);
  CHECK(2 * r.total < full.total);
  MESSAGE("symmetric box: " << r.total << " boxes with the mirror symmetry, " << full.total << " without");
  const CertificateCheck ok = checkCertificate(leg, ctl, r.certificate);
  CHECK(ok.mirror_symmetry);
  CHECK(ok.proved == r.proved);
  CHECK(ok.worst_bound == r.worst_proved_bound);
  CHECK(!checkCertificate(leg, ctl, full.certificate).mirror_symmetry);
  // Without the header's key the roots are whole faces and the whole theta3
  // range again: the tree no longer covers them with proved boxes.
  checkFails(leg, ctl, replaceFirst(r.certificate, ",\"mirror_symmetry\":true", ""), "the box is not outside the region");
  ControllerParams coupled = ctl;
  coupled.K(0, 2) = coupled.K(2, 0) = 1.0;
  const std::string coupled_header = replaceFirst(replaceFirst(r.certificate, "[5.0,0.0,0.0]", "[5.0,0.0,1.0]"),
                                                  "[0.0,0.0,5.0]", "[1.0,0.0,5.0]");
  checkFails(leg, coupled, coupled_header, "mirror_symmetry with a K that is not diagonal", 2);
  LegParams skewed = leg;
  skewed.q_max_rad(2) = 2.6;
  checkFails(skewed, ctl, replaceFirst(r.certificate, "[-2.5,2.5]", "[-2.5,2.6]"),
             "mirror_symmetry with joint limits that are not symmetric about 0", 2);
}

TEST_CASE("--mirror-symmetry is refused for limits not symmetric about 0 and for a K that is not diagonal") {
  CertifySearch search = fastSearch();
  search.mirror_symmetry = true;
  try {
    certifyLyapunov(patchLeg(), paper::controller(), patchRegion(0.0), search);
    FAIL("accepted asymmetric limits");
  } catch (const ParamError& e) {
    CHECK(std::string(e.what()).find("mirror_symmetry") != std::string::npos);
    CHECK(std::string(e.what()).find("symmetric about 0") != std::string::npos);
  }
  ControllerParams coupled = paper::controller();
  coupled.K(0, 2) = coupled.K(2, 0) = 1.0;
  try {
    certifyLyapunov(symmetricPatchLeg(), coupled, patchRegion(0.0), search);
    FAIL("accepted a coupled K");
  } catch (const ParamError& e) {
    CHECK(std::string(e.what()).find("diagonal") != std::string::npos);
  }
}
