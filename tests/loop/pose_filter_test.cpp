// The closed loop's extended Kalman filter on the body's floor pose.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "quadtrack/common/geometry.hpp"
#include "quadtrack/common/random.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/loop/pose_filter.hpp"
#include "quadtrack/loop/segment.hpp"
#include "support/finite_diff.hpp"
#include "support/test_data.hpp"

using namespace quadtrack;
using namespace quadtrack::loop;

namespace {
constexpr double kJacobianTol = 1e-7;
constexpr int kSteps = 600;
}  // namespace

TEST_CASE("the prediction's Jacobian matches central differences") {
  const PoseFilter::Pose x(0.3, -1.2, 2.4);
  const Eigen::Vector2d d(0.013, -0.021);
  const Eigen::Matrix3d fd =
      test::centralJacobian<3, 3>([&](const Eigen::Vector3d& v) { return PoseFilter::motion(v, d); }, x);
  CHECK((PoseFilter::motionJacobian(x, d) - fd).norm() < kJacobianTol);
}

TEST_CASE("odometry alone composes the body's motion, and its uncertainty grows") {
  PoseFilter filter(PoseFilter::Pose(1.0, 2.0, M_PI / 2));
  const double before = filter.covariance().trace();
  for (int k = 0; k < 10; ++k) filter.predict(Eigen::Vector2d(0.01, 0.0));  // 0.1 m along body x
  CHECK(filter.pose()(0) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(filter.pose()(1) == doctest::Approx(2.1).epsilon(1e-12));
  CHECK(filter.covariance().trace() > before);
}

TEST_CASE("camera positions of a walk turn a wrong heading into the true one") {
  // The body walks along its +x axis with heading 0.1 rad; the filter starts at 0.
  const double true_heading = 0.1;
  PoseFilterParams params;
  params.initial_heading_sigma_rad = 0.2;
  PoseFilter filter(PoseFilter::Pose(0, 0, 0), params);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.001);
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  const Eigen::Vector2d d_B(0.001, 0.0);
  for (int k = 0; k < kSteps; ++k) {
    p += Eigen::Vector2d(std::cos(true_heading), std::sin(true_heading)) * d_B.x();
    filter.predict(d_B);
    filter.updatePosition(p + drawVector<2>(noise, rng), 0.001);
  }
  CHECK(std::abs(filter.pose()(2) - true_heading) < 0.01);
  CHECK((filter.pose().head<2>() - p).norm() < 0.002);
  CHECK(filter.rejected() == 0);
}

TEST_CASE("a measurement far outside the uncertainty is rejected as an outlier") {
  PoseFilter filter(PoseFilter::Pose(0, 0, 0));
  CHECK(!filter.updatePosition(Eigen::Vector2d(1.0, 0.0), 0.001));
  CHECK(filter.rejected() == 1);
  CHECK(filter.pose().norm() == 0.0);
  CHECK(filter.updatePose(Eigen::Vector2d(0.001, 0.0), 0.01, 0.001, 0.01));
}

TEST_CASE("heading innovations wrap around pi") {
  PoseFilter filter(PoseFilter::Pose(0, 0, M_PI - 0.01));
  CHECK(filter.updatePose(Eigen::Vector2d::Zero(), -M_PI + 0.01, 0.001, 0.02));
  CHECK(std::abs(wrapAngle(filter.pose()(2) - M_PI)) < 0.011);
}

