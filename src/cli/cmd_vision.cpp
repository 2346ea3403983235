// quadtrack detect | calibrate camera | render, and run --image: the ceiling camera
// (docs/commands/vision.md; its reports: quadtrack/vision/summary.hpp).

#include <optional>
#include <ostream>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/yaml_reader.hpp"
#include "quadtrack/vision/calibration.hpp"
#include "quadtrack/vision/detect.hpp"
#include "quadtrack/vision/image_io.hpp"
#include "quadtrack/vision/image_run.hpp"
#include "quadtrack/vision/overlay.hpp"
#include "quadtrack/vision/render.hpp"
#include "quadtrack/vision/summary.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "quadtrack/vision/vision_json.hpp"
#include "src/cli/cli.hpp"
#ifdef QUADTRACK_WITH_LOOP
#include "quadtrack/loop/lit_arena.hpp"
#endif

namespace quadtrack::cli {

namespace {

using namespace quadtrack::vision;

// "9x6" -> (9, 6); ParamError naming the flag otherwise.
std::pair<int, int> parseSize(const std::string& flag, const std::string& text, const char* what) {
  // Digits only (no sign, at most 6), or nothing.
  const auto number = [](const std::string& digits) -> std::optional<int> {
    if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos)
      return std::nullopt;
    return std::stoi(digits);
  };
  const std::size_t x = text.find_first_of("xX");
  const std::optional<int> a = x == std::string::npos ? std::nullopt : number(text.substr(0, x));
  const std::optional<int> b = x == std::string::npos ? std::nullopt : number(text.substr(x + 1));
  if (!a || !b) throw ParamError(flag, what, "'" + text + "'");
  return {*a, *b};
}

// --- run --image: the world from a ceiling-camera image ----------------------

void registerRunImage(Registry& registry) {
  CLI::App* run = nullptr;
  for (CLI::App* sub : registry.app.get_subcommands({}))
    if (sub->get_name() == "run") run = sub;
  if (run == nullptr) return;
  struct ImageOpts {
    std::string image, camera, palette;
  };
  auto o = std::make_shared<ImageOpts>();
  CLI::Option* image = run->add_option(
      "--image", o->image,
      "Ceiling-camera image: start, goal and obstacles from it (the scenario's planner and "
      "steps settings are kept)");
  CLI::Option* camera = run->add_option("--camera", o->camera, "Camera YAML of --image");
  run->add_option("--palette", o->palette,
                  "Palette YAML of --image (default: red obstacles, green goal, blue robot, "
                  "yellow heading disc)")
      ->needs(image);
  image->needs(camera);
  camera->needs(image);
  RunExtension extension;
  extension.inputs = [o]() -> std::vector<io::PathArg> {
    return {{"--image", o->image}, {"--camera", o->camera}, {"--palette", o->palette}};
  };
  extension.world = [o](const Scenario& settings) -> std::optional<RunWorld> {
    if (o->image.empty()) return std::nullopt;
    auto world =
        std::make_shared<ImageWorld>(loadImageWorld(o->image, o->camera, o->palette, settings));
    RunWorld run_world;
    run_world.scenario = world->scenario;
    run_world.source = worldSource(*world);
    run_world.line = worldLine(*world);
    run_world.summary_key = "vision";
    run_world.summary = imageRunSummary(*world);
    run_world.files = [world](const std::vector<Eigen::Vector2d>& path_W,
                              const std::vector<CrabStep>& steps) {
      return imageRunFiles(*world, path_W, steps);
    };
    return run_world;
  };
  registry.run_extensions.push_back(std::move(extension));
}

// --- detect --------------------------------------------------------------------

struct DetectOpts {
  std::string image, camera, palette, overlay;
  bool json = false;
};

int runDetect(const DetectOpts& o, Streams& s) {
  std::optional<io::OutputFile> overlay;  // checked, locked and staged before the work
  if (!o.overlay.empty())
    overlay.emplace(io::PathArg{"--overlay", o.overlay}, "quadtrack detect",
                    std::vector<io::PathArg>{{"--image", o.image}, {"--camera", o.camera}, {"--palette", o.palette}});
  const Palette palette = o.palette.empty() ? defaultPalette() : loadPalette(o.palette);
  std::optional<CameraModel> camera;
  if (!o.camera.empty()) camera = loadCamera(o.camera);
  const cv::Mat image = readColorImage(o.image);
  if (camera) checkImageSize(image, o.image, *camera, o.camera);
  const DetectionResult result = detectObjects(image, palette, camera ? &*camera : nullptr);
  if (result.robot.status == RobotPose::Status::kAmbiguous)
    throw io::InputError(o.image, "robot", "one robot marker in view", result.robot.message);
  if (overlay) {
    writeImage(overlay->stagingPath(), drawDetections(image, result, camera ? &*camera : nullptr));
    overlay->commit();
  }
  if (o.json) {
    s.out << detectionJson(result).dump() << "\n";
  } else {
    s.out << detectionReport(o.image, result);
    if (!o.overlay.empty()) s.out << "wrote " << o.overlay << "\n";
  }
  return kExitOk;
}

void registerDetect(Registry& registry) {
  auto o = std::make_shared<DetectOpts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "detect", "Colour recognition: the palette's obstacles, goal and robot in an image");
  cmd->add_option("--image", o->image, "Camera image (PNG, JPEG, ...)")->required();
  cmd->add_option("--camera", o->camera, "Camera YAML: adds each object's floor circle");
  cmd->add_option(
      "--palette", o->palette,
      "Palette YAML (default: red obstacles, green goal, blue robot, yellow heading disc)");
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".png";
    f.prepare = {{"render", "--scenario", "@examples/config/paper_scenario.yaml", "--camera",
                  "@examples/config/ceiling_camera.yaml", "--noise", "2", "--seed", "1", "--out",
                  "{prep}/arena.png"}};
    f.example = {"--image", "@{prep}/arena.png", "--camera", "@examples/config/ceiling_camera.yaml",
                 "--overlay", "{out}"};
    addOutput(registry, cmd, "--overlay", o->overlay, "Write the image with what was found (PNG)", f);
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) { return runDetect(*o, s); });
  });
}

