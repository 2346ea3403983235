// The CLI contract of docs/commands/vision.md: detect, calibrate camera, render, run --image.

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "quadtrack/io/config.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/render.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "support/cli_runner.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using quadtrack::test::freshDir;
using quadtrack::test::checkBadInput;
namespace fs = std::filesystem;

namespace {

const std::string kCamera =
    std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/ceiling_camera.yaml";
const std::string kScenario =
    std::string(QUADTRACK_TEST_DATA_DIR) + "/../../examples/config/paper_scenario.yaml";
const std::string kBoard = test::kVisionData + "/left01.jpg";

std::string write(const fs::path& path, const std::string& content) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << content;
  return path.string();
}

// The paper's arena through the example camera, at sigma = 2 (rendered once).
const std::string& paperArena() {
  static const std::string path = [] {
    const fs::path dir = freshDir("vision_arena");
    const std::string out = (dir / "arena.png").string();
    fs::create_directories(dir);
    const auto o = test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out", out,
                              "--noise", "2", "--seed", "1"});
    REQUIRE(o.code == 0);
    return out;
  }();
  return path;
}

// An image of `discs` through the example camera.
std::string renderDiscs(const std::string& name, const std::vector<vision::SceneDisc>& discs) {
  const fs::path dir = freshDir("vision_" + name);
  fs::create_directories(dir);
  const std::string out = (dir / "image.png").string();
  vision::RenderParams p;
  p.noise_sigma = 2.0;
  vision::writeImage(out, vision::renderScene(vision::loadCamera(kCamera), discs, p));
  return out;
}

}  // namespace

TEST_CASE(
    "render then detect --json: the contract's fields, and the paper's world back within 1 cm") {
  const auto o = test::cli({"detect", "--image", paperArena(), "--camera", kCamera, "--json"});
  REQUIRE(o.code == 0);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["image"]["width"] == 1280);
  CHECK(j["image"]["height"] == 960);
  const Scenario s = io::loadScenario(kScenario);
  REQUIRE(j["objects"].size() == s.obstacles.size() + 3);
  for (const nlohmann::json& obj : j["objects"]) {
    for (const char* key : {"name", "role", "partial"}) CHECK(obj.contains(key));
    CHECK(obj["partial"] == false);
    CHECK(obj["pixel"]["center"].size() == 2);
    CHECK(obj["pixel"]["radius"].get<double>() > 5.0);
    CHECK(obj["pixel"]["area"].get<int>() > 150);
    const Eigen::Vector2d c(obj["world"]["center"][0].get<double>(),
                            obj["world"]["center"][1].get<double>());
    const double r = obj["world"]["radius"].get<double>();
    if (obj["role"] == "obstacle") {
      double nearest = INFINITY;
      for (const CircleObstacle& ob : s.obstacles)
        nearest = std::min(nearest, (ob.center_W - c).norm());
      CHECK(nearest < 0.01);
      CHECK(std::abs(r - 0.25) < 0.01);
    } else if (obj["role"] == "heading") {
      CHECK((s.start_W + Eigen::Vector2d(0.3, 0.0) - c).norm() < 0.01);
      CHECK(std::abs(r - 0.105) < 0.01);
    } else {
      CHECK(((obj["role"] == "goal" ? s.goal_W : s.start_W) - c).norm() < 0.01);
      CHECK(std::abs(r - 0.15) < 0.01);
    }
  }
  // The robot's pose from its two discs (rendered at heading 0).
  const nlohmann::json& robot = j["robot"];
  REQUIRE(robot.is_object());
  CHECK(robot["marker"] == "discs");
  CHECK(robot["frame"] == "floor");
  const Eigen::Vector2d p(robot["position"][0].get<double>(), robot["position"][1].get<double>());
  CHECK((p - s.start_W).norm() < 0.003);
  CHECK(std::abs(robot["heading"].get<double>()) < 0.5 * M_PI / 180.0);
  CHECK(robot["position_std"].get<double>() > 0.0);
  CHECK(robot["position_std"].get<double>() < 0.003);
  CHECK(robot["heading_std"].get<double>() > 0.0);
  // Without a camera there are no floor coordinates.
  const auto pixels_only = test::cli({"detect", "--image", paperArena(), "--json"});
  REQUIRE(pixels_only.code == 0);
  CHECK_FALSE(nlohmann::json::parse(pixels_only.out)["objects"][0].contains("world"));
}

