#pragma once
// The `quadtrack` command line, as a function so tests can run it in-process.
// Exit codes: 0 success (a plan that stalls is a result), 1 a runtime failure
// that is not the input's fault (e.g. gnuplot failed), 2 bad input.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "quadtrack/app/walk_job.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/gait/crab_steps.hpp"
#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_formats.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/plan/planner.hpp"
#include "quadtrack/plan/scenario.hpp"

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

/// A world that an optional component gives `quadtrack run` in place of the
/// scenario's (vision: `run --image`), with what it adds to the results.
struct RunWorld {
  Scenario scenario;      ///< the world, with the scenario file's settings kept
  std::string source;     ///< replaces the scenario's source in messages and the summary
  std::string line;       ///< printed after run's first line
  std::string summary_key;
  nlohmann::json summary; ///< summary.json[summary_key]
  /// Extra files (name, content) of the run, from its plan and steps.
  std::function<std::vector<std::pair<std::string, std::string>>(
      const std::vector<Eigen::Vector2d>& path_W, const std::vector<CrabStep>& steps)>
      files;
};

/// How an optional component extends `run`: it adds its options to the `run`
/// subcommand and returns a world when they were given.
struct RunExtension {
  std::function<std::optional<RunWorld>(const Scenario& settings)> world;
  /// The input files of the extension's options (checked apart from --out).
  std::function<std::vector<io::PathArg>()> inputs;
};

/// What an optional component adds to `walk` (physics: --physics, --camera,
/// --closed-loop): it adds its options to the `walk` subcommand; `check`
/// runs before the walk (bad input first), `run` after the kinematic walk,
/// returning nothing when its options were not given.
struct WalkAddition {
  app::WalkExtras extras;
  std::vector<std::string> lines;  ///< printed after walk's own lines
  /// Set by extras.write when a figure or video it owes failed: the walk then
  /// prints it and exits 1.
  std::shared_ptr<std::string> error_ptr;
};
struct WalkExtension {
  std::function<void(const app::WalkInputs&)> check;
  std::function<std::optional<WalkAddition>(const app::WalkInputs&, const app::WalkOutcome&, bool figures)> run;
  std::vector<std::string> file_names;  ///< removed by a walk that does not write them
  /// The input files of the extension's options (checked apart from --out).
  std::function<std::vector<io::PathArg>()> inputs;
};

/// What an output flag names (docs/commands/outputs.md): a results folder
/// (io::ResultFolder), a single file (io::OutputFile), or a journal that a
/// rerun resumes from (tune --checkpoint: appended as the job goes, locked).
enum class OutputKind { kFolder, kFile, kJournal };

/// An output flag of a registered command, with a quick run of the command
/// that writes it. The output contract test (tests/cli/output_contract_test.cpp)
/// runs the hostile-output matrix and the kill test on every one, so a
/// command's outputs are declared here (addOutput), never only added as options.
struct OutputFlag {
  std::string command;  ///< "walk", "export mjcf"
  std::string flag;     ///< "--out"
  OutputKind kind = OutputKind::kFolder;
  /// A file output's extension (".xml"): the quick run's file is named with it.
  std::string extension;
  /// Arguments after the command for a quick run that writes the output:
  /// "{out}" is the output's path; "@path" an input file or folder of the
  /// repository, "@{prep}/name" one that `prepare` made (the tests work on
  /// copies, in the folder the run starts in); "{ipc}" a new ipc:// endpoint.
  std::vector<std::string> example;
  /// Arguments appended for a second, different result of the same command.
  std::vector<std::string> variant;
  /// A name for this example when a flag has several (walk --physics).
  std::string label;
  /// The quick run's exit code: 0, or what its report says (serve on a
  /// recording that ends exits 1, camera_ended, with its log written).
  int exit_code = 0;
  /// A results-writing run worth killing: the contract test kills it with
  /// SIGKILL at 20 random instants (the others get the matrix only, their
  /// write being one rename after the work).
  bool kill_test = false;
  /// quadtrack runs (all their arguments; "{prep}" a new folder, "@path" a
  /// repository file, "{ipc}" an endpoint) that make the example's inputs
  /// first, in order; empty: none.
  std::vector<std::vector<std::string>> prepare;
};

