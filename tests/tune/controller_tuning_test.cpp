#include "quadtrack/tune/controller_tuning.hpp"

#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/paper/paper.hpp"

using namespace quadtrack;
using namespace quadtrack::tune;

namespace {

io::LegConfig paperLeg() {
  io::LegConfig c{paper::leg(), paper::controller()};
  c.controller.duration_s = 1.5;  // the tuned steps settle in about 0.5 s
  return c;
}

ControllerTuningParams params(GainForm form) {
  ControllerTuningParams p;
  p.max_joint_speed_rad_s = 3.0;
  p.directions = 4;
  p.form = form;
  return p;
}

// With K = k I and no damping, e' = -k e: the joint path is the same for every k
// and only its speed scales, so the peak joint speed is k times that of K = I
// and the best scalar gain under the limit is k* = limit / peak(I), settling
// (1 %) at ln(100) / k*.
double bestScalarSettle(const io::LegConfig& c, const ControllerTuningParams& p) {
  const double peak_per_gain =
      evaluateGain(c, Eigen::Matrix3d::Identity(), p).peak_joint_speed_rad_s;
  return std::log(100.0) / (p.max_joint_speed_rad_s / peak_per_gain);
}

}  // namespace

TEST_CASE("peak joint speed scales with a scalar gain and the settle time is ln(100)/k") {
  const io::LegConfig c = paperLeg();
  const ControllerTuningParams p = params(GainForm::kDiagonal);
  const GainEvaluation one = evaluateGain(c, Eigen::Matrix3d::Identity() * 2.0, p);
  const GainEvaluation four = evaluateGain(c, Eigen::Matrix3d::Identity() * 8.0, p);
  CHECK(four.peak_joint_speed_rad_s ==
        doctest::Approx(4.0 * one.peak_joint_speed_rad_s).epsilon(1e-3));
  CHECK(four.worst_settle_time_s == doctest::Approx(std::log(100.0) / 8.0).epsilon(2e-3));
  REQUIRE(four.directions.size() == 4);
  CHECK(four.directions[1].beta_rad == doctest::Approx(M_PI / 2));
  CHECK(four.objective <=
        four.worst_settle_time_s);  // interpolated crossing: before the next sample
  CHECK(four.objective > four.worst_settle_time_s - c.controller.dt_s);
}

TEST_CASE(
    "a tuned diagonal K meets the joint-speed limit and settles no later than the best scalar "
    "gain") {
  const io::LegConfig c = paperLeg();
  const ControllerTuningParams p = params(GainForm::kDiagonal);
  const ControllerTuningResult r = tuneController(c, p, nullptr);
  CHECK(r.after.feasible);
  CHECK(r.after.peak_joint_speed_rad_s <= p.max_joint_speed_rad_s);
  CHECK(r.after.worst_settle_time_s <= bestScalarSettle(c, p) + c.controller.dt_s);
  CHECK(r.after.worst_settle_time_s < r.before.worst_settle_time_s);
  CHECK(r.after.K.isDiagonal());
  CHECK(r.warnings.empty());
  CHECK(r.tuned.controller.K == r.after.K);
  CHECK(r.tuned.controller.max_joint_speed_rad_s == p.max_joint_speed_rad_s);
  CHECK(r.before.K == c.controller.K);
}

TEST_CASE("a tuned full K is symmetric positive definite and meets the limit") {
  const io::LegConfig c = paperLeg();
  ControllerTuningParams p = params(GainForm::kFull);
  p.max_evaluations = 150;
  const ControllerTuningResult r = tuneController(c, p, nullptr);
  CHECK(spdDefect(r.after.K).empty());
  CHECK((r.after.K - r.after.K.transpose()).cwiseAbs().maxCoeff() == 0.0);
  CHECK(r.after.feasible);
  CHECK(r.after.worst_settle_time_s <= bestScalarSettle(c, p) * 1.02);
}

TEST_CASE(
    "a joint-speed limit that even the smallest gain exceeds is a ParamError naming the field") {
  ControllerTuningParams p = params(GainForm::kDiagonal);
  p.max_joint_speed_rad_s = 0.01;
  CHECK_THROWS_WITH_AS(
      tuneController(paperLeg(), p, nullptr),
      doctest::Contains("key 'max_joint_speed': expected a limit that K = k_min I meets"),
      ParamError);
  p = params(GainForm::kDiagonal);
  p.directions = 0;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'directions'"), ParamError);
  p = params(GainForm::kDiagonal);
  p.k_max = p.k_min;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'k_min'"), ParamError);
  p = params(GainForm::kDiagonal);
  p.k_max = 2e4;
  CHECK_THROWS_WITH_AS(validate(p), doctest::Contains("key 'k_max'"), ParamError);
  CHECK_THROWS_AS(gainFormFromName("dense"), ParamError);
}
