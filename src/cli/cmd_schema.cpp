// `quadtrack schema NAME`: the JSON Schema of an input format, generated from
// its field descriptions (docs/schemas/NAME.schema.json is this output), or
// with --keys its table of keys (docs/formats.md shows it between markers).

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

void registerSchemaCommand(Registry& registry) {
  struct Opts {
    std::string name;
    bool keys = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = registry.app.add_subcommand(
      "schema", "Print an input file's JSON Schema (or its keys), generated from its fields; "
                "without NAME, the names");
  cmd->add_option("NAME", o->name, "The input format (scenario, planner, ...)");
  cmd->add_flag("--keys", o->keys, "Print the table of keys (markdown) instead");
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
      if (o->name.empty()) return kExitOk;
      throw ParamError("NAME", "one of " + names, "'" + o->name + "'");
    });
  });
}

}  // namespace quadtrack::cli
