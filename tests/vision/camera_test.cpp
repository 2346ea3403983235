#include "quadtrack/vision/camera.hpp"

#include <doctest/doctest.h>

#include <Eigen/LU>
#include <string>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/vision/vision_config.hpp"
#include "support/finite_diff.hpp"
#include "support/rc_doctest.hpp"
#include "support/vision_fixtures.hpp"

using namespace quadtrack;
using namespace quadtrack::vision;

namespace {

constexpr double kJacobianTolerance = 1e-6;
constexpr double kRoundTripPx = 1e-7;
constexpr double kFloorRoundTripM = 1e-9;

// A wide-angle lens like the OpenCV sample camera's (strong barrel distortion).
LensDistortion sampleLens() {
  LensDistortion lens;
  lens.K << 534.0, 0.0, 338.8, 0.0, 534.2, 234.5, 0.0, 0.0, 1.0;
  lens.coeffs = {-0.2955, 0.1507, 0.0014, -0.0005, -0.0874};
  return lens;
}

}  // namespace

TEST_CASE("the distortion Jacobian matches central differences") {
  const LensDistortion lens = sampleLens();
  for (const Eigen::Vector2d& xy : {Eigen::Vector2d(0.1, -0.2), Eigen::Vector2d(-0.5, 0.4),
                                    Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.6, 0.45)}) {
    const auto f = [&](const Eigen::Vector2d& p) {
      Eigen::Vector2d d;
      distortNormalized(lens.coeffs.data(), p.x(), p.y(), &d.x(), &d.y());
      return d;
    };
    const Eigen::Matrix2d numeric = test::centralJacobian<2, 2>(f, xy);
    CHECK((distortionJacobian(lens.coeffs, xy) - numeric).norm() < kJacobianTolerance);
  }
}

TEST_CASE("undistorting inverts the lens model over the whole image of a wide-angle camera") {
  CameraModel camera;
  camera.width_px = 640;
  camera.height_px = 480;
  camera.lens = sampleLens();
  test::checkProperty("undistort(distort(u)) = u", [&] {
    const double u = *rc::gen::inRange(0, 640000) / 1000.0;
    const double v = *rc::gen::inRange(0, 480000) / 1000.0;
    const auto ideal = undistortPixel(camera, Eigen::Vector2d(u, v));
    RC_ASSERT(ideal.has_value());
    RC_ASSERT((distortPixel(camera, *ideal) - Eigen::Vector2d(u, v)).norm() < kRoundTripPx);
  });
}

TEST_CASE("beyond the fold of the lens model there is no inverse") {
  CameraModel camera;
  camera.lens = sampleLens();
  camera.lens->coeffs = {-0.5, 0.0, 0.0, 0.0, 0.0};  // r (1 - 0.5 r^2) peaks at r = 0.816
  // The largest distorted radius is 0.544 (normalised): 0.6 has no preimage.
  const Eigen::Matrix3d& K = camera.lens->K;
  CHECK_FALSE(
      undistortPixel(camera, Eigen::Vector2d(K(0, 2) + 0.6 * K(0, 0), K(1, 2))).has_value());
  CHECK(undistortPixel(camera, Eigen::Vector2d(K(0, 2) + 0.5 * K(0, 0), K(1, 2))).has_value());
}

TEST_CASE("floor to pixel and back is the identity for random tilted cameras with a lens") {
  test::checkProperty("pixelToFloor(floorToPixel(p)) = p", [] {
    std::mt19937 rng(*rc::gen::inRange(0, 1 << 30));
    CameraModel camera = test::randomCeilingCamera(rng);
    if (*rc::gen::arbitrary<bool>()) {
      LensDistortion lens;
      lens.K << 1000.0, 0.0, 639.5, 0.0, 1000.0, 479.5, 0.0, 0.0, 1.0;
      lens.coeffs = {-0.2, 0.05, 0.001, -0.001, 0.0};
      camera.lens = lens;
    }
    const Eigen::Vector2d pixel(*rc::gen::inRange(0, 1280), *rc::gen::inRange(0, 960));
    const auto floor = pixelToFloor(camera, pixel);
    RC_ASSERT(floor.has_value());
    const auto back = floorToPixel(camera, *floor);
    RC_ASSERT(back.has_value());
    RC_ASSERT((*back - pixel).norm() < kRoundTripPx);
    const auto again = pixelToFloor(camera, *back);
    RC_ASSERT((*again - *floor).norm() < kFloorRoundTripM);
  });
}

