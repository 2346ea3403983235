#include "quadtrack/cli/cli.hpp"

#include <iostream>
#include <optional>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::cli {

CLI::App* commandGroup(CLI::App& parent, const std::string& name, const std::string& description) {
  for (CLI::App* sub : parent.get_subcommands({})) {
    if (sub->get_name() == name) return sub;
  }
  CLI::App* group = parent.add_subcommand(name, description);
  group->require_subcommand(1);
  return group;
}

int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"quadtrack: ceiling camera to joint commands for a crab-gait quadruped, after "
               "'Path Tracking Controller of Quadruped Robot for Obstacle Avoidance Using "
               "Potential Functions Method'. All quantities in SI units (m, rad, s).",
               "quadtrack"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "quadtrack 0.1.0");

  std::optional<Action> chosen;
  Registry registry{app, [&chosen](Action action) { chosen = std::move(action); }};
  registerCoreCommands(registry);
  registerVisionCommands(registry);
  registerVerifyCommands(registry);
  registerTuneCommands(registry);

  Streams streams{out, err};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    out << app.version() << "\n";
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // One line; the usage is one --help away.
    std::string message = e.what();
    for (char& c : message) {
      if (c == '\n') c = ' ';
    }
    err << "quadtrack: " << message << " (see quadtrack --help)\n";
    return kExitBadInput;
  }
  if (!chosen) {
    err << "quadtrack: no command given (see quadtrack --help)\n";
    return kExitBadInput;
  }
  try {
    return (*chosen)(streams);
  } catch (const io::InputError& e) {
    err << e.what() << "\n";
    return kExitBadInput;
  } catch (const ParamError& e) {
    err << "quadtrack: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    err << "quadtrack: error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace quadtrack::cli