// --- calibrate camera ------------------------------------------------------------

struct CalibrateOpts {
  std::string image, points, out, board = "9x6", image_size;
  std::vector<std::string> images;
  double square = 0.0;
  bool distortion = false, json = false, square_given = false;
};

CameraCalibration calibrateOnPoints(const CalibrateOpts& o, const HomographyFitParams& params) {
  int w = 0, h = 0;
  if (!o.image_size.empty()) {
    std::tie(w, h) = parseSize("--image-size", o.image_size, "WxH in pixels, e.g. 1280x960");
    if (w < 1 || h < 1) throw ParamError("--image-size", "WxH, both >= 1", o.image_size);
  } else if (!o.out.empty() || o.distortion) {
    throw ParamError("--image-size", "WxH of the image (a camera file and the lens fit need it)",
                     "nothing");
  }
  const std::vector<PointCorrespondence> pts = loadPointsCsv(o.points);
  return io::withFile(o.points, [&] { return calibrateFromPoints(pts, w, h, params); });
}

CameraCalibration calibrateOnBoard(const CalibrateOpts& o, const HomographyFitParams& params) {
  if (o.image.empty() && o.images.empty())
    throw ParamError("--image", "one of --image IMG, --images IMG..., --points CSV", "none of them");
  BoardSpec board;
  std::tie(board.cols, board.rows) =
      parseSize(flagName(&BoardSpec::cols), o.board, "COLSxROWS inner corners, e.g. 9x6");
  if (!o.square_given) throw ParamError(flagName(&BoardSpec::square_m), "the chessboard's square size in metres", "nothing");
  board.square_m = o.square;
  withFlags(flagsOf<BoardSpec>(), [&] { validate(board); });
  const std::vector<std::string> files = o.images.empty() ? std::vector<std::string>{o.image} : o.images;
  if (!o.images.empty() && files.size() < 2)
    throw ParamError("--images", "at least 2 views (use --image for one)", "1");
  if (!o.images.empty() && o.distortion)
    throw ParamError("--distortion",
                     "no --distortion with --images (the lens is calibrated across the "
                     "views by cv::calibrateCamera)",
                     "both");
  std::vector<BoardView> views;
  for (const std::string& f : files) views.push_back(readBoardView(f, board));
  // Failures of the fit are the floor view's (the first image).
  return io::withFile(files.front(), [&] {
    return withFlags({{kViewsKey, "--images"}}, [&] { return calibrateFromViews(views, board, params); });
  });
}

