#include "quadtrack/vision/summary.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "quadtrack/io/input_error.hpp"
#include "quadtrack/vision/image_io.hpp"

namespace quadtrack::vision {

std::string detectionReport(const std::string& image, const DetectionResult& r) {
  std::ostringstream out;
  out << "detect: " << r.objects.size() << " objects in " << image << " (" << r.width_px << "x"
      << r.height_px << ")\n";
  out << std::fixed;
  for (const DetectedObject& o : r.objects) {
    out << "  " << std::setw(8) << std::left << roleName(o.role) << std::right << " '" << o.name
        << "': pixel (" << std::setprecision(2) << o.center_px.x() << ", " << o.center_px.y()
        << ") r " << o.radius_px << " px, area " << o.area_px << " px2";
    if (o.world)
      out << "; floor (" << std::setprecision(4) << o.world->center_W.x() << ", "
          << o.world->center_W.y() << ") m r " << o.world->radius_m << " m";
    if (o.partial) out << "; partial";
    if (o.split) out << "; split from a touching one";
    if (!o.circular) out << "; not a disc (the circle holds it)";
    out << "\n";
  }
  const RobotPose& p = r.robot;
  if (p.found()) {
    const bool m = p.on_floor;
    out << "  robot pose (" << markerKindName(p.marker) << "): " << std::setprecision(m ? 4 : 2)
        << (m ? "floor (" : "pixel (") << p.position.x() << ", " << p.position.y()
        << (m ? ") m" : ") px") << " +- " << std::setprecision(m ? 5 : 3) << p.position_std
        << ", heading " << std::setprecision(2) << p.heading_rad * 180.0 / M_PI << " deg +- "
        << std::setprecision(3) << p.heading_std_rad * 180.0 / M_PI
        << (m ? " (from floor +x)" : " (image angle)") << "\n";
  } else {
    out << "  robot pose: none (" << p.message << ")\n";
  }
  return out.str();
}

std::string calibrationReport(const CameraCalibration& c) {
  const HomographyFitResult& f = c.fit;
  std::ostringstream out;
  out << "calibrate camera: " << c.points.size() << " points";
  if (c.intrinsics_rms_px)
    out << " (first of " << c.views << " views; cv::calibrateCamera RMS " << *c.intrinsics_rms_px
        << " px over all)";
  out << "\n  Ceres fit" << (c.camera.lens ? " (with lens distortion)" : "") << ": RMS " << f.rms_px
      << " px, worst " << f.max_px << " px over " << f.inliers << " inliers";
  if (!f.outliers.empty()) out << "; " << f.outliers.size() << " outliers left out";
  out << "\n  cv::findHomography on the same points: RMS " << c.opencv_rms_px << " px, worst "
      << c.opencv_max_px << " px\n";
  if (f.covariance_ok)
    out << "  residual sigma " << f.sigma_px << " px; floor position uncertainty (1 sigma, from H) "
        << "up to " << f.floor_sigma_m << " m\n";
  out << "  H_image_floor:";
  for (int r = 0; r < 3; ++r) {
    out << (r ? ", [" : " [[");
    for (int k = 0; k < 3; ++k) out << (k ? ", " : "") << c.camera.H_image_floor(r, k);
    out << "]";
  }
  out << "]\n";
  if (c.camera.lens) {
    out << "  distortion (k1, k2, p1, p2, k3):";
    for (double k : c.camera.lens->coeffs) out << " " << k;
    out << "\n";
  }
  return out.str();
}

BoardView readBoardView(const std::string& path, const BoardSpec& board) {
  const cv::Mat gray = readGrayImage(path);
  const auto corners = findChessboard(gray, board);
  if (!corners)
    throw io::InputError(path, "no chessboard of " + std::to_string(board.cols) + "x" +
                                   std::to_string(board.rows) +
                                   " inner corners found (--board COLSxROWS counts inner corners)");
  return {gray.cols, gray.rows, *corners};
}

std::string RenderSummary::fullReport() const {
  std::ostringstream s;
  s << "render: wrote " << file << " (" << width_px << "x" << height_px << "), " << discs << " discs";
  if (arucos > 0) s << " and " << arucos << " ArUco marker";
  if (outside > 0) s << ", " << outside << " of them centred outside the image";
  s << "\n";
  return s.str();
}

RenderSummary renderToFile(const std::string& file, const CameraModel& camera, const Scene& scene,
                           const RenderParams& params) {
  writeImage(file, renderScene(camera, scene, params));
  RenderSummary r;
  r.file = file;
  r.width_px = camera.width_px;
  r.height_px = camera.height_px;
  r.discs = scene.discs.size();
  r.arucos = scene.arucos.size();
  std::vector<Eigen::Vector2d> centres;
  for (const SceneDisc& d : scene.discs) centres.push_back(d.center_W);
  for (const SceneAruco& a : scene.arucos) centres.push_back(a.center_W);
  for (const Eigen::Vector2d& c : centres) {
    const auto p = floorToPixel(camera, c);
    if (!p || p->x() < 0 || p->y() < 0 || p->x() > camera.width_px - 1 ||
        p->y() > camera.height_px - 1)
      ++r.outside;
  }
  return r;
}

}  // namespace quadtrack::vision