TEST_CASE("the pinhole floor homography projects floor points as the camera does") {
  test::PinholeSetup setup;
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.3, 0.7, &setup);
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(5.0, 5.0), Eigen::Vector2d(2.0, 7.5), Eigen::Vector2d(8.0, 1.0)}) {
    const Eigen::Vector3d x_C =
        setup.R_CW * (Eigen::Vector3d(p.x(), p.y(), 0.0) - setup.p_W_camera);
    REQUIRE(x_C.z() > 0.0);
    const Eigen::Vector2d expected = (setup.K * x_C).hnormalized();
    CHECK((*floorToPixel(camera, p) - expected).norm() < 1e-9);
  }
  // The arena's centre is where the camera looks: the image centre.
  CHECK((*floorToPixel(camera, Eigen::Vector2d(5.0, 5.0)) - Eigen::Vector2d(639.5, 479.5)).norm() <
        1e-9);
}

TEST_CASE("a homography is normalised to H22 = 1 with the floor in front of the camera") {
  const CameraModel camera = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.2, 0.0);
  const Eigen::Matrix3d scaled = -3.0 * camera.H_image_floor;
  const Eigen::Matrix3d n = normalizedHomography(scaled, 1280, 960);
  CHECK((n - camera.H_image_floor / camera.H_image_floor(2, 2)).norm() < 1e-12 * n.norm());
  CameraModel c = camera;
  c.H_image_floor = n;
  CHECK(pixelToFloor(c, Eigen::Vector2d(640, 480)).has_value());
}

TEST_CASE("a camera above the floor sees nothing above its horizon") {
  // Tilted 80 degrees: the top of the image looks above the horizon.
  const CameraModel camera = test::ceilingCamera(1280, 960, 800.0, 1.0, 1.4, 0.0);
  CHECK(pixelToFloor(camera, Eigen::Vector2d(640, 900)).has_value());
  CHECK_FALSE(pixelToFloor(camera, Eigen::Vector2d(640, 0)).has_value());
}

TEST_CASE("camera YAML reads back exactly what was written, lens included") {
  CameraModel c = test::ceilingCamera(640, 480, 534.0, 6.0, 0.3, 1.0);
  c.lens = sampleLens();
  const CameraModel back = parseCamera(cameraYaml(c), "written.yaml");
  CHECK(back.width_px == 640);
  CHECK(back.height_px == 480);
  CHECK(back.H_image_floor == c.H_image_floor);
  REQUIRE(back.lens.has_value());
  CHECK(back.lens->K == c.lens->K);
  CHECK(back.lens->coeffs == c.lens->coeffs);
}

TEST_CASE("the example camera file reads as given") {
  const CameraModel c = loadCamera(std::string(QUADTRACK_TEST_DATA_DIR) +
                                   "/../../examples/config/ceiling_camera.yaml");
  CHECK(c.width_px == 1280);
  CHECK(c.H_image_floor(0, 0) == doctest::Approx(116.84));
  CHECK_FALSE(c.lens.has_value());
  // The floor origin is near the bottom-left corner of the image.
  CHECK((*floorToPixel(c, Eigen::Vector2d::Zero()) - Eigen::Vector2d(90.0, 900.0)).norm() < 1e-9);
}