/// Each capability registers its subcommands; `select` is how a subcommand
/// says it was chosen (call it from the subcommand's callback).
struct Registry {
  CLI::App& app;
  std::function<void(Action)> select;
  std::vector<RunExtension> run_extensions;
  /// `walk`'s animation, from a capability that can encode video (vision);
  /// empty when none is built.
  app::WalkAnimator walk_animator;
  std::vector<WalkExtension> walk_extensions;
  /// The YAML input formats (`quadtrack schema`): io's, and those a component adds.
  std::vector<io::InputFormat> input_formats;
  /// The JSON outputs (`quadtrack schema`): io's, and those a component adds.
  std::vector<io::OutputFormat> output_formats;
  /// Every output flag of the registered commands (addOutput).
  std::vector<OutputFlag> outputs = {};
};

/// The command path of `cmd` below the top ("export mjcf").
std::string commandPath(const CLI::App* cmd);

/// Adds the output option `flag` of `cmd` (storing into `value`) and declares
/// it with its quick run (OutputFlag::example and the rest, command and flag
/// filled in). Returns the option.
CLI::Option* addOutput(Registry& registry, CLI::App* cmd, const std::string& flag,
                       std::string& value, const std::string& help, OutputFlag declared);
/// One more quick run of an output already added (a variant such as --physics).
void declareOutput(Registry& registry, CLI::App* cmd, const std::string& flag,
                   OutputFlag declared);
/// Declares the `--checkpoint` journal of a tuning job from its `--out` file
/// output `out`: the same quick run writing the journal instead. A journal is
/// resumed, not replaced (outputs.md), so it gets the matrix but no kill test
/// of its own; tests/cli/kill_test.cpp kills and resumes it.
void declareCheckpoint(Registry& registry, CLI::App* cmd, OutputFlag out);

/// A tuner's two outputs: --out, the tuned YAML file (`help`), kill-tested on
/// `run` (its example ends "--out", "{out}"), and its --checkpoint on the same run.
void addTunerOutputs(Registry& registry, CLI::App* cmd, std::string& out, const std::string& help,
                     OutputFlag run);

/// Every output flag of the commands this build registers.
std::vector<OutputFlag> registeredOutputs();
/// The options of this build named as outputs are (--out, --log, --overlay,
/// --commands, --truth, --checkpoint) that no addOutput declared, as "command flag": the contract
/// test fails on any, so that an output cannot be added around it.
std::vector<std::string> undeclaredOutputOptions();
/// Puts another layer's description into input format `format`'s external
/// section `key` (the robot file's physics and link sections).
void describeSection(Registry& registry, const std::string& format, const std::string& key,
                     std::vector<fields::FieldInfo> children);

/// Adds another layer's section `key` (its schema) to output `output`'s
/// schema: a key that output has when that layer's options were given (run's
/// vision, walk's physics).
void describeOutputSection(Registry& registry, const std::string& output, const std::string& key,
                           std::function<io::OutputSection()> section);

/// Library errors name struct fields (ParamError::key); a command's flags for them.
using FlagMap = std::map<std::string, std::string>;

/// Runs `body`, re-throwing a ParamError whose key is in `flags` under the
/// flag's name (expected and found kept); other errors pass unchanged.
template <typename Body>
auto withFlags(const FlagMap& flags, const Body& body) -> decltype(body()) {
  try {
    return body();
  } catch (const ParamError& e) {
    auto flag = flags.find(e.key());
    // A vector's element (`key[1]`) is set by its field's flag.
    if (flag == flags.end()) flag = flags.find(e.key().substr(0, e.key().find('[')));
    if (flag == flags.end()) throw;
    throw ParamError(flag->second, e.expected(), e.found());
  }
}

