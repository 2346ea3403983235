#pragma once
// The `quadtrack` command line, as a function so tests can run it in-process.
// Exit codes: 0 success (a plan that stalls is a result), 1 a runtime failure
// that is not the input's fault (e.g. gnuplot failed), 2 bad input.

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>
#include <string>

namespace quadtrack::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

/// Where a command writes: `out` is stdout (one JSON object with --json),
/// `err` is stderr (messages, progress).
struct Streams {
  std::ostream& out;
  std::ostream& err;
};

/// A subcommand's action, run after parsing succeeded.
using Action = std::function<int(Streams&)>;

/// Each capability registers its subcommands; `select` is how a subcommand
/// says it was chosen (call it from the subcommand's callback).
struct Registry {
  CLI::App& app;
  std::function<void(Action)> select;
};

/// The subcommand `name` of `parent`, created (requiring one subcommand of its
/// own) on first use. For command groups that several capabilities extend,
/// such as `calibrate camera` and `calibrate leg`.
CLI::App* commandGroup(CLI::App& parent, const std::string& name, const std::string& description);

void registerCoreCommands(Registry& registry);    // run, plan, track
void registerVisionCommands(Registry& registry);  // detect, calibrate camera, render
void registerVerifyCommands(Registry& registry);  // reach, verify lyapunov|descent (verify/)
/// calibrate leg, simulate measurements, scenarios generate, tune planner, tune controller (tune/)
void registerTuneCommands(Registry& registry);

int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace quadtrack::cli
