#pragma once
// What `quadtrack export mjcf` and `quadtrack walk --physics mujoco` print
// and write, built by the
// library (in the manner of Ceres' Solver::Summary): the walk under MuJoCo
// with the robot it was simulated on, in words (briefReport), as summary.json's
// "physics" object (toJson), as CSV (samplesCsv, slipCsv), and as the files of
// the results folder (walkFiles: the CSVs, the figures, the animation).

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtrack/app/result_files.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/physics/offscreen.hpp"
#include "quadtrack/physics/simulation.hpp"
#include "quadtrack/physics/walking_robot.hpp"

namespace quadtrack::physics {

/// `export mjcf --json`: {"file", "robot", "legs", "hinge_joints", "actuators",
/// "total_mass", "standing_height", "timestep"} of the model written to `file`
/// from the robot file `source`.
nlohmann::json modelJson(const std::string& file, const std::string& source,
                         const PhysicsRobot& robot, const Simulation& sim);
/// `export mjcf --json` (modelJson).
io::OutputFormat modelOutputFormat();
/// `export mjcf`: "quadtrack export mjcf: FILE (robot SOURCE): N legs, ...\n".
std::string modelReport(const std::string& file, const std::string& source,
                        const PhysicsRobot& robot, const Simulation& sim);

struct PhysicsWalkSummary {
  PhysicsRobot robot;
  PhysicsWalkResult walk;
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  double wall_time_s = 0.0, cpu_time_s = 0.0;  // of the simulation
  double cycle_time_s = 0.0;                   // the gait's (the animation's time-lapse)

  /// "physics: MuJoCo did not fall; max roll ..." (no '\n').
  std::string briefReport() const;
  /// summary.json's walk.physics (docs/formats.md).
  nlohmann::json toJson() const;
  /// Its description (walk's `physics` section: its schema and keys).
  static io::OutputSection outputSection();
  /// physics.csv: t, CoM (simulated and kinematic), roll, pitch, yaw, the
  /// contact margin (-1 without contacts), each leg's contact and normal force.
  std::string samplesCsv() const;
  /// slip.csv: stay, leg, t_touch_down, t_lift_off, slip.
  std::string slipCsv() const;
};

/// simulateWalkPhysics with its wall and CPU time.
PhysicsWalkSummary walkUnderPhysics(const RobotDescription& robot, const GaitSchedule& schedule,
                                    const PhysicsParams& physics, const WalkOptions& options,
                                    const Eigen::Vector2d& goal_W);

/// The physics figures' gnuplot script (plot/physics.gp): the CoM path and
/// the foot slip; with `closed_loop` also the camera-filter estimate
/// (closed_loop.csv, open_loop.csv).
std::string figuresScript(bool closed_loop);
/// The figures it draws.
std::vector<std::string> figureNames(bool closed_loop);

/// A video written frame by frame: each frame is encoded when it is given and
/// never held, so a long walk's animation needs the memory of one frame
/// (docs/commands/outputs.md: streams are written as they go).
class FrameStream {
 public:
  virtual ~FrameStream() = default;
  /// Encodes one RGB frame (every frame of a video has one size).
  virtual void add(const RgbImage& frame) = 0;
  /// Closes the video, which then exists whole at its path; "" or why not.
  virtual std::string finish() = 0;
};

/// Opens a video at `path` for frames at `fps` (a capability that can encode
/// video provides one: loop::mp4Encoder).
using FrameEncoder = std::function<std::unique_ptr<FrameStream>(const std::string& path, double fps)>;

/// MuJoCo's own view of the walk (OffscreenRenderer, 640 x 480): real time for
/// the first seconds, then one frame per gait cycle, each given to the stream
/// `encode` opens as it is rendered. Returns "" or why not (no encoder: this
/// build cannot encode video).
std::string writeAnimation(const std::string& path, const PhysicsWalkSummary& summary,
                           const FrameEncoder& encode);

/// The folder's files: physics.csv, slip.csv, the figures, physics.mp4.
app::ResultFiles walkFiles(const PhysicsWalkSummary& summary, const FrameEncoder& encode);

}  // namespace quadtrack::physics