int runCalibrateCamera(const CalibrateOpts& o, Streams& s) {
  std::optional<io::OutputFile> out;  // checked, locked and staged before the fit
  if (!o.out.empty()) {
    std::vector<io::PathArg> inputs = {{"--image", o.image}, {"--points", o.points}};
    for (const std::string& f : o.images) inputs.push_back({"--images", f});
    out.emplace(io::PathArg{"--out", o.out}, "quadtrack calibrate camera", inputs);
  }
  HomographyFitParams params;
  params.fit_radial_distortion = o.distortion;
  const CameraCalibration c = o.points.empty() ? calibrateOnBoard(o, params) : calibrateOnPoints(o, params);
  const std::string source = !o.points.empty() ? "points" : o.images.empty() ? "image" : "images";
  if (out) {
    out->write(cameraYaml(c.camera));
    out->commit();
  }
  if (o.json) {
    s.out << calibrationJson(c, source).dump() << "\n";
  } else {
    s.out << calibrationReport(c);
    if (!o.out.empty()) s.out << "wrote " << o.out << "\n";
  }
  return kExitOk;
}

void registerCalibrateCamera(Registry& registry) {
  auto o = std::make_shared<CalibrateOpts>();
  CLI::App* group = commandGroup(registry.app, "calibrate", "Calibration: the camera, or a leg");
  CLI::App* cmd = group->add_subcommand(
      "camera", "The floor homography H_image_floor (Ceres), from a chessboard or correspondences");
  CLI::Option* image = cmd->add_option("--image", o->image, "One image of the chessboard lying on the floor");
  CLI::Option* images = cmd->add_option(
      "--images", o->images,
      "Several views of the chessboard (the first lying on the floor): intrinsics and distortion "
      "by cv::calibrateCamera, the floor homography of the first");
  CLI::Option* points = cmd->add_option(
      "--points", o->points, "CSV of correspondences with header u,v,x,y (pixels, floor metres)");
  image->excludes(images)->excludes(points);
  images->excludes(points);
  cmd->add_option(flagName(&BoardSpec::cols), o->board, "Inner corners, COLSxROWS")
      ->capture_default_str()
      ->excludes(points);
  CLI::Option* square =
      cmd->add_option(flagName(&BoardSpec::square_m), o->square, "Square size of the chessboard [m] (required with --image/--images)")
          ->excludes(points);
  cmd->add_flag("--distortion", o->distortion,
                "Fit radial lens distortion (k1, k2) jointly with H from the single view");
  cmd->add_option("--image-size", o->image_size,
                  "WxH of the image the --points come from (needed for --out and --distortion)")
      ->needs(points);
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".yaml";
    f.example = {"--image", "@tests/data/vision/left01.jpg", "--square", "0.025", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "Write the camera YAML", f);
  }
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout");
  cmd->callback([&registry, o, square] {
    o->square_given = square->count() > 0;
    registry.select([o](Streams& s) { return runCalibrateCamera(*o, s); });
  });
}

// --- render ------------------------------------------------------------------------

// `render --engine mujoco`: the lamp, the objects' shape and the truth file.
// The lamp's flags are bound to loop::LitArenaParams' fields (their names and
// defaults from its description); a build without MuJoCo has none of them.
struct LitRenderOpts {
  std::string engine = "builtin";
  std::string truth;
#ifdef QUADTRACK_WITH_LOOP
  std::string shape = physics::arenaShapeName(physics::ArenaShape::kBall);
  loop::LitArenaParams lamp;
  bool no_shadows = !loop::LitArenaParams{}.shadows;
#endif
  std::vector<CLI::Option*> mujoco_only;
};

void addLitRenderOptions(Registry& registry, CLI::App* cmd, LitRenderOpts& o) {
  cmd->add_option("--engine", o.engine,
                  "Renderer: builtin (flat discs, drawn light) or mujoco (MuJoCo under a lamp)")
      ->capture_default_str();
#ifdef QUADTRACK_WITH_LOOP
  using P = loop::LitArenaParams;
  o.mujoco_only = {
      cmd->add_option("--shape", o.shape, "mujoco: obstacles and goal as ball or cylinder")
          ->capture_default_str(),
      cmd->add_option(flagName(&P::light_height_m), o.lamp.light_height_m, "mujoco: the lamp's height [m]")
          ->capture_default_str(),
      cmd->add_option(flagName(&P::colour_temperature_K), o.lamp.colour_temperature_K,
                      "mujoco: the lamp's colour temperature [K]")
          ->capture_default_str(),
      cmd->add_option(flagName(&P::white_balance), o.lamp.white_balance,
                      "mujoco: share of the lamp's colour cast the camera removes, [0, 1]")
          ->capture_default_str(),
      cmd->add_option(flagName(&P::ambient), o.lamp.ambient, "mujoco: light filling the shadows, [0, 1]")
          ->capture_default_str(),
      cmd->add_option(flagName(&P::lamp_radius_m), o.lamp.lamp_radius_m,
                      "mujoco: the lamp's size [m] (soft shadows)")
          ->capture_default_str(),
      cmd->add_option(flagName(&P::supersample), o.lamp.supersample,
                      "mujoco: MuJoCo pixels per camera pixel (per side)")
          ->capture_default_str(),
      cmd->add_flag(flagName(&P::shadows), o.no_shadows, "mujoco: the lamp casts no shadows")};
  // A build without MuJoCo has no truth file to write, so no --truth flag.
  OutputFlag f;
  f.kind = OutputKind::kFile;
  f.extension = ".json";
  f.example = {"--engine", "mujoco", "--scenario", "@examples/config/paper_scenario.yaml", "--camera",
               "@examples/config/ceiling_camera.yaml", "--out", "lit.png", "--truth", "{out}"};
  o.mujoco_only.push_back(addOutput(registry, cmd, "--truth", o.truth, "mujoco: write the ground truth JSON", f));
#else
  (void)registry;
#endif
}

