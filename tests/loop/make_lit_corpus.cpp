// Writes the lit corpus of tests/data/vision/lit/ (docs/commands/vision.md
// "The lit corpus"): a dozen frames of the MuJoCo-lit arena through
// camera.yaml with palette.yaml, JPEG, each with its ground truth JSON.
// Usage: make_lit_corpus DIR   (DIR holds camera.yaml and palette.yaml)
// Not a test: the corpus is committed, and the tests read it.
#include <cstdio>
#include <exception>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "quadtrack/io/files.hpp"
#include "quadtrack/loop/lit_arena.hpp"
#include "quadtrack/vision/vision_config.hpp"

using namespace quadtrack;
using namespace quadtrack::loop;

namespace {

struct Frame {
  const char* name;
  LitArenaParams params;
  LitScene scene;
};

const vision::ColorClass& named(const vision::Palette& p, const std::string& name) {
  for (const vision::ColorClass& c : p.classes)
    if (c.name == name) return c;
  throw std::runtime_error("no class " + name);
}

LitObject object(const vision::Palette& p, const std::string& name, Eigen::Vector2d c, double r) {
  const vision::ColorClass& k = named(p, name);
  LitObject o;
  o.name = k.name;
  o.role = k.role;
  o.shape = k.shape == vision::ObjectShape::kBall ? physics::ArenaShape::kBall : physics::ArenaShape::kCylinder;
  o.center_W_m = c;
  o.radius_m = r;
  o.height_m = 0.002;
  o.color = vision::classColor(k);
  return o;
}

// An object of no palette class: magenta, between blue and red.
LitObject offPalette(Eigen::Vector2d c, double r) {
  LitObject o;
  o.name = "magenta (off-palette)";
  o.role = vision::Role::kUnknown;
  o.shape = physics::ArenaShape::kBall;
  o.center_W_m = c;
  o.radius_m = r;
  o.color = {210, 50, 200};
  return o;
}

LitArenaParams light(double height, double kelvin, Eigen::Vector2d offset, std::uint64_t seed) {
  LitArenaParams p;
  p.light_height_m = height;
  p.colour_temperature_K = kelvin;
  p.light_offset_W_m = offset;
  p.seed = seed;
  p.noise_sigma = 2.0;
  p.blur_px = 0.6;
  return p;
}

LitRobot robot(Eigen::Vector2d p, double heading) { return LitRobot{p, heading, 0.09, 0.002}; }

std::vector<Frame> frames(const vision::Palette& p) {
  std::vector<Frame> f;
  const Eigen::Vector2d side(-1.2, -0.8);
  // 1-2: a high neutral lamp, then the same scene under a low warm one.
  LitScene base;
  base.objects = {object(p, "red", {1.4, 1.2}, 0.1), object(p, "orange", {2.6, 1.0}, 0.1),
                  object(p, "green", {2.9, 2.0}, 0.1)};
  base.robot = robot({1.3, 2.1}, 0.3);
  f.push_back({"high_neutral", light(5.0, 5000, side, 1), base});
  f.push_back({"low_warm", light(1.2, 2700, side, 2), base});
  // 3: a low cool lamp from the other side.
  // (Not over an object: a lamp 1 m up blows a disc below it out to white.)
  f.push_back({"low_cool", light(1.0, 9000, Eigen::Vector2d(1.2, -0.9), 3), base});
  // 4: touching red and orange balls, touching orange balls, under a warm lamp.
  LitScene touching;
  touching.objects = {object(p, "red", {1.5, 1.5}, 0.1), object(p, "orange", {1.7, 1.5}, 0.1),
                      object(p, "orange", {2.5, 1.2}, 0.09), object(p, "orange", {2.5, 1.38}, 0.09),
                      object(p, "green", {2.8, 2.2}, 0.1)};
  touching.robot = robot({1.2, 2.2}, -1.0);
  f.push_back({"touching_warm", light(2.0, 3200, side, 4), touching});
  f.push_back({"touching_cool_low", light(1.1, 7500, Eigen::Vector2d(0.9, -1.0), 5), touching});
  // 6: the robot's marker in a ball's shadow (the lamp low, behind the ball).
  LitScene shadowed;
  shadowed.objects = {object(p, "red", {1.9, 1.6}, 0.12), object(p, "green", {2.9, 1.0}, 0.1)};
  shadowed.robot = robot({2.2, 1.75}, 0.6);
  f.push_back({"marker_in_shadow", light(0.8, 4000, Eigen::Vector2d(-1.0, -0.5), 6), shadowed});
  // 7: an off-palette ball beside the palette's.
  LitScene unknown = base;
  unknown.objects.push_back(offPalette({2.0, 1.7}, 0.1));  // hue 303 degrees
  f.push_back({"off_palette", light(3.0, 5500, side, 7), unknown});
  // 8: a ball lying over the goal disc's edge: the disc is partly hidden.
  LitScene covered;
  covered.objects = {object(p, "green", {2.0, 1.5}, 0.12), object(p, "red", {2.12, 1.6}, 0.08),
                     object(p, "orange", {1.2, 1.0}, 0.1)};
  covered.robot = robot({2.8, 2.1}, 2.4);
  f.push_back({"covered_goal", light(2.5, 4500, side, 8), covered});
  // 9-12: random arenas, lamps high and low, warm and cool.
  std::mt19937 rng(20);
  std::uniform_real_distribution<double> x(0.9, 3.1), y(0.8, 2.2), r(0.07, 0.12);
  const char* names[] = {"random_a", "random_b", "random_c", "random_d"};
  const double heights[] = {4.0, 1.3, 2.5, 0.9}, kelvins[] = {6500, 3000, 8000, 3500};
  const std::string classes[] = {"red", "orange", "red", "orange", "green"};
  for (int k = 0; k < 4; ++k) {
    LitScene s;
    std::vector<std::pair<Eigen::Vector2d, double>> placed;
    // The draws in the order that made the committed corpus (gcc's right-to-left
    // arguments, common/random.hpp): the heading, then x and y; a ball's y before its x.
    const double heading_rad = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    const double robot_x_m = x(rng);
    const double robot_y_m = y(rng);
    s.robot = robot({robot_x_m, robot_y_m}, heading_rad);
    placed.emplace_back(s.robot->p_W_m, 0.4);
    for (const std::string& c : classes) {
      for (int attempt = 0; attempt < 100; ++attempt) {
        const double at_y_m = y(rng);
        const Eigen::Vector2d at(x(rng), at_y_m);
        const double radius = r(rng);
        bool clear = true;
        for (const auto& [q, rq] : placed) clear = clear && (q - at).norm() > rq + radius + 0.05;
        if (!clear) continue;
        s.objects.push_back(object(p, c, at, radius));
        placed.emplace_back(at, radius);
        break;
      }
    }
    const double a = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    f.push_back({names[k], light(heights[k], kelvins[k], 1.3 * Eigen::Vector2d(std::cos(a), std::sin(a)),
                                 static_cast<std::uint64_t>(10 + k)),
                 s});
  }
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_lit_corpus DIR\n");
    return 2;
  }
  try {
    const std::string dir = argv[1];
    const vision::CameraModel camera = vision::loadCamera(dir + "/camera.yaml");
    const vision::Palette palette = vision::loadPalette(dir + "/palette.yaml");
    for (const Frame& frame : frames(palette)) {
      LitArenaRenderer renderer(camera, palette, frame.scene, frame.params);
      const LitFrame lit = renderer.render(true);
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", lit.bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 92});
      io::writeFileAtomic(dir + "/" + frame.name + ".jpg", std::string(jpeg.begin(), jpeg.end()));
      io::writeFileAtomic(dir + "/" + frame.name + ".json",
                          litFrameTruthJson(lit, renderer.pinhole(), frame.params).dump(1) + "\n");
      std::printf("%s: %zu objects\n", frame.name, lit.objects.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_lit_corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