TEST_CASE("detect --overlay writes a picture of the image's size") {
  const fs::path dir = freshDir("vision_overlay");
  fs::create_directories(dir);
  const std::string overlay = (dir / "overlay.png").string();
  const auto o = test::cli(
      {"detect", "--image", test::kVisionData + "/detect_blob.png", "--overlay", overlay});
  REQUIRE(o.code == 0);
  CHECK(o.out.find("goal     'green'") != std::string::npos);
  const cv::Mat picture = cv::imread(overlay);
  CHECK(picture.cols == 541);
  CHECK(picture.rows == 760);
}

TEST_CASE("calibrate camera --image: the fit, its OpenCV comparison and a camera file") {
  const fs::path dir = freshDir("vision_calibrate");
  fs::create_directories(dir);
  const std::string out = (dir / "camera.yaml").string();
  const auto o = test::cli({"calibrate", "camera", "--image", kBoard, "--board", "9x6", "--square",
                            "0.025", "--distortion", "--out", out, "--json"});
  REQUIRE(o.code == 0);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["points"] == 54);
  CHECK(j["rms_px"].get<double>() < 0.35);
  CHECK(j["max_px"].get<double>() >= j["rms_px"].get<double>());
  CHECK(j["opencv_rms_px"].get<double>() > 2.0 * j["rms_px"].get<double>());
  CHECK(j["H_image_floor"].size() == 3);
  CHECK(j["H_image_floor"][2].size() == 3);
  CHECK(j["distortion"].size() == 5);
  const vision::CameraModel camera = vision::loadCamera(out);
  CHECK(camera.width_px == 640);
  REQUIRE(camera.lens.has_value());
  CHECK(camera.lens->coeffs[0] == j["distortion"][0].get<double>());
  CHECK(camera.H_image_floor(0, 1) == j["H_image_floor"][0][1].get<double>());

  const auto text = test::cli({"calibrate", "camera", "--image", kBoard, "--square", "0.025"});
  REQUIRE(text.code == 0);
  CHECK(text.out.find("cv::findHomography on the same points") != std::string::npos);
}

TEST_CASE("calibrate camera --images: K and distortion from all views") {
  std::vector<std::string> args = {"calibrate", "camera", "--square",
                                   "0.025",     "--json", "--images"};
  for (int k = 1; k <= 6; ++k)
    args.push_back(test::kVisionData + "/left0" + std::to_string(k) + ".jpg");
  const auto o = test::cli(args);
  REQUIRE(o.code == 0);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["K"].size() == 3);
  CHECK(j["K"][0][0].get<double>() == doctest::Approx(535.0).epsilon(0.02));
  CHECK(j["distortion"].size() == 5);
  CHECK(j["views"] == 6);
  CHECK(j["rms_px"].get<double>() < 0.3);
  CHECK(j.contains("opencv_rms_px"));
}

TEST_CASE("calibrate camera --points: correspondences from a CSV, with outliers named") {
  const vision::CameraModel truth = vision::loadCamera(kCamera);
  std::string csv = "u,v,x,y\n";
  int row = 0;
  for (double x = 0.0; x <= 10.0; x += 2.5) {
    for (double y = 0.0; y <= 10.0; y += 2.5, ++row) {
      Eigen::Vector2d px = *vision::floorToPixel(truth, {x, y});
      if (row == 7) px.x() += 60.0;  // a mistyped pixel
      csv += std::to_string(px.x()) + "," + std::to_string(px.y()) + "," + std::to_string(x) + "," +
             std::to_string(y) + "\n";
    }
  }
  const fs::path dir = freshDir("vision_points");
  const std::string points = write(dir / "points.csv", csv);
  const std::string out = (dir / "camera.yaml").string();
  const auto o = test::cli({"calibrate", "camera", "--points", points, "--image-size", "1280x960",
                            "--out", out, "--json"});
  REQUIRE(o.code == 0);
  const nlohmann::json j = nlohmann::json::parse(o.out);
  CHECK(j["points"] == 25);
  CHECK(j["outliers"] == nlohmann::json::array({7}));
  CHECK(j["rms_px"].get<double>() < 0.01);  // the CSV's 6 decimals
  const vision::CameraModel camera = vision::loadCamera(out);
  CHECK((*vision::floorToPixel(camera, {3.0, 4.0}) - *vision::floorToPixel(truth, {3.0, 4.0}))
            .norm() < 0.01);
}

