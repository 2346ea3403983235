#include "src/cli/cli.hpp"

#include <cerrno>
#include <cstdlib>
#include <iostream>
#include <optional>

#include "quadtrack/common/param_error.hpp"
#include "quadtrack/common/printable.hpp"
#include "quadtrack/io/input_error.hpp"
#include "quadtrack/io/text.hpp"

namespace quadtrack::cli {

CLI::App* commandGroup(CLI::App& parent, const std::string& name, const std::string& description) {
  for (CLI::App* sub : parent.get_subcommands({})) {
    if (sub->get_name() == name) return sub;
  }
  CLI::App* group = parent.add_subcommand(name, description);
  group->require_subcommand(1);
  return group;
}

namespace {

// The deepest subcommand the parser entered.
const CLI::App* deepestParsed(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) return deepestParsed(*sub);
  return &app;
}

// CLI11's message, made to name what was expected and what was found where it
// does not already.
std::string parseErrorLine(const CLI::App& app, const CLI::ParseError& e) {
  const CLI::App* where = deepestParsed(app);
  std::string command;
  for (const CLI::App* a = where; a != nullptr && a != &app; a = a->get_parent())
    command = " " + a->get_name() + command;
  command = "quadtrack" + command;
  // A word where a command was required: an unknown command.
  const std::vector<std::string> rest = where->remaining();
  if (!rest.empty() && !where->get_subcommands({}).empty() && where->get_subcommands().empty()) {
    std::string known;
    for (const CLI::App* sub : where->get_subcommands({}))
      known += (known.empty() ? "" : ", ") + sub->get_name();
    return command + ": expected a command (" + known + "), found '" + rest.front() + "'";
  }
  std::string message = e.what();
  // "Could not convert: --r = abc"
  const std::string conversion = "Could not convert: ";
  const std::size_t eq = message.find(" = ");
  if (dynamic_cast<const CLI::ConversionError*>(&e) != nullptr &&
      message.rfind(conversion, 0) == 0 && eq != std::string::npos) {
    const std::string name = message.substr(conversion.size(), eq - conversion.size());
    const CLI::Option* option = where->get_option_no_throw(name);
    const std::string type = option != nullptr ? option->get_type_name() : "";
    const char* expected = type == "UINT"  ? "an integer >= 0"
                           : type == "INT" ? "an integer"
                                           : "a number";
    return command + ": option '" + name + "': expected " + expected + ", found '" +
           message.substr(eq + 3) + "'";
  }
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  return command + ": " + message;
}

// What CLI11 lets through: an empty text value (`--out ""`, which would
// silently write nothing or fail later without naming the flag), text that is
// not UTF-8, and a negative
// number for an unsigned option (which it wraps around). Returns the error
// line, or "".
std::string givenValueError(const CLI::App& app, const std::string& command) {
  for (const CLI::Option* option : app.get_options()) {
    if (option->count() == 0 || option->get_type_size_max() == 0) continue;  // absent, or a flag
    const std::string type = option->get_type_name();
    for (const std::string& value : option->results()) {
      const std::string flag = command + ": option '" + option->get_name() + "': expected ";
      if (type == "TEXT" && value.empty()) return flag + "a path or text, found ''";
      // Paths and names go on into messages and JSON (summary.json, --json),
      // which hold only UTF-8 (docs/formats.md#names): refused before any work.
      if (const auto bad = io::invalidUtf8Offset(value))
        return flag + "a path or text in UTF-8, found " + io::byteAt(value, *bad);
      if (type == "UINT" && value.find('-') != std::string::npos)
        return flag + "an integer >= 0, found '" + value + "'";
      // CLI11 reads integers with strtoull/strtoll, which clamp what does not
      // fit to the largest value without a word: refused, not clamped.
      if (type == "UINT" || type == "INT") {
        errno = 0;
        if (type == "UINT") (void)std::strtoull(value.c_str(), nullptr, 0);
        else (void)std::strtoll(value.c_str(), nullptr, 0);
        if (errno == ERANGE)
          return flag + (type == "UINT" ? "an integer in [0, 2^64 - 1]" : "an integer in [-2^63, 2^63 - 1]") +
                 ", found '" + value + "'";
      }
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    const std::string line = givenValueError(*sub, command + " " + sub->get_name());
    if (!line.empty()) return line;
  }
  return "";
}

}  // namespace

// Each capability's commands, those of the components built.
void registerCommands(Registry& registry) {
  registerCoreCommands(registry);
  registerWalkCommands(registry);
#ifdef QUADTRACK_WITH_VISION
  registerVisionCommands(registry);
  registerWalkVideo(registry);
#endif
#ifdef QUADTRACK_WITH_VERIFY
  registerVerifyCommands(registry);
#endif
#ifdef QUADTRACK_WITH_TUNE
  registerTuneCommands(registry);
#endif
#ifdef QUADTRACK_WITH_NET
  registerNetCommands(registry);
#endif
#ifdef QUADTRACK_WITH_GAITTUNE
  registerGaitTuneCommands(registry);
#endif
#ifdef QUADTRACK_WITH_PHYSICS
  registerPhysicsCommands(registry);
#else
  registerPhysicsUnavailable(registry);
#endif
  registerSchemaCommand(registry);
}

namespace {

// The chosen command, its errors turned into one line and an exit code.
int runAction(const Action& action, Streams& streams) {
  std::ostream& err = streams.err;
  try {
    return action(streams);
  } catch (const io::InputError& e) {
    err << e.what() << "\n";  // printable already
    return kExitBadInput;
  } catch (const ParamError& e) {
    err << "quadtrack: " << printable(e.what()) << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    err << "quadtrack: error: out of memory\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    err << "quadtrack: error: " << printable(e.what()) << "\n";
    return kExitFailure;
  }
}

}  // namespace

int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"quadtrack: ceiling camera to joint commands for a crab-gait quadruped, after "
               "'Path Tracking Controller of Quadruped Robot for Obstacle Avoidance Using "
               "Potential Functions Method'. All quantities in SI units (m, rad, s).",
               "quadtrack"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "quadtrack 0.1.0");

  std::optional<Action> chosen;
  Registry registry{app, [&chosen](Action action) { chosen = std::move(action); }, {}, {}, {},
                    io::inputFormats(), io::outputFormats()};
  registerCommands(registry);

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
    err << printable(parseErrorLine(app, e)) << " (see --help)\n";
    return kExitBadInput;
  }
  if (!chosen) {
    err << "quadtrack: no command given (see quadtrack --help)\n";
    return kExitBadInput;
  }
  if (const std::string bad = givenValueError(app, "quadtrack"); !bad.empty()) {
    err << printable(bad) << " (see --help)\n";
    return kExitBadInput;
  }
  return runAction(*chosen, streams);
}

}  // namespace quadtrack::cli