/// The flags S's description gives its fields (Field::flag), keyed by the
/// fields' YAML paths under `prefix`: the mapping withFlags applies.
/// `extra`: keys of a library's other arguments (a list of files) and their flags.
template <typename S>
FlagMap flagsOf(const std::string& prefix = "", FlagMap extra = {}) {
  const std::vector<fields::FieldInfo> tree = fields::describeTree<S>();
  std::vector<std::pair<std::string, const fields::FieldInfo*>> rows;
  fields::flattenPaths(tree, prefix, &rows);
  FlagMap out = std::move(extra);
  for (const auto& [path, f] : rows)
    if (!f->flag.empty()) out[path] = f->flag;
  return out;
}

/// The tuners' argument beside their settings (tune planner, tune gait): the
/// worlds of --scenarios, which the libraries name `worlds` or `paths`.
inline const FlagMap kScenarioWorldFlags = {{"worlds", "--scenarios"}, {"paths", "--scenarios"}};

/// Calls fn(descriptor) for the Field of S's description that is `member`.
template <typename S, typename T, typename Fn>
void withField(T S::*member, Fn&& fn) {
  fields::forEach<S>([&](const auto& d) {
    using D = std::decay_t<decltype(d)>;
    if constexpr (fields::detail::IsField<D>::value) {
      if constexpr (std::is_same_v<typename D::Type, T>)
        if (d.member == member) fn(d);
    }
  });
}

/// The flag S's description gives `member` (the option's name, written once).
template <typename S, typename T>
std::string flagName(T S::*member) {
  std::string flag;
  withField(member, [&](const auto& d) {
    if (d.flag_ != nullptr) flag = d.flag_;
  });
  if (flag.empty()) throw std::logic_error("a field without a flag in its description");
  return flag;
}

/// The value of enum field `member` that its flag gave as `name`: CLI11 reads
/// the flag into a std::string (initialised to the default's name, which
/// --help shows), read here by the field's name table; a name the field does
/// not allow is bad input naming the flag and the names, as a file's would be.
template <typename S, typename E>
E enumFlag(E S::*member, const std::string& name) {
  static_assert(std::is_enum_v<E>, "enumFlag is for an enum field");
  fields::Domain domain;
  withField(member, [&](const auto& d) { domain = d.domain; });
  const std::optional<E> v = fields::parseAllowed<E>(name, domain);
  if (!v)
    throw ParamError(flagName(member), fields::expectedName(fields::namesOf<E>(domain.except), domain),
                     "'" + name + "'");
  return *v;
}

/// The subcommand `name` of `parent`, created (requiring one subcommand of its
/// own) on first use. For command groups that several capabilities extend,
/// such as `calibrate camera` and `calibrate leg`.
CLI::App* commandGroup(CLI::App& parent, const std::string& name, const std::string& description);

void registerCoreCommands(Registry& registry);    // run, plan, track
void registerWalkCommands(Registry& registry);    // walk (src/cli/cmd_walk.cpp)
/// schema NAME: an input format's generated JSON Schema or key table (src/cli/cmd_schema.cpp);
/// after every component has added its formats.
void registerSchemaCommand(Registry& registry);
/// detect, calibrate camera, render, and run --image (after the core's)
void registerVisionCommands(Registry& registry);
/// walk's animation (src/cli/walk_video.cpp, with vision)
void registerWalkVideo(Registry& registry);
void registerVerifyCommands(Registry& registry);
void registerNetCommands(Registry& registry);     // sim, serve, replay (src/net/)  // reach, verify lyapunov|descent (verify/)
/// export mjcf, walk --physics (src/physics/), walk --closed-loop (src/loop/)
/// (after walk's)
void registerPhysicsCommands(Registry& registry);
/// Without physics: walk --physics/--camera/--closed-loop are bad input naming the option.
void registerPhysicsUnavailable(Registry& registry);
/// calibrate leg, simulate measurements, scenarios generate, tune planner, tune controller (tune/)
void registerTuneCommands(Registry& registry);
void registerGaitTuneCommands(Registry& registry);  // tune gait (src/cli/cmd_gait_tune.cpp)

/// Every capability's commands, those of the components built.
void registerCommands(Registry& registry);

int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace quadtrack::cli