TEST_CASE("run --image: detect, floor world, plan, step, track, and the pictures") {
  const fs::path dir = freshDir("vision_run");
  const auto o = test::cli(
      {"run", "--image", paperArena(), "--camera", kCamera, "--out", dir.string(), "--no-figures",
       "--no-walk"});
  REQUIRE(o.code == 0);
  for (const char* f :
       {"overlay.png", "plan_overlay.png", "detections.json", "detected_scenario.yaml", "path.csv",
        "steps.csv", "leg_step.csv", "summary.json"}) {
    CHECK_MESSAGE(fs::exists(dir / f), f);
  }
  std::ifstream in(dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  CHECK(s["plan"]["status"] == "reached");
  CHECK(s["vision"]["detections"]["objects"].size() == 6);
  CHECK(s["vision"]["detections"]["robot"]["marker"] == "discs");
  const Scenario truth = io::loadScenario(kScenario);
  const Scenario seen = io::loadScenario((dir / "detected_scenario.yaml").string());
  CHECK((seen.start_W - truth.start_W).norm() < 0.01);
  CHECK((seen.goal_W - truth.goal_W).norm() < 0.01);
  CHECK(seen.obstacles.size() == 3);
  CHECK(seen.planner.max_step_m == truth.planner.max_step_m);
  CHECK(o.out.find("image: 3 obstacles") != std::string::npos);
}

TEST_CASE("render --robot-heading then detect: the pose of both markers, in metres and pixels") {
  const fs::path dir = freshDir("vision_pose");
  fs::create_directories(dir);
  const Scenario s = io::loadScenario(kScenario);
  const std::string aruco = write(dir / "aruco.yaml", R"(palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
  - {name: green, role: goal, hue: [100, 170], saturation: [120, 255], value: [80, 255]}
robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 3, side_m: 0.3}
)");
  for (const std::string& palette : {std::string(), aruco}) {
    for (const double heading : {2.0, -2.5}) {
      CAPTURE(palette);
      CAPTURE(heading);
      const std::string image = (dir / "pose.png").string();
      std::vector<std::string> args = {"render",
                                       "--scenario",
                                       kScenario,
                                       "--camera",
                                       kCamera,
                                       "--out",
                                       image,
                                       "--noise",
                                       "2",
                                       "--robot-heading",
                                       std::to_string(heading)};
      if (!palette.empty()) args.insert(args.end(), {"--palette", palette});
      REQUIRE(test::cli(args).code == 0);
      std::vector<std::string> detect = {"detect", "--image", image, "--camera", kCamera, "--json"};
      if (!palette.empty()) detect.insert(detect.end(), {"--palette", palette});
      const auto o = test::cli(detect);
      REQUIRE(o.code == 0);
      const nlohmann::json robot = nlohmann::json::parse(o.out)["robot"];
      REQUIRE(robot.is_object());
      CHECK(robot["marker"] == (palette.empty() ? "discs" : "aruco"));
      const Eigen::Vector2d p(robot["position"][0].get<double>(),
                              robot["position"][1].get<double>());
      CHECK((p - s.start_W).norm() < 0.003);
      CHECK(std::abs(std::remainder(robot["heading"].get<double>() - heading, 2 * M_PI)) <
            0.5 * M_PI / 180.0);
      // Without a camera: the pixel and the image angle.
      detect.erase(detect.begin() + 3, detect.begin() + 5);
      const auto px = test::cli(detect);
      REQUIRE(px.code == 0);
      const nlohmann::json image_robot = nlohmann::json::parse(px.out)["robot"];
      REQUIRE(image_robot.is_object());
      CHECK(image_robot["frame"] == "image");
      const Eigen::Vector2d start_px =
          *vision::floorToPixel(vision::loadCamera(kCamera), s.start_W);
      CHECK((Eigen::Vector2d(image_robot["position"][0].get<double>(),
                             image_robot["position"][1].get<double>()) -
             start_px)
                .norm() < 1.0);
    }
  }
  // The text output names the pose.
  const auto text = test::cli({"detect", "--image", paperArena(), "--camera", kCamera});
  CHECK(text.out.find("robot pose (discs): floor (") != std::string::npos);
  // Bad input: a dictionary OpenCV does not have, a marker side <= 0.
  const std::string bad_dict = write(dir / "bad_dict.yaml", R"(palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
robot_marker: {type: aruco, dictionary: DICT_3X3_10, id: 0, side_m: 0.2}
)");
  checkBadInput(test::cli({"detect", "--image", paperArena(), "--palette", bad_dict}),
                "bad_dict.yaml:3: key 'robot_marker.dictionary': expected one of OpenCV's ArUco "
                "dictionaries: DICT_4X4_50, ");
  const std::string bad_side = write(dir / "bad_side.yaml", R"(palette:
  - {name: red, role: obstacle, hue: [344, 8], saturation: [150, 255], value: [120, 255]}
robot_marker: {type: aruco, dictionary: DICT_4X4_50, id: 0, side_m: 0}
)");
  checkBadInput(test::cli({"detect", "--image", paperArena(), "--palette", bad_side}),
                "key 'robot_marker.side_m'");
  checkBadInput(test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out",
                           (dir / "x.png").string(), "--robot-heading", "nan"}),
                "--robot-heading");
}