TEST_CASE("a yaw drift faster than the heading walk reopens the gate after reopen_after_rejections frames") {
  // The body turns 5 mrad per frame on slipping feet while odometry says it
  // stands: the heading estimate lags the camera's, past the 5-sigma gate.
  constexpr double kDriftPerFrame_rad = 0.005;
  constexpr double kCameraSigma_m = 5e-4, kCameraHeadingSigma_rad = 3e-3;
  PoseFilterParams params;
  PoseFilter filter(PoseFilter::Pose(0, 0, 0), params);
  double yaw = 0.0;
  int taken_on_end = 0, longest_rejection = 0, rejected_on_end = 0;
  for (int k = 0; k < 400; ++k) {
    yaw += kDriftPerFrame_rad;
    filter.predict(Eigen::Vector2d::Zero());
    const bool taken = filter.updatePose(Eigen::Vector2d::Zero(), yaw, kCameraSigma_m, kCameraHeadingSigma_rad);
    rejected_on_end = taken ? 0 : rejected_on_end + 1;
    longest_rejection = std::max(longest_rejection, rejected_on_end);
    taken_on_end = taken ? taken_on_end + 1 : 0;
  }
  CHECK(filter.rejected() > 0);
  CHECK(filter.reopened() > 0);
  CHECK(longest_rejection == params.reopen_after_rejections - 1);
  // The estimate keeps up with the camera to within the gate's reach.
  CHECK(std::abs(filter.pose()(2) - yaw) < params.gate_sigmas * (kCameraHeadingSigma_rad + params.initial_heading_sigma_rad));

  // Without the reopening the camera is shut out for good.
  params.reopen_after_rejections = 1 << 30;
  PoseFilter shut(PoseFilter::Pose(0, 0, 0), params);
  yaw = 0.0;
  bool last = true;
  for (int k = 0; k < 400; ++k) {
    yaw += kDriftPerFrame_rad;
    shut.predict(Eigen::Vector2d::Zero());
    last = shut.updatePose(Eigen::Vector2d::Zero(), yaw, kCameraSigma_m, kCameraHeadingSigma_rad);
  }
  CHECK(!last);
  CHECK(std::abs(shut.pose()(2) - yaw) > 1.0);
}

namespace {

// A lit-arena walk as serve's filter met it (tests/data/loop/README.md): each
// frame's odometry, the camera's fix and the true pose.
struct RecordedRun {
  double max_heading_error_rad = 0.0;
  double max_position_error_m = 0.0;  // the estimate against the truth
  double final_position_error_m = 0.0;
  double final_heading_error_rad = 0.0;
  double max_gap_m = 0.0;  // the estimate after each camera fix against that fix
  int rejected = 0;
};

constexpr const char* kLitWalkHalfResolution = "lit_obstacle_walk_frames.csv";
constexpr const char* kLitWalkDefaultResolution = "lit_obstacle_walk_ss125_frames.csv";

RecordedRun runRecordedLitWalk(const PoseFilterParams& params, const char* file = kLitWalkHalfResolution) {
  const io::NumericCsv csv = io::readNumericCsv(
      test::kData + "/loop/" + file,
      {"t_s", "odometry_x_B_m", "odometry_y_B_m", "seen", "heading_seen", "seen_x_m", "seen_y_m", "seen_sigma_m",
       "seen_heading_rad", "seen_heading_sigma_rad", "true_x_m", "true_y_m", "true_yaw_rad"});
  REQUIRE(csv.rows.size() > 100);
  const std::vector<double>& first = csv.rows.front();
  PoseFilter filter(PoseFilter::Pose(first[5], first[6], first[8]), params);
  RecordedRun out;
  for (std::size_t k = 1; k < csv.rows.size(); ++k) {
    const std::vector<double>& r = csv.rows[k];
    filter.predict(Eigen::Vector2d(r[1], r[2]));
    if (r[3] == 1.0) {
      updateFromCamera(filter, Eigen::Vector2d(r[5], r[6]), r[7],
                       r[4] == 1.0 ? std::optional<double>(r[8]) : std::nullopt, r[9]);
      out.max_gap_m = std::max(out.max_gap_m, (filter.pose().head<2>() - Eigen::Vector2d(r[5], r[6])).norm());
    }
    out.final_position_error_m = (filter.pose().head<2>() - Eigen::Vector2d(r[10], r[11])).norm();
    out.final_heading_error_rad = std::abs(wrapAngle(filter.pose()(2) - r[12]));
    out.max_position_error_m = std::max(out.max_position_error_m, out.final_position_error_m);
    out.max_heading_error_rad = std::max(out.max_heading_error_rad, out.final_heading_error_rad);
  }
  out.rejected = filter.rejected();
  return out;
}

}  // namespace

