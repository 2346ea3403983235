#pragma once
// Ceres residuals of the floor homography fit (STYLE.md §5: small functors
// with Create()). The homography is estimated in Hartley-normalised
// coordinates, H_n = T_image * H * T_floor^-1 with H_n(2, 2) = 1, so that its
// eight parameters are of order one; residuals are in pixels.

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

#include "quadtrack/vision/camera.hpp"

namespace quadtrack::vision {

/// Similarity x -> (x - origin) / scale that centres points at their mean and
/// makes their mean distance sqrt(2) (Hartley).
struct Normalization {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double scale = 1.0;

  Eigen::Vector2d apply(const Eigen::Vector2d& x) const { return (x - origin) / scale; }
  Eigen::Matrix3d matrix() const;         // the forward map, homogeneous
  Eigen::Matrix3d inverseMatrix() const;  // its inverse
};

/// Ideal pixel (px) of a normalised floor point through the 8 parameters h of H_n.
template <typename T>
void idealPixel(const T* h, const Eigen::Vector2d& floor_n, const Normalization& image, T* u,
                T* v) {
  const T x(floor_n.x()), y(floor_n.y());
  const T w = h[6] * x + h[7] * y + T(1.0);
  *u = (h[0] * x + h[1] * y + h[2]) / w * image.scale + image.origin.x();
  *v = (h[3] * x + h[4] * y + h[5]) / w * image.scale + image.origin.y();
}

/// Predicted minus observed pixel with an ideal (distortion-free) camera.
struct FloorReprojectionError {
  FloorReprojectionError(const Eigen::Vector2d& pixel, const Eigen::Vector2d& floor_n,
                         const Normalization& image)
      : pixel_(pixel), floor_n_(floor_n), image_(image) {}

  template <typename T>
  bool operator()(const T* h, T* residual) const {
    T u, v;
    idealPixel(h, floor_n_, image_, &u, &v);
    residual[0] = u - pixel_.x();
    residual[1] = v - pixel_.y();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& pixel, const Eigen::Vector2d& floor_n,
                                     const Normalization& image) {
    return new ceres::AutoDiffCostFunction<FloorReprojectionError, 2, 8>(
        new FloorReprojectionError(pixel, floor_n, image));
  }

 private:
  Eigen::Vector2d pixel_, floor_n_;
  Normalization image_;
};

/// The same through OpenCV's lens model with intrinsics K (fixed): the second
/// parameter block is (k1, k2, p1, p2, k3).
struct DistortedFloorReprojectionError {
  DistortedFloorReprojectionError(const Eigen::Vector2d& pixel, const Eigen::Vector2d& floor_n,
                                  const Normalization& image, const Eigen::Matrix3d& K)
      : pixel_(pixel), floor_n_(floor_n), image_(image), K_(K) {}

  template <typename T>
  bool operator()(const T* h, const T* coeffs, T* residual) const {
    T u, v;
    idealPixel(h, floor_n_, image_, &u, &v);
    const T x = (u - K_(0, 2)) / K_(0, 0), y = (v - K_(1, 2)) / K_(1, 1);
    T x_d, y_d;
    distortNormalized(coeffs, x, y, &x_d, &y_d);
    residual[0] = x_d * K_(0, 0) + K_(0, 2) - pixel_.x();
    residual[1] = y_d * K_(1, 1) + K_(1, 2) - pixel_.y();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& pixel, const Eigen::Vector2d& floor_n,
                                     const Normalization& image, const Eigen::Matrix3d& K) {
    return new ceres::AutoDiffCostFunction<DistortedFloorReprojectionError, 2, 8, 5>(
        new DistortedFloorReprojectionError(pixel, floor_n, image, K));
  }

 private:
  Eigen::Vector2d pixel_, floor_n_;
  Normalization image_;
  Eigen::Matrix3d K_;
};

}  // namespace quadtrack::vision