TEST_CASE("two robots in view are bad input naming both") {
  const vision::Palette palette = vision::defaultPalette();
  const vision::Bgr green = vision::classColor(palette.classes[1]),
                    blue = vision::classColor(palette.classes[2]),
                    yellow = vision::classColor(palette.classes[3]);
  const std::string two = renderDiscs("two_robots", {{{8, 8}, 0.15, green},
                                                     {{2, 2}, 0.15, blue},
                                                     {{2.3, 2}, 0.1, yellow},
                                                     {{5, 2}, 0.15, blue},
                                                     {{5, 2.3}, 0.1, yellow}});
  checkBadInput(test::cli({"detect", "--image", two, "--camera", kCamera}),
                two +
                    ": key 'robot': expected one robot marker in view, found 2 robot markers "
                    "(discs 'blue' + 'yellow' at (");
  checkBadInput(test::cli({"run", "--image", two, "--camera", kCamera, "--out",
                           freshDir("vision_two_robots_run").string(), "--no-figures"}),
                "key 'robot': expected one robot marker in the image, found 2 robot markers");
}

TEST_CASE("run --image without a goal, without a robot, or with two goals is bad input") {
  const vision::Palette palette = vision::defaultPalette();
  const vision::Bgr red = vision::classColor(palette.classes[0]),
                    green = vision::classColor(palette.classes[1]),
                    blue = vision::classColor(palette.classes[2]);
  const auto run = [&](const std::string& image) {
    return test::cli({"run", "--image", image, "--camera", kCamera, "--out",
                      freshDir("vision_run_bad").string(), "--no-figures"});
  };
  const std::string no_goal =
      renderDiscs("no_goal", {{{3, 3}, 0.3, red}, {{0.5, 0.5}, 0.15, blue}});
  checkBadInput(
      run(no_goal),
      no_goal +
          ": key 'goal': expected exactly one object of role 'goal' in the image, found none");
  const std::string no_robot = renderDiscs("no_robot", {{{3, 3}, 0.3, red}, {{8, 8}, 0.15, green}});
  checkBadInput(run(no_robot), "key 'robot'");
  const std::string two_goals = renderDiscs(
      "two_goals", {{{8, 8}, 0.15, green}, {{6, 8}, 0.15, green}, {{0.5, 0.5}, 0.15, blue}});
  checkBadInput(run(two_goals), "found 2: 'green' at pixel");
  // A robot inside an obstacle: no plan from there.
  const std::string inside =
      renderDiscs("inside", {{{3, 3}, 0.5, red}, {{8, 8}, 0.15, green}, {{3.2, 3}, 0.15, blue}});
  checkBadInput(run(inside), "key 'start'");
  // For detect alone, missing roles are not errors.
  CHECK(test::cli({"detect", "--image", no_goal, "--camera", kCamera}).code == 0);
}

