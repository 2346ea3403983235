// quadtrack.vision: camera and palette files, detection, rendering and camera
// calibration. Images are (H, W, 3) uint8 BGR arrays, as OpenCV reads them;
// a C-contiguous one is seen by cv::Mat in place, without a copy.

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "python/src/common.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/plan/scenario.hpp"
#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/palette.hpp"
#include "quadtrack/vision/render.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "quadtrack/vision/vision_json.hpp"

namespace quadtrack::python {

namespace {

using namespace quadtrack::vision;

using Image = py::array_t<std::uint8_t, py::array::c_style>;

// The array's pixels as a cv::Mat header over them (no copy).
cv::Mat matOf(const Image& image, const char* key) {
  if (image.ndim() != 3 || image.shape(2) != 3)
    throw ParamError(key, "an (H, W, 3) uint8 BGR image",
                     "an array of shape " + shapeText(image));
  return cv::Mat(static_cast<int>(image.shape(0)), static_cast<int>(image.shape(1)), CV_8UC3,
                 const_cast<std::uint8_t*>(image.data()), static_cast<std::size_t>(image.strides(0)));
}

// An 8-bit BGR (or grey) cv::Mat as an array that owns it (no copy).
py::array arrayOf(cv::Mat mat) {
  if (!mat.isContinuous()) mat = mat.clone();
  auto* owned = new cv::Mat(std::move(mat));
  py::capsule owner(owned, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape = {owned->rows, owned->cols};
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(owned->step[0]),
                                      static_cast<py::ssize_t>(owned->elemSize())};
  if (owned->channels() > 1) {
    shape.push_back(owned->channels());
    strides.push_back(1);
  }
  return py::array(py::dtype::of<std::uint8_t>(), shape, strides, owned->data, owner);
}

struct CalibrationData {
  CameraCalibration calibration;
  std::string source;
};

// The renderer's settings from the keyword arguments of the same names,
// validated (the errors are keyed by the fields, which are these names).
RenderParams renderParams(double noise, std::uint64_t seed, double blur, double lighting, double shading) {
  RenderParams params;
  params.noise_sigma = noise;
  params.seed = seed;
  params.blur_px = blur;
  params.lighting = lighting;
  params.shading = shading;
  validate(params);
  return params;
}

}  // namespace

void bindVision(py::module_& m) {
  py::class_<CameraModel>(m, "Camera",
                          "The ceiling camera (the camera YAML): image size, floor homography "
                          "H_image_floor, optional lens. Camera(**keys) takes the YAML's keys.")
      .def(py::init([](const py::kwargs& kw) {
        return parseCamera(yamlOfKwargs(kw), "Camera(keyword arguments)");
      }))
      .def_static("from_yaml", &loadCamera, py::arg("path"))
      .def_static("from_text", &parseCamera, py::arg("text"), py::arg("source") = "<text>")
      .def("to_yaml", &cameraYaml)
      .def_property_readonly("width", [](const CameraModel& c) { return c.width_px; })
      .def_property_readonly("height", [](const CameraModel& c) { return c.height_px; })
      .def_property_readonly("H_image_floor", [](const CameraModel& c) { return c.H_image_floor; })
      .def("floor_to_pixel",
           [](const CameraModel& c, const Eigen::Vector2d& p) { return floorToPixel(c, p); },
           py::arg("p"), "The pixel of a floor point [m], or None behind the camera.")
      .def("pixel_to_floor",
           [](const CameraModel& c, const Eigen::Vector2d& px) { return pixelToFloor(c, px); },
           py::arg("px"), "The floor point [m] a pixel sees, or None above the horizon.")
      .def("__repr__", [](const CameraModel& c) { return "Camera(\n" + cameraYaml(c) + ")"; });

  py::class_<Palette>(m, "Palette",
                      "The colours of obstacles, goal and robot (the palette YAML). "
                      "Palette(**keys) takes the YAML's keys (palette=[{'name': ..., 'role': ..., "
                      "'hue': [first, last], ...}], detection={'min_area_px': 150}, "
                      "robot_marker={'type': 'discs', ...}); a key left out keeps the built-in "
                      "palette's (Palette.default()).")
      .def(py::init([](const py::kwargs& kw) {
        return parsePaletteOver(defaultPalette(), yamlOfKwargs(kw), "Palette(keyword arguments)");
      }))
      .def_static("from_yaml", &loadPalette, py::arg("path"))
      .def_static("from_text", &parsePalette, py::arg("text"), py::arg("source") = "<text>")
      .def_static("default", &defaultPalette,
                  "Red obstacles, green goal, blue robot, yellow heading disc.")
      .def("to_yaml", &paletteYaml, "The palette YAML that from_text reads back to the same palette.")
      .def("__eq__", [](const Palette& a, const Palette& b) { return fields::equal(a, b); },
           "Every field equal (the description's equality).")
      .def("__repr__", [](const Palette& p) { return "Palette(\n" + paletteYaml(p) + ")"; });

  m.def("read_image", [](const std::string& path) { return arrayOf(readColorImage(path)); },
        py::arg("path"), "An image file as an (H, W, 3) uint8 BGR array (ValueError if unreadable).");
  m.def("write_image",
        [](const std::string& path, const Image& image) { writeImage(path, matOf(image, "image")); },
        py::arg("path"), py::arg("image"), "Writes an (H, W, 3) uint8 BGR array (PNG, JPEG, ...).");
  m.def("set_opencv_threads", [](int n) { cv::setNumThreads(n); }, py::arg("n"),
        "OpenCV's worker threads (quadtrack-bench runs with 1).");

  bindResult<DetectionResult>(m, "Detections",
                              "What `quadtrack detect --json` prints, as attributes (image, "
                              "objects, robot).");
  m.def(
      "detect",
      // Palette and camera by pointer: a camera loop's per-frame call copies neither.
      [](const Image& image, const Palette* palette, const CameraModel* camera) {
        const cv::Mat bgr = matOf(image, "image");
        static const Palette kDefault = defaultPalette();
        Result<DetectionResult> r;
        {
          py::gil_scoped_release release;
          // Buffers kept between calls, as a camera loop keeps them.
          thread_local DetectionWorkspace workspace;
          r.value = detectObjects(bgr, palette ? *palette : kDefault, camera, &workspace);
        }
        if (r.value.robot.status == RobotPose::Status::kAmbiguous)
          throw io::InputError("image", "robot", "one robot marker in view", r.value.robot.message);
        r.json = [](const DetectionResult& d) { return detectionJson(d); };
        return r;
      },
      py::arg("image"), py::kw_only(), py::arg("palette") = py::none(),
      py::arg("camera") = py::none(),
      "The palette's obstacles, goal and robot in an (H, W, 3) uint8 BGR image (`quadtrack "
      "detect`); with a camera, each object's floor circle. The image is not copied.");

  m.def(
      "render",
      [](const Scenario& scenario, const CameraModel& camera, std::optional<Palette> palette,
         double noise, std::uint64_t seed, double blur, double lighting, double shading,
         double marker_radius, double robot_heading) {
        const RenderParams params = renderParams(noise, seed, blur, lighting, shading);
        fields::validate(MarkerParams{marker_radius, robot_heading}, "");
        const Palette p = palette ? *palette : defaultPalette();
        cv::Mat image;
        {
          py::gil_scoped_release release;
          image = renderScene(camera, scenarioScene(scenario, p, marker_radius, robot_heading),
                              params);
        }
        return arrayOf(std::move(image));
      },
      py::arg("scenario"), py::arg("camera"), py::kw_only(), py::arg("palette") = py::none(),
      py::arg("noise") = RenderParams{}.noise_sigma, py::arg("seed") = RenderParams{}.seed,
      py::arg("blur") = RenderParams{}.blur_px, py::arg("lighting") = RenderParams{}.lighting,
      py::arg("shading") = RenderParams{}.shading, py::arg("marker_radius") = 0.15,
      py::arg("robot_heading") = 0.0,
      "A synthetic ceiling-camera image of a scenario (`quadtrack render`): (H, W, 3) uint8 BGR.");

  m.def("floor_homography", &floorHomography, py::arg("K"), py::arg("R_CW"), py::arg("p_W_camera"),
        "H_image_floor = K [r1 r2 -R_CW p] of a pinhole camera at p_W_camera [m] with "
        "orientation R_CW (floor -> camera axes).");

  m.def(
      "render_scene",
      [](const CameraModel& camera, const std::vector<std::tuple<double, double, double, std::string>>& discs,
         std::optional<std::tuple<double, double, double>> robot, std::optional<Palette> palette,
         double marker_radius, double noise, std::uint64_t seed, double blur, double lighting,
         double shading) {
        const Palette p = palette ? *palette : defaultPalette();
        Scene scene;
        if (robot)
          scene = robotMarkerScene({std::get<0>(*robot), std::get<1>(*robot)}, std::get<2>(*robot), p,
                                   marker_radius);
        for (std::size_t i = 0; i < discs.size(); ++i) {
          const auto& [x, y, r, name] = discs[i];
          const ColorClass* c = nullptr;
          for (const ColorClass& k : p.classes)
            if (k.name == name) c = &k;
          if (c == nullptr)
            throw ParamError("discs[" + std::to_string(i) + "]", "the name of a palette class",
                             "'" + name + "'");
          scene.discs.push_back({{x, y}, r, classColor(*c)});
        }
        const RenderParams params = renderParams(noise, seed, blur, lighting, shading);
        cv::Mat image;
        {
          py::gil_scoped_release release;
          image = renderScene(camera, scene, params);
        }
        return arrayOf(std::move(image));
      },
      py::arg("camera"), py::arg("discs"), py::kw_only(), py::arg("robot") = py::none(),
      py::arg("palette") = py::none(), py::arg("marker_radius") = 0.15,
      py::arg("noise") = RenderParams{}.noise_sigma, py::arg("seed") = RenderParams{}.seed,
      py::arg("blur") = RenderParams{}.blur_px, py::arg("lighting") = RenderParams{}.lighting,
      py::arg("shading") = RenderParams{}.shading,
      "Renders discs [(x, y, radius, palette class name)] and, with robot=(x, y, heading), the "
      "robot's marker: an (H, W, 3) uint8 BGR image.");

  bindResult<CalibrationData>(m, "CameraCalibration",
                              "What `quadtrack calibrate camera --json` prints, as attributes, "
                              "plus `camera` (the fitted Camera).")
      .def_property_readonly(
          "camera", [](const Result<CalibrationData>& r) { return r.value.calibration.camera; });
  m.def(
      "calibrate_camera",
      [](const py::object& images, double square, std::pair<int, int> board_size,
         bool distortion) {
        BoardSpec board;
        board.cols = board_size.first;
        board.rows = board_size.second;
        board.square_m = square;
        withKeys({{"cols", "board"}, {"rows", "board"}}, [&] { validate(board); });
        // One image (a path or an array) or a list of them; a folder's images in name order.
        std::vector<py::object> items;
        if (py::isinstance<py::str>(images) || py::isinstance<py::array>(images)) {
          items.push_back(images);
        } else {
          for (const py::handle& h : images) items.push_back(py::reinterpret_borrow<py::object>(h));
        }
        if (items.empty()) throw ParamError("images", "one image or several views", "none");
        std::vector<BoardView> views;
        std::string first = "image";
        for (std::size_t i = 0; i < items.size(); ++i) {
          cv::Mat gray;
          std::string name;
          if (py::isinstance<py::str>(items[i])) {
            name = items[i].cast<std::string>();
            gray = readGrayImage(name);
          } else {
            name = "images[" + std::to_string(i) + "]";
            cv::cvtColor(matOf(items[i].cast<Image>(), "images"), gray, cv::COLOR_BGR2GRAY);
          }
          if (i == 0) first = name;
          const auto corners = findChessboard(gray, board);
          if (!corners)
            throw io::InputError(name, "no chessboard of " + std::to_string(board.cols) + "x" +
                                           std::to_string(board.rows) +
                                           " inner corners found (board=(COLS, ROWS) counts inner corners)");
          views.push_back({gray.cols, gray.rows, *corners});
        }
        if (views.size() > 1 && distortion)
          throw ParamError("distortion",
                           "no distortion=True with several views (the lens is calibrated across "
                           "the views by cv::calibrateCamera)",
                           "both");
        HomographyFitParams params;
        params.fit_radial_distortion = distortion;
        Result<CalibrationData> r;
        r.value.source = views.size() > 1 ? "images" : "image";
        r.value.calibration = io::withFile(first, [&] {
          py::gil_scoped_release release;
          return calibrateFromViews(views, board, params);
        });
        r.json = [](const CalibrationData& d) { return calibrationJson(d.calibration, d.source); };
        return r;
      },
      py::arg("images"), py::arg("square"), py::kw_only(), py::arg("board") = std::make_pair(9, 6),
      py::arg("distortion") = false,
      "The floor homography from a chessboard lying on the floor (`quadtrack calibrate camera`): "
      "images is one image (path or array) or several views, the first on the floor; square [m]; "
      "board = inner corners (cols, rows).");
}

}  // namespace quadtrack::python
