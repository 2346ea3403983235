#include "quadtrack/vision/vision_json.hpp"

#include <cmath>

namespace quadtrack::vision {

namespace {

nlohmann::json matrixJson(const Eigen::Matrix3d& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2)});
  return rows;
}

nlohmann::json numberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

}  // namespace

nlohmann::json detectionJson(const DetectionResult& result) {
  nlohmann::json objects = nlohmann::json::array();
  for (const DetectedObject& o : result.objects) {
    nlohmann::json j = {
        {"name", o.name},
        {"role", roleName(o.role)},
        {"partial", o.partial},
        {"split", o.split},
        {"circular", o.circular},
        {"pixel",
         {{"center", {o.center_px.x(), o.center_px.y()}},
          {"radius", o.radius_px},
          {"area", o.area_px},
          {"fit_rms", o.fit_rms_px},
          {"edge_points", o.edge_points}}},
        {"color", {{"hue", o.hue_deg}, {"saturation", o.saturation}, {"value", o.value}}},
    };
    if (o.world) {
      j["world"] = {{"center", {o.world->center_W.x(), o.world->center_W.y()}},
                    {"radius", o.world->radius_m},
                    {"fit_rms", o.world->fit_rms_m}};
    }
    objects.push_back(std::move(j));
  }
  return {{"image", {{"width", result.width_px}, {"height", result.height_px}}},
          {"objects", std::move(objects)},
          {"robot", robotPoseJson(result.robot)}};
}

nlohmann::json robotPoseJson(const RobotPose& pose) {
  if (!pose.found()) return nullptr;
  return {{"position", {pose.position.x(), pose.position.y()}},
          {"heading", pose.heading_rad},
          {"position_std", pose.position_std},
          {"heading_std", pose.heading_std_rad},
          {"marker", markerKindName(pose.marker)},
          {"frame", pose.on_floor ? "floor" : "image"}};
}

nlohmann::json calibrationJson(const CameraCalibration& c, const std::string& source) {
  const HomographyFitResult& f = c.fit;
  nlohmann::json j = {
      {"source", source},
      {"points", c.points.size()},
      {"inliers", f.inliers},
      {"outliers", f.outliers},
      {"rms_px", f.rms_px},
      {"max_px", f.max_px},
      {"opencv_rms_px", numberOrNull(c.opencv_rms_px)},
      {"opencv_max_px", numberOrNull(c.opencv_max_px)},
      {"H_image_floor", matrixJson(c.camera.H_image_floor)},
      {"H_stddev", f.covariance_ok ? matrixJson(f.H_stddev) : nlohmann::json()},
      {"sigma_px", f.covariance_ok ? nlohmann::json(f.sigma_px) : nlohmann::json()},
      {"floor_sigma_m", f.covariance_ok ? nlohmann::json(f.floor_sigma_m) : nlohmann::json()},
      {"image_size", c.camera.width_px > 0 ? nlohmann::json({c.camera.width_px, c.camera.height_px})
                                           : nlohmann::json()},
      {"ceres",
       {{"iterations", f.iterations}, {"termination", f.termination}, {"usable", f.usable}}},
  };
  if (c.camera.lens) {
    j["K"] = matrixJson(c.camera.lens->K);
    j["distortion"] = c.camera.lens->coeffs;
  }
  if (c.intrinsics_rms_px) {
    j["views"] = c.views;
    j["intrinsics_rms_px"] = *c.intrinsics_rms_px;
  } else if (c.camera.lens && f.covariance_ok) {
    j["distortion_stddev"] = {f.radial_stddev.x(), f.radial_stddev.y()};
  }
  return j;
}

}  // namespace quadtrack::vision