TEST_CASE("bad camera files name the file, the line and the key") {
  const auto bad = [](const std::string& yaml, const char* message) {
    CHECK_THROWS_WITH_AS(parseCamera(yaml, "C.yaml"), doctest::Contains(message), io::InputError);
  };
  const std::string head = "camera:\n  image_size: [1280, 960]\n  ";
  const std::string H = "H_image_floor: [[100, 0, 50], [0, -100, 900], [0, 0, 1]]";
  const std::string K = "\n  K: [[500, 0, 640], [0, 500, 480], [0, 0, 1]]";
  CHECK_NOTHROW(parseCamera(head + H + "\n", "C.yaml"));
  bad("camera:\n  image_size: [1280, 0]\n  " + H + "\n", "C.yaml:2: key 'camera.image_size'");
  bad(head + "H_image_floor: [[1, 2, 3], [2, 4, 6], [0, 0, 1]]\n",
      "C.yaml:3: key 'camera.H_image_floor': expected an invertible 3x3 matrix");
  bad(head + "H_image_floor: [[1, 0], [0, 1]]\n", "key 'camera.H_image_floor'");
  bad(head + "H_image_floor: [[.nan, 0, 50], [0, -100, 900], [0, 0, 1]]\n", "finite");
  bad(head + H + "\n  distortion: [-0.1, 0.01]\n", "key 'camera.K'");
  bad(head + H + K + "\n  distortion: [-0.1, 0.01, 0]\n", "key 'camera.distortion'");
  bad(head + H + "\n  K: [[500, 1, 640], [0, 500, 480], [0, 0, 1]]\n  distortion: [-0.1, 0.01]\n",
      "C.yaml:4: key 'camera.K'");
  bad(head + H + "\n  focal: 3\n", "unknown key 'focal'");
}

TEST_CASE("the camera file is read, written and checked by its field descriptions") {
  CameraModel c = test::ceilingCamera(1280, 960, 1000.0, 8.0, 0.3, 0.7);
  c.H_image_floor = normalizedHomography(c.H_image_floor, c.width_px, c.height_px);  // as read
  LensDistortion lens;
  lens.K << 500, 0, 640, 0, 510, 480, 0, 0, 1;
  lens.coeffs = {-0.1, 0.01, 0.001, -0.002, 0.0};
  c.lens = lens;
  // The writer and the reader are the descriptions': what one writes the other reads back equal.
  const CameraModel back = parseCamera(cameraYaml(c), "C.yaml");
  const auto diff = fields::firstDifference(c, back, "");
  CHECK_MESSAGE(!diff, (diff ? diff->key + ": " + diff->mine + " vs " + diff->theirs : ""));
  // A lens of two coefficients leaves the other three zero.
  const std::string two = "camera:\n  image_size: [1280, 960]\n  H_image_floor: [[100, 0, 50], "
                          "[0, -100, 900], [0, 0, 1]]\n  K: [[500, 0, 640], [0, 500, 480], [0, 0, 1]]\n"
                          "  distortion: [-0.1, 0.01]\n";
  const CameraModel read = parseCamera(two, "C.yaml");
  REQUIRE(read.lens.has_value());
  CHECK(read.lens->coeffs == std::array<double, 5>{-0.1, 0.01, 0.0, 0.0, 0.0});
  // Paths of the fields, as messages name them.
  CHECK(fields::pathOf(&CameraModel::width_px) == "camera.image_size");
  CHECK(fields::pathOf(&CameraModel::H_image_floor) == "camera.H_image_floor");
  // K and distortion come together: the tree says so (the schema's dependentRequired).
  std::vector<std::pair<std::string, const fields::FieldInfo*>> rows;
  const std::vector<fields::FieldInfo> tree = fields::describeTree<CameraModel>();
  fields::flattenPaths(tree, "", &rows);
  bool k_with_distortion = false;
  for (const auto& [path, f] : rows)
    if (path == "camera.K") k_with_distortion = f->with == std::vector<std::string>{"distortion"};
  CHECK(k_with_distortion);
  // Out-of-domain values are refused by the description's validation too.
  CameraModel wide = c;
  wide.width_px = 0;
  CHECK_THROWS_WITH_AS(validate(wide), doctest::Contains("key 'camera.image_size'"), ParamError);
}
