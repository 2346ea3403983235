#pragma once
// The arena under a real light, drawn by MuJoCo's own renderer offscreen
// through EGL (as offscreen.hpp): balls and cylinders of given colours on a
// textured floor, one lamp at a chosen place and colour (several shadow-casting
// lights on a small disc, so that shadows have a penumbra), specular
// highlights, and a pinhole camera at a given pose. The model and the GL
// context are made once; objects are mocap bodies that move between frames.
// What the ceiling camera's lens and sensor add is quadtrack::loop's
// (lit_arena.hpp): this layer knows nothing of cameras files or palettes.
//
// Frames and units: W the floor frame (z up, floor at z = 0), metres; the
// camera frame C has x right, y down, z along the optical axis (OpenCV's);
// colours linear RGB in [0, 1].

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/physics/offscreen.hpp"

namespace quadtrack::physics {

enum class ArenaShape { kBall, kCylinder };
inline constexpr std::array<fields::EnumName<ArenaShape>, 2> kArenaShapeNames{{
    {ArenaShape::kBall, "ball"}, {ArenaShape::kCylinder, "cylinder"}}};
constexpr const auto& enumNames(ArenaShape) { return kArenaShapeNames; }

/// Its name in kArenaShapeNames: "ball", "cylinder".
const char* arenaShapeName(ArenaShape shape);

struct ArenaObject {
  ArenaShape shape = ArenaShape::kCylinder;
  Eigen::Vector2d center_W_m = Eigen::Vector2d::Zero();  // contact point on the floor
  double radius_m = 0.1;
  double height_m = 0.004;  // a cylinder's height (a ball's is 2 radius_m) [m]
  Eigen::Vector3d rgb = Eigen::Vector3d(0.9, 0.1, 0.1);  // diffuse reflectance
  double specular = 0.5;   // MuJoCo material specular, [0, 1]
  double shininess = 0.5;  // MuJoCo material shininess, [0, 1]
};

struct ArenaLight {
  Eigen::Vector3d p_W_m = Eigen::Vector3d(3.0, 3.0, 3.0);  // the lamp
  Eigen::Vector3d aim_W_m = Eigen::Vector3d(5.0, 5.0, 0.0);  // where its cone points
  Eigen::Vector3d rgb = Eigen::Vector3d::Ones();  // colour x intensity at the distance to aim_W_m
  Eigen::Vector3d ambient_rgb = Eigen::Vector3d::Constant(0.25);  // light from everywhere (fills shadows)
  double specular = 0.4;     // the lamp's specular intensity, [0, 1]
  double radius_m = 0.1;     // the lamp's size: its light comes from 4 points on this disc
  bool shadows = true;
};

struct ArenaFloor {
  Eigen::Vector3d rgb = Eigen::Vector3d(0.80, 0.79, 0.76);  // a not quite white floor
  double tile_contrast = 0.03;  // checker tiles differ by this fraction of rgb
  double tile_m = 0.5;          // tile side [m]
  double speckle = 0.15;        // share of texels marked darker (grain), [0, 1]
  double half_size_m = 30.0;
};

/// A pinhole view, square pixels, principal point at the image centre
/// ((width - 1) / 2, (height - 1) / 2) as MuJoCo's cameras have it.
struct ArenaView {
  int width = 640, height = 480;  // [px], at most kMaxArenaView
  double f_px = 500.0;            // focal length [px]
  Eigen::Matrix3d R_CW = Eigen::Matrix3d::Identity();  // W -> C axes
  Eigen::Vector3d p_W_camera_m = Eigen::Vector3d(0.0, 0.0, 5.0);
};

constexpr int kMaxArenaView = 2560;  // px, the offscreen buffer's side

struct ArenaSpec {
  std::vector<ArenaObject> objects;
  ArenaLight light;
  ArenaFloor floor;
  ArenaView view;
};

/// Throws std::invalid_argument naming the field ("objects[2].radius_m",
/// "view.width", "light.p_W_m") for a non-finite or out-of-range value, a
/// light below the floor, a view larger than kMaxArenaView.
void validate(const ArenaSpec& spec);

/// The MJCF of the arena (MuJoCo 2.2): bodies "object<i>" (mocap), lights
/// "lamp<k>", camera "ceiling", geom "floor".
std::string arenaMjcf(const ArenaSpec& spec);

class ArenaRenderer {
 public:
  /// Builds the model and the EGL/MuJoCo contexts. Throws std::invalid_argument
  /// (validate) and std::runtime_error when MuJoCo refuses the model or
  /// offscreen rendering cannot work here.
  explicit ArenaRenderer(const ArenaSpec& spec);
  ~ArenaRenderer();
  ArenaRenderer(const ArenaRenderer&) = delete;
  ArenaRenderer& operator=(const ArenaRenderer&) = delete;

  std::size_t objectCount() const;
  /// Moves object i (its contact point) and turns it about W's z axis.
  void setObjectPose(std::size_t i, const Eigen::Vector2d& center_W_m, double yaw_rad = 0.0);
  /// Hides or shows object i (an object out of the scene).
  void setObjectVisible(std::size_t i, bool visible);

  /// The frame (rows top to bottom).
  RgbImage render();
  /// A label image (row-major, top to bottom), as cv::connectedComponents
  /// numbers regions: 1 + i where object i is seen, 0 where the floor is.
  /// MuJoCo's segmentation rendering, no light, no multisampling.
  std::vector<int> renderObjectLabels();

  const ArenaView& view() const;
  /// "EGL x.y, <OpenGL renderer>".
  const std::string& description() const { return description_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace quadtrack::physics