// Refuses the other engine's options: they would be silently ignored.
void checkEngineOptions(const LitRenderOpts& o, const std::vector<CLI::Option*>& builtin_only) {
  if (o.engine != "builtin" && o.engine != "mujoco")
    throw ParamError("--engine", "builtin or mujoco", "'" + o.engine + "'");
  const std::vector<CLI::Option*>& other = o.engine == "mujoco" ? builtin_only : o.mujoco_only;
  for (const CLI::Option* option : other) {
    if (option->count() > 0)
      throw ParamError(option->get_name(), "no " + option->get_name() + " with --engine " + o.engine,
                       "it given");
  }
}

#ifdef QUADTRACK_WITH_LOOP
int renderWithMujoco(Streams& s, const LitRenderOpts& o, const Scenario& scenario,
                     const CameraModel& camera, const Palette& palette, const RenderParams& sensor,
                     double marker_radius, double robot_heading, const std::string& out) {
  const std::optional<physics::ArenaShape> shape = fields::parseName<physics::ArenaShape>(o.shape);
  if (!shape) throw ParamError("--shape", fields::joinNames<physics::ArenaShape>(), "'" + o.shape + "'");
  loop::LitArenaParams params = o.lamp;
  params.shadows = !o.no_shadows;
  // The sensor's noise, seed and blur are the built-in renderer's flags too.
  params.noise_sigma = sensor.noise_sigma;
  params.seed = sensor.seed;
  params.blur_px = sensor.blur_px;
  loop::validate(params);
  s.out << loop::renderLitScenario(scenario, camera, palette, marker_radius, robot_heading, *shape,
                                   params, out, o.truth)
               .text();
  return kExitOk;
}
#endif

struct RenderOpts {
  std::string scenario, camera, out, palette;
  RenderParams params;
  MarkerParams marker;
  LitRenderOpts lit;
  std::vector<CLI::Option*> builtin_only;
};

int runRender(const RenderOpts& o, Streams& s) {
  checkEngineOptions(o.lit, o.builtin_only);
  validate(o.params);
  fields::validate(o.marker, "");
  io::requireWritableFile(o.out);
  if (!o.lit.truth.empty()) io::requireWritableFile(o.lit.truth);
  io::requireApart({{"--scenario", o.scenario}, {"--camera", o.camera}, {"--palette", o.palette}},
                   {{"--out", o.out}, {"--truth", o.lit.truth}});
  // The library writes the files by name (io::writeFileAtomic); one job at a time.
  const io::OutputLock out_lock(o.out, "quadtrack render");
  std::optional<io::OutputLock> truth_lock;
  if (!o.lit.truth.empty()) truth_lock.emplace(o.lit.truth, "quadtrack render");
  const Scenario scenario = io::loadScenario(o.scenario);
  const CameraModel camera = loadCamera(o.camera);
  const Palette palette = o.palette.empty() ? defaultPalette() : loadPalette(o.palette);
  if (o.lit.engine == "mujoco") {
#ifdef QUADTRACK_WITH_LOOP
    const auto run = [&] {
      return renderWithMujoco(s, o.lit, scenario, camera, palette, o.params, o.marker.radius_m,
                              o.marker.robot_heading_rad, o.out);
    };
    return o.palette.empty() ? run() : io::withFile(o.palette, run);
#else
    throw ParamError("--engine", "builtin (this build has no MuJoCo: QUADTRACK_WITH_PHYSICS=OFF)",
                     "mujoco");
#endif
  }
  const auto scene_of = [&] { return scenarioScene(scenario, palette, o.marker.radius_m, o.marker.robot_heading_rad); };
  const Scene scene = o.palette.empty() ? scene_of() : io::withFile(o.palette, scene_of);
  s.out << renderToFile(o.out, camera, scene, o.params).fullReport();
  return kExitOk;
}

