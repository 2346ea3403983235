// The output flags of the registered commands (docs/commands/outputs.md), as
// data the output contract test walks.

#include <algorithm>
#include <stdexcept>

#include "src/cli/cli.hpp"

namespace quadtrack::cli {

namespace {

// Option names that are outputs wherever they appear (--certificate is one
// in verify lyapunov, an input in check-certificate: declared, not listed).
const std::vector<std::string> kOutputNames = {"--out",      "--log",   "--overlay",
                                               "--commands", "--truth", "--checkpoint"};

void undeclared(const CLI::App& app, const std::vector<OutputFlag>& declared,
                std::vector<std::string>& found) {
  const std::string command = commandPath(&app);
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& n : kOutputNames) {
      if (option->check_lname(n.substr(2)) &&
          std::none_of(declared.begin(), declared.end(), [&](const OutputFlag& f) {
            return f.command == command && f.flag == n;
          }))
        found.push_back(command + " " + n);
    }
  }
  for (const CLI::App* sub : app.get_subcommands({})) undeclared(*sub, declared, found);
}

}  // namespace

std::string commandPath(const CLI::App* cmd) {
  std::string path;
  for (const CLI::App* a = cmd; a != nullptr && a->get_parent() != nullptr; a = a->get_parent())
    path = a->get_name() + (path.empty() ? "" : " " + path);
  return path;
}

void declareOutput(Registry& registry, CLI::App* cmd, const std::string& flag,
                   OutputFlag declared) {
  declared.command = commandPath(cmd);
  declared.flag = flag;
  registry.outputs.push_back(std::move(declared));
}

void declareCheckpoint(Registry& registry, CLI::App* cmd, OutputFlag out) {
  const auto flag = std::find(out.example.begin(), out.example.end(), "--out");
  if (flag == out.example.end() || flag + 1 == out.example.end() || flag[1] != "{out}")
    throw std::logic_error(commandPath(cmd) + ": a checkpoint's quick run is its --out run");
  *flag = "--checkpoint";
  out.kind = OutputKind::kJournal;
  out.extension = ".ck";
  out.kill_test = false;
  declareOutput(registry, cmd, "--checkpoint", std::move(out));
}

void addTunerOutputs(Registry& registry, CLI::App* cmd, std::string& out, const std::string& help,
                     OutputFlag run) {
  run.kind = OutputKind::kFile;
  run.extension = ".yaml";
  run.kill_test = true;
  addOutput(registry, cmd, "--out", out, help, run);
  declareCheckpoint(registry, cmd, std::move(run));
}

CLI::Option* addOutput(Registry& registry, CLI::App* cmd, const std::string& flag,
                       std::string& value, const std::string& help, OutputFlag declared) {
  CLI::Option* option = cmd->add_option(flag, value, help);
  declareOutput(registry, cmd, flag, std::move(declared));
  return option;
}

std::vector<OutputFlag> registeredOutputs() {
  CLI::App app;
  Registry registry{app, [](Action) {}, {}, {}, {}, io::inputFormats(), io::outputFormats()};
  registerCommands(registry);
  return registry.outputs;
}

std::vector<std::string> undeclaredOutputOptions() {
  CLI::App app;
  Registry registry{app, [](Action) {}, {}, {}, {}, io::inputFormats(), io::outputFormats()};
  registerCommands(registry);
  std::vector<std::string> found;
  undeclared(app, registry.outputs, found);
  return found;
}

}  // namespace quadtrack::cli
