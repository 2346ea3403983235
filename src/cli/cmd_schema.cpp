// `quadtrack schema NAME`: the JSON Schema of an input format, generated from
// its field descriptions, or of a JSON output, generated from its output
// description (docs/schemas/NAME.schema.json is this output); with --keys its
// table of keys (the docs' pages show them between markers).

#include <stdexcept>
#include <string>

#include "src/cli/cli.hpp"

namespace quadtrack::cli {

void describeSection(Registry& registry, const std::string& format, const std::string& key,
                     std::vector<fields::FieldInfo> children) {
  for (io::InputFormat& f : registry.input_formats)
    if (f.name == format && fields::fillExternal(&f.fields, key, std::move(children))) return;
  throw std::logic_error("no external section " + key + " in input format " + format);
}

void describeOutputSection(Registry& registry, const std::string& output, const std::string& key,
                           std::function<io::OutputSection()> section) {
  for (io::OutputFormat& f : registry.output_formats) {
    if (f.name != output) continue;
    f.sections.emplace_back(key, std::move(section));
    return;
  }
  throw std::logic_error("no output " + output + " for the section " + key);
}

void registerSchemaCommand(Registry& registry) {
  struct Opts {
    std::string name;
    bool keys = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "schema", "Print an input file's or a JSON output's JSON Schema (or its keys), "
                "generated from its description; without NAME, the names");
  cmd->add_option("NAME", o->name, "The input format (scenario, planner, ...) or output (plan, ...)");
  cmd->add_flag("--keys", o->keys, "Print its table of keys (markdown) instead");
  cmd->callback([&registry, o] {
    registry.select([&registry, o](Streams& s) {
      std::string names;
      for (const io::InputFormat& f : registry.input_formats) {
        if (o->name.empty()) s.out << f.name << "\n";
        if (f.name == o->name) {
          s.out << (o->keys ? f.keyTable() : f.schema().dump(2) + "\n");
          return kExitOk;
        }
        names += (names.empty() ? "" : ", ") + f.name;
      }
      for (const io::OutputFormat& f : registry.output_formats) {
        if (o->name.empty()) s.out << f.name << "\n";
        if (f.name == o->name) {
          s.out << (o->keys ? f.keyTable() : f.schema().dump(2) + "\n");
          return kExitOk;
        }
        names += ", " + f.name;
      }
      if (o->name.empty()) return kExitOk;
      throw ParamError("NAME", "one of " + names, "'" + o->name + "'");
    });
  });
}

}  // namespace quadtrack::cli
