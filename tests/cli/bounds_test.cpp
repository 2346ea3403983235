// Bounds where input meets the libraries: each reproducer of a crash or a
// hang is bad input (exit 2, one line) found before OpenCV, Ipopt or Ceres
// is handed it, or is bounded; docs/formats.md "Limits" lists the bounds.

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/cli_runner.hpp"
#include "support/process.hpp"
#include "support/test_data.hpp"

using quadtrack::test::cli;
using quadtrack::test::checkBadInput;
using quadtrack::test::contains;
using quadtrack::test::oneLine;
using Outcome = quadtrack::test::CliOutcome;
namespace fs = std::filesystem;
using quadtrack::test::kData;
using quadtrack::test::kExamples;
using quadtrack::test::kLeg;
using quadtrack::test::kScenario;
using quadtrack::test::madeDir;
using quadtrack::test::slurpFile;

namespace {

const std::string kCamera = kExamples + "/ceiling_camera.yaml";

using quadtrack::test::writeFile;

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// A scenario of the test data with its start or goal moved.
std::string scenarioWith(const fs::path& dir, const std::string& key, const std::string& value) {
  std::string text = slurpFile(kScenario);
  const std::size_t at = text.find(key + ":");
  REQUIRE(at != std::string::npos);
  const std::size_t end = text.find('\n', at);
  text.replace(at, end - at, key + ": " + value);
  return writeFile(dir / (key + ".yaml"), text);
}

// The big-endian bytes of a PNG header (signature and IHDR) claiming w x h.
std::string pngHeader(std::uint32_t w, std::uint32_t h) {
  std::string b("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (std::uint32_t v : {w, h})
    for (int s = 24; s >= 0; s -= 8) b += static_cast<char>((v >> s) & 0xff);
  b += std::string("\x08\x00\x00\x00\x00", 5);  // 8-bit grey, then a CRC that is wrong
  return b + std::string(4, '\0');
}

}  // namespace

TEST_CASE("render --blur is bounded: huge, overflowing and slow sigmas are bad input") {
  const fs::path dir = madeDir("bounds_blur");
  for (const char* blur : {"9223372036854775808", "1e6", "5000", "20.5"}) {
    checkBadInput(cli({"render", "--scenario", kScenario, "--camera", kCamera, "--out",
                       (dir / "x.png").string(), "--blur", blur}),
                  "key '--blur': expected a sigma in [0, 20] px");
  }
  CHECK_FALSE(fs::exists(dir / "x.png"));
}

TEST_CASE("camera image sizes and image files are bounded in pixels before anything is allocated or decoded") {
  const fs::path dir = madeDir("bounds_pixels");
  const std::string big =
      writeFile(dir / "big.yaml", replaced(slurpFile(kCamera), "[1280, 960]", "[50000, 50000]"));
  checkBadInput(cli({"render", "--scenario", kScenario, "--camera", big, "--out",
                     (dir / "x.png").string()}),
                "at most 25 megapixels");
  // A PNG whose header says 20000 x 20000 is refused from the header.
  const std::string png = writeFile(dir / "huge.png", pngHeader(20000, 20000));
  checkBadInput(cli({"detect", "--image", png}), "found a PNG of 20000x20000 pixels");
  checkBadInput(cli({"calibrate", "camera", "--image", png, "--square", "0.03"}),
                "at most 25 megapixels");
}

TEST_CASE("a floating-point TIFF is refused from its header instead of a slow search for a chessboard") {
  const fs::path dir = madeDir("bounds_tiff");
  const std::string tif = (fs::path(QUADTRACK_TEST_DATA_DIR) / "../../fuzz/seeds/image/float32.tif").string();
  checkBadInput(cli({"calibrate", "camera", "--image", tif, "--square", "0.03"}),
                "found a TIFF of floating-point samples");
  checkBadInput(cli({"detect", "--image", tif}), "floating-point");
}

TEST_CASE("a corrupt PNG or JPEG prints the tool's one line only, not libpng's or libjpeg's") {
  const fs::path dir = madeDir("bounds_codecs");
  const std::string png = slurpFile(kData + "/vision/detect_blob.png");
  const std::string jpg = slurpFile(kData + "/vision/left01.jpg");
  const std::string cut_png = writeFile(dir / "cut.png", png.substr(0, png.size() / 2));
  const std::string cut_jpg = writeFile(dir / "cut.jpg", jpg.substr(0, jpg.size() / 2));
  const std::string bad_png = writeFile(dir / "bad.png", pngHeader(64, 64) + std::string(100, 'x'));
  for (const std::string& image : {cut_png, bad_png, cut_jpg}) {
    const quadtrack::test::ProcessOutcome o = quadtrack::test::runQuadtrack({"detect", "--image", image});
    CHECK_MESSAGE(!contains(o.err, "libpng"), o.err);
    CHECK_MESSAGE(!contains(o.err, "Premature end"), o.err);
    CHECK_MESSAGE(!contains(o.err, "imread_"), o.err);
    if (o.code == 2) CHECK_MESSAGE(oneLine(o.err), o.err);
    else CHECK_MESSAGE(o.code == 0, o.err);  // a cut JPEG decodes, grey below the cut
  }
}

TEST_CASE("calibrate camera --board below 3x3 is bad input, not OpenCV's exception") {
  checkBadInput(cli({"calibrate", "camera", "--image", kData + "/vision/left01.jpg", "--board",
                     "2x2", "--square", "0.03"}),
                "key '--board': expected COLSxROWS inner corners, each in [3, 100]");
}

TEST_CASE("--points scaled by 1e150 is bad input naming the line, not a failure of Ceres") {
  const fs::path dir = madeDir("bounds_points");
  const std::string points =
      writeFile(dir / "p.csv", "u,v,x,y\n100,120,0,0\n500,118,2e150,0\n505,400,2,1.5\n98,405,0,1.5\n");
  checkBadInput(cli({"calibrate", "camera", "--points", points}),
                "p.csv:3: key 'x': expected a floor coordinate within +-10000 m, found 2e+150");
  const std::string pixels = writeFile(dir / "u.csv", "u,v,x,y\n1e150,120,0,0\n");
  checkBadInput(cli({"calibrate", "camera", "--points", pixels}), "u.csv:2: key 'u'");
}

TEST_CASE("reach: a point at 1e308 and a link of 1e200 m are bad input, not Ipopt's Invalid_Number_Detected") {
  const fs::path dir = madeDir("bounds_reach");
  checkBadInput(cli({"reach", "--leg", kLeg, "--point", "1e308,1e308,1e308"}),
                "key '--point': expected x,y,z each within +-10000 m");
  const std::string leg = replaced(slurpFile(kLeg), "a: [0.02,", "a: [1e200,");
  checkBadInput(cli({"reach", "--leg", writeFile(dir / "leg.yaml", leg), "--directions", "4"}),
                "key 'leg.a[0]': expected a length in (0, 1000] m");
}

TEST_CASE("tune controller --gain-bounds 1e-300:1e300 is bad input on one line") {
  checkBadInput(cli({"tune", "controller", "--leg", kLeg, "--max-joint-speed", "5", "--form",
                     "full", "--gain-bounds", "1e-300:1e300"}),
                "key '--gain-bounds': expected MIN:MAX with 0.001 <= MIN < MAX <= 10000");
}

TEST_CASE("tune planner --max-evals 1 evaluates once and says 1/1") {
  const fs::path dir = madeDir("bounds_maxevals");
  REQUIRE(cli({"scenarios", "generate", "--count", "3", "--out", (dir / "w").string()}).code == 0);
  const Outcome o = cli({"tune", "planner", "--scenarios", (dir / "w").string(),
                         "--min-clearance", "0.1", "--max-evals", "1", "--json"});
  REQUIRE(o.code == 0);
  CHECK_MESSAGE(contains(o.err, "1/1 evaluations"), o.err);
  CHECK_MESSAGE(!contains(o.err, "2/1"), o.err);
  CHECK(nlohmann::json::parse(o.out)["evaluations"] == 1);
}

TEST_CASE("a goal at 1e300 and a start at 1e154 are bad input, not a saddle or a path that never moves") {
  const fs::path dir = madeDir("bounds_coords");
  checkBadInput(cli({"plan", "--scenario", scenarioWith(dir, "goal", "[1e300, 1e300]")}),
                "key 'goal[0]': expected a coordinate within +-10000 m");
  checkBadInput(cli({"plan", "--scenario", scenarioWith(dir, "start", "[1e154, 0]")}),
                "key 'start[0]': expected a coordinate within +-10000 m");
}

TEST_CASE("more than 10000 obstacles are bad input, 10000 plan") {
  const fs::path dir = madeDir("bounds_obstacles");
  const auto world = [&](int n) {
    std::string text = "start: [0, 0]\ngoal: [8, 8]\nobstacles:\n";
    for (int i = 0; i < n; ++i)
      text += "  - {center: [" + std::to_string(20 + (i % 100)) + ", " + std::to_string(20 + i / 100) +
              "], radius: 0.1}\n";
    text += slurpFile(kScenario).substr(slurpFile(kScenario).find("planner:"));
    return writeFile(dir / ("w" + std::to_string(n) + ".yaml"), text);
  };
  checkBadInput(cli({"plan", "--scenario", world(10001)}),
                "key 'obstacles': expected at most 10000 obstacles");
  const Outcome ok = cli({"plan", "--scenario", world(10000), "--json"});
  CHECK_MESSAGE(ok.code == 0, ok.err);
}
