// Plan and track in a few lines, with the core library only (Eigen).
#include <cstdio>
#include <quadtrack/control/controller.hpp>
#include <quadtrack/gait/crab_steps.hpp>
#include <quadtrack/plan/scenario.hpp>

int main() {
  quadtrack::Scenario world;  // start (0, 0), goal (8, 8), Table I gains
  world.obstacles = {{Eigen::Vector2d(4.0, 3.8), 0.25}};
  const quadtrack::PlanResult path =
      quadtrack::plan(quadtrack::makeField(world), world.planner, world.start_W);
  const auto steps = quadtrack::discretizePath(path.path_W, world.step_r_m);
  if (steps.empty()) return 1;  // the plan did not move (start at a critical point)

  const quadtrack::LegParams leg;            // the paper's leg, Tables II/III
  const quadtrack::ControllerParams control;  // K = 5 I, RK4 at 1 ms
  const quadtrack::TrackResult first =
      quadtrack::simulateCrabStep(leg, control, steps.front().r_m, steps.front().beta_rad);

  std::printf("plan %s: %zu crab steps; first step (r = %.3f m, beta = %.3f rad) settles in %.3f s\n",
              quadtrack::statusName(path.status), steps.size(), steps.front().r_m,
              steps.front().beta_rad, first.settle_time_s);
  return path.reached() && first.converged ? 0 : 1;
}
