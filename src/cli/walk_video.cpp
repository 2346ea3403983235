// `walk`'s animation through vision's OpenCV video writer, registered when
// vision is built (the walk command itself is core and always built).

#include "quadtrack/vision/walk_animation.hpp"
#include "src/cli/cli.hpp"

namespace quadtrack::cli {

void registerWalkVideo(Registry& registry) {
  registry.walk_animator = [](const std::string& path, const app::WalkInputs& in,
                              const app::WalkOutcome& o) {
    const vision::WalkVideoReport v =
        vision::writeWalkAnimation(path, in.scenario, o.plan.path_W, in.robot, o.walk);
    app::AnimationReport r;
    r.written = v.written;
    r.file = path;
    r.error = v.error;
    r.frames = v.frames;
    r.seconds = v.seconds;
    return r;
  };
}

}  // namespace quadtrack::cli
