#pragma once
// The floor homography H_image_floor (floor metres -> image pixels) fitted
// with Ceres: normalised linear (DLT) initialisation, geometric reprojection
// error in pixels, a Huber loss to find gross outliers, then least squares on
// the inliers (so that with clean points the estimate is the maximum-likelihood
// one, and its covariance is the usual one), optionally with OpenCV's radial
// lens terms k1, k2 fitted jointly from the same single view, or with a lens
// held fixed (from cv::calibrateCamera over several views).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/vision/camera.hpp"

namespace quadtrack::vision {

struct PointCorrespondence {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // observed, px
  Eigen::Vector2d p_W = Eigen::Vector2d::Zero();    // on the floor, m
};

struct FloorCalibrationData {
  std::vector<PointCorrespondence> points;
  int width_px = 0, height_px = 0;           // the image's; needed for the radial lens fit
  std::optional<LensDistortion> fixed_lens;  // held constant when given
};

struct HomographyFitParams {
  double loss_scale_px = 2.0;  // Huber: quadratic below, linear above
  // A point is an outlier when its residual after the robust fit exceeds
  // max(outlier_min_px, outlier_rms_factor * robust RMS), robust RMS =
  // median residual / sqrt(ln 2) (the RMS of 2-D Gaussian errors).
  double outlier_min_px = 3.0;
  double outlier_rms_factor = 5.0;
  // Fit k1, k2 of OpenCV's model jointly with H, with K = [[f, 0, cx], [0, f, cy], [0, 0, 1]]
  // fixed at the image centre and f = half the image diagonal (one view of a plane
  // cannot tell the focal length from k1). Not with a fixed lens.
  bool fit_radial_distortion = false;
  bool compute_covariance = true;
  int max_iterations = 200;
};

struct HomographyFitResult {
  // |H(2, 2)| = 1, the sign that puts the points in front of the camera (w > 0).
  Eigen::Matrix3d H_image_floor = Eigen::Matrix3d::Identity();
  std::optional<LensDistortion> lens;  // fitted or fixed
  std::vector<double> residuals_px;    // |predicted - observed| per point, outliers included
  std::vector<int> outliers;           // indices into the points
  int inliers = 0;
  double rms_px = 0.0, max_px = 0.0;  // over the inliers

  // Uncertainty (from ceres::Covariance, scaled by sigma_px^2 =
  // sum of squared residuals / (2 inliers - parameters)).
  bool covariance_ok = false;
  double sigma_px = 0.0;
  Eigen::Matrix3d H_stddev = Eigen::Matrix3d::Zero();       // of H's entries (H(2, 2) is exact)
  Eigen::Vector2d radial_stddev = Eigen::Vector2d::Zero();  // of k1, k2 when fitted
  // Largest 1-sigma floor position error over the inlier points caused by H's
  // uncertainty (lens terms held at their estimate) [m].
  double floor_sigma_m = 0.0;

  int iterations = 0;       // Ceres iterations, both stages
  std::string termination;  // Ceres' termination of the last stage
  bool usable = false;      // Summary::IsSolutionUsable() of every stage
};

/// Throws ParamError (key "points") for fewer than 4 correspondences, floor or
/// image points on one line, non-finite values, or a set that does not fix a
/// homography (e.g. 3 of 4 points on a line).
void checkCorrespondences(const std::vector<PointCorrespondence>& points);

/// The normalised DLT (Hartley): floor -> pixel, |H(2, 2)| = 1 with the points
/// in front. Lens terms ignored.
Eigen::Matrix3d linearHomography(const std::vector<PointCorrespondence>& points);

/// Throws ParamError for degenerate points (checkCorrespondences) or a
/// radial fit without an image size, and std::runtime_error when Ceres
/// does not return a usable solution.
HomographyFitResult fitFloorHomography(const FloorCalibrationData& data,
                                       const HomographyFitParams& params = {});

/// Reprojection residual |distort(H p_W) - pixel| of each point.
std::vector<double> reprojectionErrors(const CameraModel& camera,
                                       const std::vector<PointCorrespondence>& points);

}  // namespace quadtrack::vision
