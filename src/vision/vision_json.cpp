#include "quadtrack/vision/vision_json.hpp"

#include <array>
#include <cmath>
#include <optional>

#include "quadtrack/common/output_fields.hpp"
#include "quadtrack/io/output_json.hpp"

namespace quadtrack::vision {

namespace {

using outputs::field;
using outputs::object;

template <typename Archive>
void describeRobotPose(Archive& a, const RobotPose& pose) {
  a(field("position", pose.position).doc("the body centre"));
  a(field("heading", pose.heading_rad).in(-3.1415927, 3.1415927).unit("rad").doc("body +x"));
  a(field("position_std", pose.position_std).nonNegative().doc("1 sigma, per axis"));
  a(field("heading_std", pose.heading_std_rad).nonNegative().unit("rad"));
  a(field("marker", pose.marker));
  a(field("frame", std::string(pose.on_floor ? "floor" : "image"))
        .choices({"floor", "image"})
        .doc("floor: metres and floor radians (with a camera); image: pixels and image radians"));
}

template <typename Archive>
void describeObject(Archive& a, const DetectedObject& o) {
  a(field("name", o.name).doc("the palette class, or unknown"));
  a(field("role", o.role));
  a(field("partial", o.partial).doc("cut by the image border, or partly under another object"));
  a(field("split", o.split).doc("separated from a touching object of the same colour"));
  a(field("circular", o.circular).doc("its floor-facing edges fit one circle"));
  a(field("confidence", o.confidence).in(0, 1).doc("the largest share of the class vote"));
  a(field("votes", o.votes)
        .in(0, 1)
        .doc("Each palette class's share of the object's pixels (by hue), and 'unknown' for pixels of "
             "no class's hue."));
  a(object("pixel", [&](auto& p) {
    p(field("center", o.center_px).unit("px"));
    p(field("radius", o.radius_px).unit("px"));
    p(field("area", o.area_px).doc("pixels, holes filled"));
    p(field("fit_rms", o.fit_rms_px).unit("px").doc("of the edge points about their best circle"));
    p(field("edge_points", o.edge_points).doc("floor-facing edges the circle went through"));
  }));
  a(object("color", [&](auto& c) {
    c(field("hue", o.hue_deg).unit("deg"));
    c(field("saturation", o.saturation).doc("0-255"));
    c(field("value", o.value).doc("0-255"));
  }).doc("median colour of the blob's classified pixels"));
  const DetectedObject::World world = o.world.value_or(DetectedObject::World{});
  a(object("world", [&](auto& w) {
     w(field("center", world.center_W).unit("m"));
     w(field("radius", world.radius_m).unit("m"));
     w(field("fit_rms", world.fit_rms_m).unit("m"));
   })
        .when(o.world.has_value())
        .doc("the floor circle: with a camera, where the blob sees the floor"));
}

template <typename Archive>
void describeDetections(Archive& a, const DetectionResult& result) {
  a(object("image", [&](auto& i) {
    i(field("width", result.width_px).unit("px"));
    i(field("height", result.height_px).unit("px"));
  }));
  a(outputs::list("objects", result.objects, [](auto& o, const DetectedObject& d) { describeObject(o, d); })
        .doc("palette order, then largest first"));
  a(object("robot", [&](auto& r) { describeRobotPose(r, result.robot); })
        .nullUnless(result.robot.found())
        .doc("The robot's pose from its marker, or null when no complete marker is in view. With "
             "--camera floor metres and the heading of body +x from the floor's +x "
             "(counter-clockwise); without, pixels and the image angle atan2(dv, du). Standard "
             "deviations (1 sigma, position per axis) from the fit."));
}

template <typename Archive>
void describeCalibration(Archive& a, const CameraCalibration& c, const std::string& source) {
  const HomographyFitResult& f = c.fit;
  const bool covariance = f.covariance_ok;
  a(field("source", source).choices({"image", "images", "points"}).doc("what the fit was given"));
  a(field("points", c.points.size()).doc("correspondences of the floor view"));
  a(field("inliers", f.inliers).nonNegative());
  a(field("outliers", f.outliers).doc("indices into the points"));
  a(field("rms_px", f.rms_px).unit("px").doc("over the inliers"));
  a(field("max_px", f.max_px).unit("px").doc("over the inliers"));
  a(field("opencv_rms_px", c.opencv_rms_px).finiteOrNull().unit("px").doc("cv::findHomography's, on the same points; null when it failed"));
  a(field("opencv_max_px", c.opencv_max_px).finiteOrNull().unit("px"));
  a(field("H_image_floor", c.camera.H_image_floor).doc("floor [m] to image [px]"));
  a(field("H_stddev", f.H_stddev).nullUnless(covariance).doc("of H's entries; null without a covariance"));
  a(field("sigma_px", f.sigma_px).nullUnless(covariance).unit("px"));
  a(field("floor_sigma_m", f.floor_sigma_m).nullUnless(covariance).unit("m"));
  const std::array<int, 2> size{c.camera.width_px, c.camera.height_px};
  a(field("image_size", size).nullUnless(c.camera.width_px > 0).unit("px").doc("[width, height]; null when not known"));
  a(object("ceres", [&](auto& s) {
    s(field("iterations", f.iterations).doc("both stages"));
    s(field("termination", f.termination).doc("of the last stage"));
    s(field("usable", f.usable).doc("Summary::IsSolutionUsable() of every stage"));
  }));
  const LensDistortion lens = c.camera.lens.value_or(LensDistortion{});
  a(field("K", lens.K).when(c.camera.lens.has_value()).unit("px").doc("the intrinsics, with a lens"));
  a(field("distortion", lens.coeffs).when(c.camera.lens.has_value()).doc("k1, k2, p1, p2, k3 (OpenCV order)"));
  a(field("views", c.views).when(c.intrinsics_rms_px.has_value()).doc("several views: their count"));
  a(field("intrinsics_rms_px", c.intrinsics_rms_px.value_or(0.0))
        .when(c.intrinsics_rms_px.has_value())
        .unit("px")
        .doc("cv::calibrateCamera's RMS reprojection error over the views"));
  a(field("distortion_stddev", f.radial_stddev)
        .when(!c.intrinsics_rms_px && c.camera.lens && covariance)
        .doc("of k1, k2 of the single-view radial fit"));
}

}  // namespace

nlohmann::json detectionJson(const DetectionResult& result) {
  return io::outputJson([&](auto& a) { describeDetections(a, result); });
}

nlohmann::json robotPoseJson(const RobotPose& pose) {
  if (!pose.found()) return nullptr;
  return io::outputJson([&](auto& a) { describeRobotPose(a, pose); });
}

nlohmann::json calibrationJson(const CameraCalibration& c, const std::string& source) {
  return io::outputJson([&](auto& a) { describeCalibration(a, c, source); });
}

std::vector<io::OutputFormat> outputFormats() {
  return {
      {"detect", "quadtrack detect --json / detections.json",
       "The palette's objects found in an image (docs/commands/vision.md); world is present with "
       "--camera.",
       [] {
         const DetectionResult result;
         return io::OutputSchema::described([&](io::OutputSchema& a) { describeDetections(a, result); });
       }},
      {"calibrate-camera", "quadtrack calibrate camera --json",
       "The floor homography fitted to chessboard corners or point pairs (docs/commands/vision.md).",
       [] {
         const CameraCalibration calibration;
         return io::OutputSchema::described(
             [&](io::OutputSchema& a) { describeCalibration(a, calibration, "image"); });
       }},
  };
}

}  // namespace quadtrack::vision