// The built-in renderer's light, which --engine mujoco refuses.
void addBuiltinLightOptions(CLI::App* cmd, RenderOpts* o) {
  o->builtin_only = {
      cmd->add_option(flagName(&RenderParams::lighting), o->params.lighting,
                      "Uneven light: the darkest corner gets 1 - this of the light, in [0, 0.9]")
          ->capture_default_str(),
      cmd->add_option(flagName(&RenderParams::shading), o->params.shading,
                      "How much darker each disc's side away from the light is, in [0, 0.9]")
          ->capture_default_str(),
      cmd->add_flag(flagName(&RenderParams::warm_shading), o->params.warm_shading,
                    "The shade also turns the hue towards red (blue and green fall faster)"),
      cmd->add_option(flagName(&RenderParams::cast_shadow), o->params.cast_shadow,
                      "Darkness of the shadow each disc casts on the floor, in [0, 0.9]")
          ->capture_default_str()};
}

void registerRender(Registry& registry) {
  auto o = std::make_shared<RenderOpts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "render", "A synthetic ceiling-camera image of a scenario (obstacles, goal and robot markers)");
  cmd->add_option("--scenario", o->scenario, "Scenario YAML")->required();
  cmd->add_option("--camera", o->camera, "Camera YAML")->required();
  {
    OutputFlag f;
    f.kind = OutputKind::kFile;
    f.extension = ".png";
    f.example = {"--scenario", "@examples/config/paper_scenario.yaml", "--camera",
                 "@examples/config/ceiling_camera.yaml", "--out", "{out}"};
    addOutput(registry, cmd, "--out", o->out, "Image to write (.png, .jpg, ...)", f)->required();
  }
  cmd->add_option(flagName(&RenderParams::noise_sigma), o->params.noise_sigma,
                  "Gaussian pixel noise, sigma in grey levels")
      ->capture_default_str();
  cmd->add_option(flagName(&RenderParams::seed), o->params.seed, "Seed of the noise")->capture_default_str();
  cmd->add_option("--palette", o->palette, "Palette YAML: the colours (first class of each role)");
  cmd->add_option(flagName(&RenderParams::blur_px), o->params.blur_px, "Lens blur, Gaussian sigma [px]")
      ->capture_default_str();
  addBuiltinLightOptions(cmd, o.get());
  addLitRenderOptions(registry, cmd, o->lit);
  cmd->add_option(flagName(&MarkerParams::radius_m), o->marker.radius_m,
                  "Radius of the goal and robot discs [m] (the heading disc has 0.7 of it)")
      ->capture_default_str();
  cmd->add_option(flagName(&MarkerParams::robot_heading_rad), o->marker.robot_heading_rad,
                  "Heading of the robot's marker [rad], its body +x from the floor's +x")
      ->capture_default_str();
  cmd->callback([&registry, o] {
    registry.select([o](Streams& s) {
      FlagMap flags = flagsOf<RenderParams>();
      flags.merge(flagsOf<MarkerParams>());
#ifdef QUADTRACK_WITH_LOOP
      flags.merge(flagsOf<loop::LitArenaParams>());
#endif
      return withFlags(flags, [&] { return runRender(*o, s); });
    });
  });
}

}  // namespace

void registerVisionCommands(Registry& registry) {
  registry.input_formats.push_back(
      {"camera", "camera YAML",
       "The ceiling camera (docs/formats.md#camera): image size, the floor-to-image homography "
       "and, optionally, the lens. The program also checks that H is invertible, that K has the "
       "form [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], and that the image has at most 25 megapixels.",
       fields::describeTree<CameraModel>()});
  registry.input_formats.push_back(
      {"palette", "palette YAML",
       "The colour classes of detect and render and the robot's pose marker (docs/formats.md#palette): "
       "hue in degrees (a range wraps through 0 when the first is larger), saturation and value 0-255 as "
       "in OpenCV's HSV. The program also checks that names are unique, that ranges have non-zero width "
       "in order, that classes do not overlap, that a heading class has a robot class beside it, and that "
       "an ArUco id is in its dictionary.",
       fields::describeTree<Palette>()});
  for (io::OutputFormat& f : vision::outputFormats()) registry.output_formats.push_back(std::move(f));
  describeOutputSection(registry, "run", "vision", vision::imageRunSection);
#ifdef QUADTRACK_WITH_LOOP
  registry.output_formats.push_back(loop::truthOutputFormat());
#endif
  registerRunImage(registry);
  registerDetect(registry);
  registerCalibrateCamera(registry);
  registerRender(registry);
}

}  // namespace quadtrack::cli
