// The walk's MuJoCo animation (physics.mp4) is a stream (docs/commands/outputs.md):
// every frame goes to the encoder as it is rendered, so a long walk's video
// needs the memory of one frame, not of all of them.
#include <doctest/doctest.h>
#include <unistd.h>

#include <fstream>
#include <memory>
#include <string>

#include "physics/physics_fixtures.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/summary.hpp"

using namespace quadtrack;
using namespace quadtrack::physics;

namespace {

constexpr double kSampleStep_s = 0.01;
constexpr int kSamples = 400;            // 4 s: inside the animation's real-time part (8 s at 25 fps)
constexpr int kExpectedFrames = 101;     // t = 0, 0.04, ..., 4.00
constexpr int kSettleFrames = 10;        // the renderer's and encoder's own buffers are made by then
constexpr std::size_t kFrameBytes = 640 * 480 * 3;
constexpr std::size_t kAllowedGrowthFrames = 20;  // held frames would be 90

std::size_t residentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

struct Recorded {
  int frames = 0, finished = 0, wrong_size = 0;
  std::size_t rss_settled = 0, rss_last = 0;
  std::string path;
  double fps = 0.0;
};

class RecordingStream final : public FrameStream {
 public:
  explicit RecordingStream(Recorded* r) : r_(r) {}
  void add(const RgbImage& frame) override {
    if (r_->finished > 0 || frame.width != 640 || frame.height != 480 ||
        frame.rgb.size() != kFrameBytes)
      ++r_->wrong_size;
    ++r_->frames;
    if (r_->frames == kSettleFrames) r_->rss_settled = residentBytes();
    r_->rss_last = residentBytes();
  }
  std::string finish() override {
    ++r_->finished;
    return "";
  }

 private:
  Recorded* r_;
};

}  // namespace

TEST_CASE("the walk's animation gives each frame to the encoder as it is rendered and holds none") {
  PhysicsWalkSummary summary;
  summary.robot = test::paperPhysicsRobot();
  summary.cycle_time_s = 1.0;
  const std::vector<double> standing = Simulation(summary.robot).positions();
  for (int k = 0; k <= kSamples; ++k) {
    PhysicsSample s;
    s.t_s = k * kSampleStep_s;
    s.qpos = standing;
    summary.walk.samples.push_back(s);
  }
  Recorded r;
  const FrameEncoder encoder = [&r](const std::string& path, double fps) -> std::unique_ptr<FrameStream> {
    r.path = path;
    r.fps = fps;
    return std::make_unique<RecordingStream>(&r);
  };
  REQUIRE(writeAnimation("walk/physics.mp4", summary, encoder) == "");
  CHECK(r.path == "walk/physics.mp4");
  CHECK(r.fps == 25.0);
  CHECK(r.frames == kExpectedFrames);
  CHECK(r.finished == 1);
  CHECK(r.wrong_size == 0);
  // Frames kept until the end would add 91 frames (83 MB) between the 10th and the last.
  const std::size_t growth = r.rss_last > r.rss_settled ? r.rss_last - r.rss_settled : 0;
  CHECK_MESSAGE(growth < kAllowedGrowthFrames * kFrameBytes,
                "resident memory grew by " << growth << " bytes over " << r.frames - kSettleFrames
                                           << " frames");
}

TEST_CASE("without an encoder the animation says why it is not written") {
  PhysicsWalkSummary summary;
  summary.robot = test::paperPhysicsRobot();
  CHECK(writeAnimation("physics.mp4", summary, FrameEncoder{}).find("not built") == 0);
}