// The walk of docs/commands/serve.md's lit arena: the robot's body yaws 0.21
// rad on slipping feet, its heading disc hidden under the obstacle's ball for
// 20 s; 5 frames per second, so about 1 mrad of yaw and 7 mm of odometry
// between frames.
TEST_CASE("on a recorded lit-arena walk at 5 frames per second the heading follows the body's yaw") {
  const RecordedRun r = runRecordedLitWalk({});
  CHECK(r.rejected == 0);
  CHECK(r.final_heading_error_rad < 0.005);
  CHECK(r.max_position_error_m < 0.005);    // the camera's own error is up to 3.3 mm
  CHECK(r.final_position_error_m < 0.002);
  // Under the obstacle's ball the heading comes from motion alone: it lags, and is taken up again.
  CHECK(r.max_heading_error_rad < 0.12);

  // The heading's walk per prediction alone (enough at 30 frames a second,
  // where a prediction spans a sixth of the yaw): the estimate's heading falls
  // behind by more than the gate (5 sigma of the marker's 3 mrad and the
  // estimate's 1 mrad) and is not taken again.
  PoseFilterParams per_frame;
  per_frame.heading_slip_rad_per_m = 0.0;
  const RecordedRun lagging = runRecordedLitWalk(per_frame);
  CHECK(lagging.rejected > 50);
  CHECK(lagging.final_heading_error_rad > 0.1);
  // Its positions are taken all the same: the gate refused the heading, not the robot's disc.
  CHECK(lagging.max_position_error_m < 0.005);
}

TEST_CASE("a heading outside the gate leaves the position measurement taken") {
  PoseFilter filter(PoseFilter::Pose(0, 0, 0));
  const Eigen::Vector2d z(0.002, -0.001);
  CHECK_FALSE(filter.updatePose(z, 0.5, 0.001, 0.003));  // 0.5 rad against 20 mrad
  CHECK(filter.rejected() == 1);
  CHECK(filter.pose()(2) == 0.0);  // no cross-covariance yet: the position does not turn it
  CHECK((filter.pose().head<2>() - z).norm() < 0.001);
  // A position outside the gate takes neither: the heading is measured from that disc.
  PoseFilter far(PoseFilter::Pose(0, 0, 0));
  CHECK_FALSE(far.updatePose(Eigen::Vector2d(1.0, 0.0), 0.01, 0.001, 0.003));
  CHECK(far.pose().norm() == 0.0);
}

// The same world at the default resolution (tests/data/loop/README.md): the
// robot held its posture for lack of commands (its watchdog) in three frames
// where the gait shifted the body 17-28 mm, and took the commands up at once
// at the next, so the odometry said 27 mm and then nothing where the body made
// nothing and then 16 mm.
TEST_CASE("on a recorded lit-arena walk whose robot made a shift a frame late every fix is taken") {
  const RecordedRun r = runRecordedLitWalk({}, kLitWalkDefaultResolution);
  CHECK(r.rejected == 0);
  CHECK(r.max_gap_m < 0.001);  // each fix taken, at 0.5 mm (kCameraPositionFloor_m)
  CHECK(r.max_position_error_m < 0.005);
  CHECK(r.final_position_error_m < 0.002);
  CHECK(r.final_heading_error_rad < 0.005);

  // Without the late share each such frame's fix falls outside the gate, and
  // the estimate stays a shift behind the camera for that frame.
  PoseFilterParams on_time;
  on_time.late_share = 0.0;
  const RecordedRun behind = runRecordedLitWalk(on_time, kLitWalkDefaultResolution);
  CHECK(behind.rejected == 3);
  CHECK(behind.max_gap_m > 0.014);
}