TEST_CASE("unreadable, empty and wrong-sized images are bad input naming the file") {
  const fs::path dir = freshDir("vision_bad_images");
  const std::string empty = write(dir / "empty.png", "");
  const std::string text = write(dir / "text.png", "not an image\n");
  checkBadInput(test::cli({"detect", "--image", (dir / "missing.png").string()}),
                "missing.png: cannot read image");
  checkBadInput(test::cli({"detect", "--image", empty}),
                "empty.png: cannot read image: the file is empty");
  checkBadInput(test::cli({"detect", "--image", text}), "text.png: cannot decode image");
  checkBadInput(test::cli({"detect", "--image", kBoard, "--camera", kCamera}),
                "ceiling_camera.yaml: key 'camera.image_size': expected the size of " + kBoard +
                    ", [640, 480], found [1280, 960]");
  checkBadInput(test::cli({"run", "--image", kBoard, "--camera", kCamera, "--no-figures", "--out",
                           (dir / "run").string()}),
                "key 'camera.image_size'");
  checkBadInput(test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out",
                           (dir / "arena.tiff2").string()}),
                "arena.tiff2: cannot write image");
  // What quadtrack writes it reads back, and no other format reaches a decoder:
  // a whole WebP and a whole Radiance HDR file, both of which OpenCV decodes, are
  // refused by their signature (docs/formats.md, "Limits").
  checkBadInput(test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out",
                           (dir / "arena.webp").string()}),
                "arena.webp: cannot write image: expected a file name ending in .png, .jpg");
  const cv::Mat small(8, 8, CV_8UC3, cv::Scalar(40, 80, 160));
  for (const char* ext : {".webp", ".hdr"}) {
    CAPTURE(ext);
    std::vector<unsigned char> bytes;
    REQUIRE(cv::imencode(ext, small, bytes));
    REQUIRE_FALSE(cv::imdecode(bytes, cv::IMREAD_COLOR).empty());
    const std::string file = write(dir / (std::string("image") + ext),
                                   std::string(bytes.begin(), bytes.end()));
    checkBadInput(test::cli({"detect", "--image", file}),
                  "cannot decode image: expected a PNG, JPEG, BMP, TIFF or PNM (PBM, PGM, PPM) "
                  "file, found none of their signatures");
  }
  // One byte before a JPEG's frame header: libjpeg skips it ("extraneous bytes
  // before marker") and would decode the frame's 6000 x 5000 pixels from 28 kB of
  // left01.jpg, where the header check sees no size; such a file is refused.
  std::string jpeg = test::slurpFile(kBoard);
  std::size_t sof = 2;
  while (static_cast<unsigned char>(jpeg[sof + 1]) < 0xC0 ||
         static_cast<unsigned char>(jpeg[sof + 1]) > 0xC3)
    sof += 2 + ((static_cast<unsigned char>(jpeg[sof + 2]) << 8) |
                static_cast<unsigned char>(jpeg[sof + 3]));
  jpeg.replace(sof + 5, 4, std::string("\x13\x88\x17\x70", 4));  // height 5000, width 6000
  jpeg.insert(sof, 1, '\0');
  checkBadInput(test::cli({"detect", "--image", write(dir / "byte_before_sof.jpg", jpeg)}),
                "byte_before_sof.jpg: cannot decode image: a corrupt or truncated JPEG file "
                "(its header gives no image size)");
  // A file with a PNG's signature and header but no image data names its format.
  std::vector<unsigned char> png;
  REQUIRE(cv::imencode(".png", small, png));
  checkBadInput(test::cli({"detect", "--image",
                           write(dir / "cut.png", std::string(png.begin(), png.begin() + 40))}),
                "cut.png: cannot decode image: a corrupt or truncated PNG file");
}

