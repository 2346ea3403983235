// The paper's section V end to end against the library API: what `quadtrack
// run` calls. Usage: paper_reproduction [OUT_DIR]
#include <cstdio>
#include <iostream>
#include <quadtrack/app/paper_job.hpp>

int main(int argc, char** argv) {
  const std::string out_dir = argc > 1 ? argv[1] : "paper_results";
  const quadtrack::app::RunInputs inputs;  // paper scenario, leg and step, the default robot
  const quadtrack::app::RunOutcome outcome = quadtrack::app::computeRun(inputs);

  std::printf("plan: %s after %d iterations, %.3f m, min clearance %.3f m, %zu crab steps\n",
              quadtrack::statusName(outcome.plan.status), outcome.plan.iterations,
              outcome.plan.path_length_m, outcome.plan.min_clearance_m, outcome.steps.size());
  std::printf("leg step: settles in %.3f s, V monotone: %s\n", outcome.track.settle_time_s,
              outcome.track.v_monotone ? "yes" : "no");
  if (outcome.walk) {
    const quadtrack::WalkResult& walk = outcome.walk->walk;
    std::printf("walk: the robot %s the goal after %d crab steps (%.1f s), min margin %.4f m\n",
                walk.reached ? "reached" : "did not reach", walk.steps, walk.duration_s,
                walk.min_stability_margin_m);
  }
  for (const quadtrack::paper::PaperCheck& check : outcome.checks)
    std::printf("%-9s %s\n", check.agrees ? "agrees" : "DISAGREES", check.what.c_str());

  try {
    const auto written = quadtrack::app::writeRun(inputs, outcome, out_dir, true);
    std::printf("results in %s/ (figures %s)\n", out_dir.c_str(),
                written.figures.drawn ? "drawn" : written.figures.error.c_str());
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return outcome.plan.reached() && outcome.track.converged ? 0 : 1;
}