TEST_CASE("calibration bad input: no board, too few or collinear points, missing flags") {
  const fs::path dir = freshDir("vision_bad_calibration");
  const std::string blob = test::kVisionData + "/detect_blob.png";
  checkBadInput(test::cli({"calibrate", "camera", "--image", blob, "--square", "0.025"}),
                blob + ": no chessboard of 9x6 inner corners found");
  checkBadInput(test::cli({"calibrate", "camera", "--image", kBoard}), "key '--square'");
  checkBadInput(test::cli({"calibrate", "camera", "--image", kBoard, "--square", "-1"}),
                "key '--square'");
  checkBadInput(
      test::cli({"calibrate", "camera", "--image", kBoard, "--square", "0.025", "--board", "9by6"}),
      "key '--board'");
  checkBadInput(test::cli({"calibrate", "camera", "--images", kBoard, "--square", "0.025"}),
                "key '--images'");
  checkBadInput(test::cli({"calibrate", "camera", "--images", kBoard, kBoard, "--square", "0.025",
                           "--distortion"}),
                "key '--distortion'");
  checkBadInput(test::cli({"calibrate", "camera", "--square", "0.025"}),
                "one of --image IMG, --images IMG..., --points CSV");
  const std::string three =
      write(dir / "three.csv", "u,v,x,y\n10,10,0,0\n100,10,1,0\n10,100,0,1\n");
  checkBadInput(test::cli({"calibrate", "camera", "--points", three}),
                "three.csv: key 'points': expected at least 4 correspondences, found 3");
  const std::string line =
      write(dir / "line.csv", "u,v,x,y\n10,10,0,0\n20,12,1,0\n30,14,2,0\n40,16,3,0\n50,18,4,0\n");
  checkBadInput(
      test::cli({"calibrate", "camera", "--points", line}),
      "line.csv: key 'points': expected floor points (x, y) that are not all on one line");
  const std::string corner =
      write(dir / "corner.csv", "u,v,x,y\n10,10,0,0\n20,10,1,0\n30,10,2,0\n10,40,0,3\n");
  checkBadInput(test::cli({"calibrate", "camera", "--points", corner}), "fix a single homography");
  const std::string square =
      write(dir / "square.csv", "u,v,x,y\n10,10,0,0\n110,10,1,0\n110,110,1,1\n10,110,0,1\n");
  checkBadInput(
      test::cli({"calibrate", "camera", "--points", square, "--out", (dir / "c.yaml").string()}),
      "key '--image-size'");
  CHECK_FALSE(fs::exists(dir / "c.yaml"));
  const std::string nan = write(dir / "nan.csv", "u,v,x,y\n10,10,0,0\nnan,10,1,0\n");
  checkBadInput(test::cli({"calibrate", "camera", "--points", nan}), "nan.csv:3");
  CHECK(test::cli({"calibrate", "camera", "--points", square, "--image", kBoard}).code == 2);
  CHECK(test::cli({"calibrate"}).code == 2);
}

TEST_CASE("palette, render and run flags out of their domain are bad input") {
  const fs::path dir = freshDir("vision_bad_flags");
  const std::string empty_range = write(dir / "empty.yaml",
                                        "palette:\n  - {name: g, role: goal, hue: [120, 120], "
                                        "saturation: [120, 255], value: [80, 255]}\n");
  checkBadInput(test::cli({"detect", "--image", kBoard, "--palette", empty_range}),
                "empty.yaml:2: key 'palette[0].hue'");
  const std::string inverted = write(dir / "inverted.yaml",
                                     "palette:\n  - {name: g, role: goal, hue: [100, 170], "
                                     "saturation: [255, 120], value: [80, 255]}\n");
  checkBadInput(test::cli({"detect", "--image", kBoard, "--palette", inverted}),
                "inverted.yaml:2: key 'palette[0].saturation'");
  const std::string out = (dir / "x.png").string();
  checkBadInput(test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out", out,
                           "--lighting", "2"}),
                "key '--lighting'");
  checkBadInput(test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out", out,
                           "--noise", "-2"}),
                "key '--noise'");
  checkBadInput(test::cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out", out,
                           "--marker-radius", "0"}),
                "key '--marker-radius'");
  CHECK_FALSE(fs::exists(out));
  CHECK(test::cli({"run", "--palette", inverted, "--no-figures"}).code == 2);
  CHECK(test::cli({"run", "--image", kBoard, "--no-figures"}).code == 2);  // needs --camera
}
