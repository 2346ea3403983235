// Output descriptions (quadtrack/common/output_fields.hpp): the JSON that
// io::OutputJson writes and the schema io::OutputSchema writes come from one
// describe(), so every document written validates against the schema, and
// the schema requires exactly the keys that are always written.

#include <doctest/doctest.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "quadtrack/common/fields.hpp"
#include "quadtrack/common/output_fields.hpp"
#include "quadtrack/io/output_json.hpp"
#include "quadtrack/io/results.hpp"

using namespace quadtrack;
using Schema = nlohmann::ordered_json;

namespace {

enum class Colour { kRed, kGreen, kBlue };
inline constexpr std::array<fields::EnumName<Colour>, 3> kColourNames{
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}}};
constexpr const auto& enumNames(Colour) { return kColourNames; }

struct Item {
  int id = 0;
  double weight_kg = 0.0;
};

// Every kind of output field.
struct Report {
  bool ok = false;
  int count = 0;
  std::size_t size = 0;
  double length_m = 0.0;
  double clearance_m = std::numeric_limits<double>::infinity();  // null when infinite
  Colour colour = Colour::kRed;
  std::string frame = "floor";
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Matrix2d M = Eigen::Matrix2d::Identity();
  std::array<int, 2> size_px{640, 480};
  std::vector<double> samples;
  std::vector<std::string> names;
  std::map<std::string, double> shares;
  std::optional<double> settle_s;
  std::optional<Item> heaviest;
  std::vector<Item> items;
  fields::EnumCounts<Colour> by_colour;
  bool computed = false;  // the computed-only keys below
};

template <typename Archive>
void describe(Archive& a, const Report& r) {
  using outputs::field;
  a(field("ok", r.ok).doc("a bool"));
  a(field("count", r.count).nonNegative());
  a(field("size", r.size));
  a(field("length", r.length_m).unit("m"));
  a(field("clearance", r.clearance_m).finiteOrNull().unit("m"));
  a(field("colour", r.colour));
  a(field("frame", r.frame).choices({"floor", "image"}));
  a(field("p", r.p_W).unit("m"));
  a(field("M", r.M));
  a(field("size_px", r.size_px).in(1, 10000));
  a(field("samples", r.samples).finiteOrNull());
  a(field("names", r.names));
  a(field("shares", r.shares).in(0, 1));
  a(field("settle_time", r.settle_s).unit("s"));
  a(outputs::maybe("heaviest", r.heaviest, [](auto& o, const Item& item) {
    o(field("id", item.id));
    o(field("weight", item.weight_kg).unit("kg"));
  }));
  a(outputs::list("items", r.items, [](auto& o, const Item& item) {
    o(field("id", item.id));
    o(field("weight", item.weight_kg).unit("kg"));
  }));
  a(field("by_colour", r.by_colour));
  a(outputs::object("nested", [&](auto& n) {
    n(field("count", r.count));
    n(field("only_computed", r.count).when(r.computed));
  }));
  a(field("extra", r.length_m).when(r.computed).doc("only when computed"));
  a(field("maybe_length", r.length_m).nullUnless(r.computed));
  a(outputs::embedded("plan", "plan.schema.json", [] { return io::planJson(PlanResult{}, 0); }));
}

nlohmann::json write(const Report& r) {
  return io::outputJson([&](auto& a) { describe(a, r); });
}

Schema schema() {
  const Report defaults;
  return io::OutputSchema::of([&](io::OutputSchema& a) { describe(a, defaults); });
}

// A validator for the keywords OutputSchema writes; a $ref is another
// document's and is accepted unchecked. Returns the first problem, or "".
std::string problem(const Schema& s, const nlohmann::json& v, const std::string& at) {
  if (s.contains("$ref")) return "";
  if (s.contains("anyOf")) {
    for (const Schema& option : s["anyOf"])
      if (problem(option, v, at).empty()) return "";
    return at + ": none of anyOf";
  }
  if (s.contains("type")) {
    std::vector<std::string> types;
    if (s["type"].is_string()) types.push_back(s["type"]);
    else for (const auto& t : s["type"]) types.push_back(t);
    const auto is = [&v](const std::string& t) {
      if (t == "null") return v.is_null();
      if (t == "boolean") return v.is_boolean();
      if (t == "integer") return v.is_number_integer();
      if (t == "number") return v.is_number();
      if (t == "string") return v.is_string();
      if (t == "array") return v.is_array();
      if (t == "object") return v.is_object();
      return false;
    };
    bool any = false;
    for (const std::string& t : types) any = any || is(t);
    if (!any) return at + ": " + v.dump() + " is not of type " + s["type"].dump();
  }
  if (s.contains("enum")) {
    bool found = false;
    for (const auto& e : s["enum"]) found = found || nlohmann::json(e) == v;
    if (!found) return at + ": " + v.dump() + " not in the enum";
  }
  if (s.contains("const") && nlohmann::json(s["const"]) != v) return at + ": " + v.dump() + " is not the const";
  if (v.is_number()) {
    const double x = v.get<double>();
    if (s.contains("minimum") && x < s["minimum"].get<double>()) return at + ": below minimum";
    if (s.contains("maximum") && x > s["maximum"].get<double>()) return at + ": above maximum";
    if (s.contains("exclusiveMinimum") && x <= s["exclusiveMinimum"].get<double>()) return at + ": not above exclusiveMinimum";
    if (s.contains("exclusiveMaximum") && x >= s["exclusiveMaximum"].get<double>()) return at + ": not below exclusiveMaximum";
  }
  if (v.is_array()) {
    if (s.contains("minItems") && v.size() < s["minItems"].get<std::size_t>()) return at + ": too few items";
    if (s.contains("maxItems") && v.size() > s["maxItems"].get<std::size_t>()) return at + ": too many items";
    if (s.contains("items"))
      for (std::size_t i = 0; i < v.size(); ++i)
        if (auto p = problem(s["items"], v[i], at + "[" + std::to_string(i) + "]"); !p.empty()) return p;
  }
  if (v.is_object()) {
    if (s.contains("required"))
      for (const auto& key : s["required"])
        if (!v.contains(key.get<std::string>())) return at + ": misses required " + key.get<std::string>();
    for (const auto& [key, item] : v.items()) {
      if (s.contains("properties") && s["properties"].contains(key)) {
        if (auto p = problem(s["properties"][key], item, at + "." + key); !p.empty()) return p;
      } else if (s.contains("additionalProperties")) {
        const Schema& extra = s["additionalProperties"];
        if (extra.is_boolean() && !extra.get<bool>()) return at + ": unknown key " + key;
        if (extra.is_object())
          if (auto p = problem(extra, item, at + "." + key); !p.empty()) return p;
      }
    }
  }
  return "";
}

// Bounds and item counts: what a value of each must be.
struct Hip {
  std::string name;
};
struct Limited {
  double dt_s = 0.01;
  double duty_factor = 0.8;
  double margin = 0.0;
  double share = 0.5;
  int leaves = 1;
  std::vector<std::string> order{"lf", "rf", "lh", "rh"};
  std::vector<std::string> stages{"GN_DIRECT: MAXEVAL_REACHED"};
  std::optional<std::vector<double>> samples;
  std::vector<std::vector<int>> rows;
  std::vector<Hip> hips{{"lf"}, {"rf"}, {"lh"}, {"rh"}};  // a list of objects
  Eigen::Vector3d max_speed_rad_s = Eigen::Vector3d::Ones();
  bool valid = true;
  bool symmetric = false;
};

template <typename Archive>
void describe(Archive& a, const Limited& r) {
  using outputs::field;
  a(field("dt", r.dt_s).positive().unit("s"));
  a(field("duty_factor", r.duty_factor).above(0.75).below(1));
  a(field("margin", r.margin).nonNegative().below(1));
  a(field("share", r.share).positive().atMost(1).atLeast(0));  // the last bound of a side holds
  a(field("leaves", r.leaves).atLeast(1));
  a(field("order", r.order).items(4));
  a(field("stages", r.stages).items(1, 2));
  a(field("samples", r.samples).items(1, 3).positive());
  a(field("rows", r.rows).items(0, 2));
  a(outputs::list("hips", r.hips, [](auto& h, const Hip& hip) { h(field("name", hip.name)); }).items(2, 4));
  a(field("max_speed", r.max_speed_rad_s).positive().unit("rad/s"));
  a(field("valid", r.valid).only(true));
  a(field("symmetric", r.symmetric).when(r.symmetric).only(true));
  a(field("maybe_valid", r.valid).nullUnless(r.symmetric).only(true));
}

Schema limitedSchema() {
  const Limited defaults;
  return io::OutputSchema::of([&](io::OutputSchema& a) { describe(a, defaults); });
}

nlohmann::json write(const Limited& r) {
  return io::outputJson([&](auto& a) { describe(a, r); });
}

}  // namespace

TEST_CASE("exclusive bounds and item counts are the schema's") {
  const Schema s = limitedSchema();
  const Schema& p = s["properties"];
  CHECK(p["dt"] == Schema{{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "[s]"}});
  CHECK(p["duty_factor"]["exclusiveMinimum"] == 0.75);
  CHECK(p["duty_factor"]["exclusiveMaximum"] == 1);
  CHECK_FALSE(p["duty_factor"].contains("minimum"));
  CHECK(p["margin"]["minimum"] == 0);
  CHECK(p["margin"]["exclusiveMaximum"] == 1);
  CHECK_FALSE(p["margin"].contains("maximum"));
  CHECK(p["share"]["minimum"] == 0);
  CHECK(p["share"]["maximum"] == 1);
  CHECK_FALSE(p["share"].contains("exclusiveMinimum"));
  CHECK(p["leaves"]["minimum"] == 1);
  CHECK(p["order"]["minItems"] == 4);
  CHECK(p["order"]["maxItems"] == 4);
  CHECK(p["stages"]["minItems"] == 1);
  CHECK(p["stages"]["maxItems"] == 2);
  CHECK(p["samples"]["type"] == Schema::array({"array", "null"}));
  CHECK(p["samples"]["maxItems"] == 3);
  CHECK(p["samples"]["items"]["exclusiveMinimum"] == 0);
  // The count is the list's, not its items'.
  CHECK(p["rows"]["maxItems"] == 2);
  CHECK_FALSE(p["rows"]["items"].contains("maxItems"));
  CHECK(p["hips"]["minItems"] == 2);
  CHECK(p["hips"]["maxItems"] == 4);
  CHECK(p["hips"]["items"]["required"] == Schema::array({"name"}));
  CHECK(p["max_speed"]["items"]["exclusiveMinimum"] == 0);
  CHECK(p["max_speed"]["maxItems"] == 3);
  CHECK(p["valid"]["const"] == true);
  CHECK(p["maybe_valid"]["enum"] == Schema::array({true, nullptr}));
}

TEST_CASE("a value beyond an exclusive bound or an item count fails the schema") {
  const Schema s = limitedSchema();
  Limited edge;  // every value at the edge it may take
  edge.duty_factor = 0.750001;
  edge.margin = 0.999;
  edge.share = 0.0;
  edge.stages = {"GN_DIRECT: MAXEVAL_REACHED", "LN_SBPLX: XTOL_REACHED"};
  edge.samples = std::vector<double>{1e-9, 1.0, 2.0};
  edge.rows = {{1, 2, 3}, {}};
  edge.hips = {{"left"}, {"right"}};
  edge.symmetric = true;
  for (const Limited& r : {Limited{}, edge}) CHECK(problem(s, write(r), "$") == "");
  CHECK(write(Limited{})["samples"].is_null());

  // One value broken at a time, as its writer would write it.
  const auto fails = [&s](const Limited& r) { return problem(s, write(r), "$"); };
  Limited r;
  r.dt_s = 0.0;
  CHECK(fails(r) == "$.dt: not above exclusiveMinimum");
  r = Limited{};
  r.duty_factor = 0.75;
  CHECK(fails(r) == "$.duty_factor: not above exclusiveMinimum");
  r.duty_factor = 1.0;
  CHECK(fails(r) == "$.duty_factor: not below exclusiveMaximum");
  r = Limited{};
  r.margin = 1.0;
  CHECK(fails(r) == "$.margin: not below exclusiveMaximum");
  r.margin = -1e-9;
  CHECK(fails(r) == "$.margin: below minimum");
  r = Limited{};
  r.share = 1.5;
  CHECK(fails(r) == "$.share: above maximum");
  r = Limited{};
  r.leaves = 0;
  CHECK(fails(r) == "$.leaves: below minimum");
  r = Limited{};
  r.order.pop_back();
  CHECK(fails(r) == "$.order: too few items");
  r.order = {"lf", "rf", "lh", "rh", "lf"};
  CHECK(fails(r) == "$.order: too many items");
  r = Limited{};
  r.stages.clear();
  CHECK(fails(r) == "$.stages: too few items");
  r.stages = {"a", "b", "c"};
  CHECK(fails(r) == "$.stages: too many items");
  r = Limited{};
  r.samples = std::vector<double>{};
  CHECK(fails(r) == "$.samples: too few items");
  r.samples = std::vector<double>{1.0, 0.0};
  CHECK(fails(r) == "$.samples[1]: not above exclusiveMinimum");
  r = Limited{};
  r.rows = {{}, {}, {}};
  CHECK(fails(r) == "$.rows: too many items");
  r = Limited{};
  r.hips.resize(1);
  CHECK(fails(r) == "$.hips: too few items");
  r.hips.resize(5);
  CHECK(fails(r) == "$.hips: too many items");
  r = Limited{};
  r.max_speed_rad_s(2) = 0.0;
  CHECK(fails(r) == "$.max_speed[2]: not above exclusiveMinimum");
  r = Limited{};
  r.valid = false;
  CHECK(fails(r) == "$.valid: false is not the const");
  // A key written only when it holds, and one null unless given: only their value or null.
  nlohmann::json j = write(edge);
  j["symmetric"] = false;
  CHECK(problem(s, j, "$") == "$.symmetric: false is not the const");
  r = Limited{};
  r.valid = false;
  r.symmetric = true;
  CHECK(fails(r) == "$.maybe_valid: false not in the enum");
  j = write(Limited{});
  CHECK(j["maybe_valid"].is_null());
  j["maybe_valid"] = false;
  CHECK(problem(s, j, "$") == "$.maybe_valid: false not in the enum");
}

TEST_CASE("every kind of output field is written as its schema says") {
  const Schema s = schema();
  Report plain;
  Report full;
  full.ok = true;
  full.count = 3;
  full.size = 7;
  full.length_m = 1.5;
  full.clearance_m = 0.25;
  full.colour = Colour::kBlue;
  full.frame = "image";
  full.p_W = Eigen::Vector3d(1, 2, 3);
  full.samples = {1.0, std::nan(""), 2.0};
  full.names = {"a", "b"};
  full.shares = {{"red", 0.5}, {"unknown", 0.5}};
  full.settle_s = 0.4;
  full.heaviest = Item{2, 9.5};
  full.items = {Item{1, 1.0}, Item{2, 9.5}};
  full.by_colour[Colour::kGreen] = 4;
  full.computed = true;
  for (const Report* r : {&plain, &full}) {
    const nlohmann::json j = write(*r);
    CHECK(problem(s, j, "$") == "");
    // An unknown key fails, as check_schemas.py asks of every real output.
    nlohmann::json widened = j;
    widened["unknown_key_of_the_test"] = 0;
    CHECK(problem(s, widened, "$") == "$: unknown key unknown_key_of_the_test");
  }
  // The schema requires exactly the keys written whatever the values: all
  // but those given when().
  const nlohmann::json j_plain = write(plain), j_full = write(full);
  std::vector<std::string> always;
  for (const auto& [key, value] : j_plain.items())
    if (j_full.contains(key)) always.push_back(key);
  std::vector<std::string> required;
  for (const auto& key : s["required"]) required.push_back(key);
  std::sort(required.begin(), required.end());
  CHECK(required == always);
  CHECK(j_full.contains("extra"));
  CHECK_FALSE(s["properties"].contains("unknown"));
  CHECK(s["properties"].size() == j_full.size());
}

TEST_CASE("the writer turns each kind of value into its JSON and the schema says so") {
  const Schema s = schema();
  const Schema& p = s["properties"];
  Report r;
  r.clearance_m = std::numeric_limits<double>::infinity();
  r.samples = {std::nan("")};
  r.by_colour[Colour::kBlue] = 2;
  const nlohmann::json j = write(r);
  CHECK(j["clearance"].is_null());
  CHECK(p["clearance"]["type"] == Schema::array({"number", "null"}));
  CHECK(p["clearance"]["description"] == "[m]");
  CHECK(j["colour"] == "red");
  CHECK(p["colour"]["enum"] == Schema::array({"red", "green", "blue"}));
  CHECK(p["frame"]["enum"] == Schema::array({"floor", "image"}));
  CHECK(j["p"] == nlohmann::json::array({0.0, 0.0, 0.0}));
  CHECK(p["p"]["minItems"] == 3);
  CHECK(p["p"]["maxItems"] == 3);
  CHECK(j["M"] == nlohmann::json::array({{1.0, 0.0}, {0.0, 1.0}}));
  CHECK(p["M"]["items"]["maxItems"] == 2);
  CHECK(j["size_px"] == nlohmann::json::array({640, 480}));
  CHECK(p["size_px"]["items"]["type"] == "integer");
  CHECK(p["size_px"]["items"]["maximum"] == 10000);
  CHECK(j["samples"][0].is_null());
  CHECK(p["size"]["minimum"] == 0);
  CHECK(j["settle_time"].is_null());
  CHECK(p["settle_time"]["type"] == Schema::array({"number", "null"}));
  CHECK(j["heaviest"].is_null());
  CHECK(p["heaviest"]["type"] == Schema::array({"object", "null"}));
  CHECK(p["items"]["items"]["required"] == Schema::array({"id", "weight"}));
  CHECK(j["by_colour"] == nlohmann::json{{"red", 0}, {"green", 0}, {"blue", 2}});
  CHECK(p["by_colour"]["required"] == Schema::array({"red", "green", "blue"}));
  CHECK(p["shares"]["additionalProperties"]["maximum"] == 1);
  CHECK_FALSE(j.contains("extra"));
  CHECK_FALSE(j["nested"].contains("only_computed"));
  CHECK(j["maybe_length"].is_null());
  CHECK(p["maybe_length"]["type"] == Schema::array({"number", "null"}));
  CHECK(j["plan"]["status"] == "max_iterations");
  CHECK(p["plan"] == Schema{{"$ref", "plan.schema.json"}});
}

TEST_CASE("the plan's JSON and schema come from one description") {
  io::OutputFormat plan;
  for (const io::OutputFormat& f : io::outputFormats())
    if (f.name == "plan") plan = f;
  REQUIRE(plan.name == "plan");
  const Schema s = plan.schema();
  CHECK(s["title"] == "quadtrack plan --json");
  PlanResult r;
  r.status = PlanStatus::kSaddle;
  r.method = PlannerMethod::kNavigation;
  r.potential = NavigationPotential::kSphereWorld;
  r.kappa = 3.0;
  r.collided_obstacle = 1;
  r.critical_eigenvalues = Eigen::Vector2d(-1, 2);
  for (const PlanResult& p : {PlanResult{}, r}) CHECK(problem(s, io::planJson(p, 3), "$") == "");
  const nlohmann::json j = io::planJson(r, 3);
  CHECK(j["collided_obstacle"] == 1);
  CHECK(j["navigation"]["kappa"] == 3.0);
  CHECK(j["navigation"]["grid_cell"].is_null());
  CHECK(io::planJson(PlanResult{}, 3)["collided_obstacle"].is_null());
  CHECK(io::planJson(PlanResult{}, 3)["critical_eigenvalues"].is_null());
  CHECK_FALSE(io::planJson(PlanResult{}, 3).contains("navigation"));
}

namespace {
// The rows of a key table, by key: "| `key` | type | ... |" under "`key`".
std::map<std::string, std::string> rowsByKey(const std::string& table) {
  std::map<std::string, std::string> rows;
  std::size_t at = 0;
  while (at < table.size()) {
    const std::size_t end = table.find('\n', at);
    const std::string line = table.substr(at, end - at);
    const std::size_t open = line.find('`'), close = line.find('`', open + 1);
    if (open != std::string::npos && close != std::string::npos)
      rows[line.substr(open + 1, close - open - 1)] = line;
    at = end == std::string::npos ? table.size() : end + 1;
  }
  return rows;
}

// Every property of an object schema and of the objects nested in it, as the
// key table's paths name them (`nested.count`, `items[i].id`).
void schemaPaths(const Schema& s, const std::string& prefix, std::vector<std::string>* out) {
  if (!s.contains("properties")) return;
  for (const auto& [key, value] : s["properties"].items()) {
    const std::string path = prefix + key;
    out->push_back(path);
    if (value.contains("$ref") || !value.contains("type")) continue;
    const bool list = value["type"] == "array" || (value["type"].is_array() && value["type"][0] == "array");
    if (list && value["items"].contains("properties")) schemaPaths(value["items"], path + "[i].", out);
    const bool object = value["type"] == "object" || (value["type"].is_array() && value["type"][0] == "object");
    // A count per name (by_colour) is one row: its keys are the enum's names.
    if (object && key != "by_colour") schemaPaths(value, path + ".", out);
  }
}
}  // namespace

TEST_CASE("an output's key table has a row for every key of its schema with type unit bounds and presence") {
  const std::string table =
      io::keyTable(io::OutputSchema::described([](io::OutputSchema& a) { describe(a, Report{}); }).keys());
  const std::map<std::string, std::string> rows = rowsByKey(table);
  std::vector<std::string> paths;
  schemaPaths(schema(), "", &paths);
  for (const std::string& path : paths) CHECK_MESSAGE(rows.count(path) == 1, path);
  CHECK(rows.size() == paths.size());  // no other row
  CHECK(table.rfind("| key | type | unit | allowed | present | description |\n|---|---|---|---|---|---|\n", 0) == 0);
  CHECK(rows.at("ok") == "| `ok` | bool |  |  | always | a bool |");
  CHECK(rows.at("count") == "| `count` | integer |  | >= 0 | always |  |");
  CHECK(rows.at("clearance") == "| `clearance` | number or null | m |  | always |  |");
  CHECK(rows.at("colour") == "| `colour` | name |  | red, green, blue | always |  |");
  CHECK(rows.at("frame") == "| `frame` | name |  | floor, image | always |  |");
  CHECK(rows.at("p") == "| `p` | 3 numbers | m |  | always |  |");
  CHECK(rows.at("M") == "| `M` | 2x2 matrix |  |  | always |  |");
  CHECK(rows.at("size_px") == "| `size_px` | 2 integers |  | each in [1, 10000] | always |  |");
  CHECK(rows.at("samples") == "| `samples` | list of numbers (each may be null) |  |  | always |  |");
  CHECK(rows.at("shares") == "| `shares` | map of numbers |  | each in [0, 1] | always |  |");
  CHECK(rows.at("heaviest") == "| `heaviest` | object or null |  |  | always |  |");
  CHECK(rows.at("heaviest.weight") == "| `heaviest.weight` | number | kg |  | always |  |");
  CHECK(rows.at("items") == "| `items` | list of objects |  |  | always |  |");
  CHECK(rows.at("items[i].id") == "| `items[i].id` | integer |  |  | always |  |");
  CHECK(rows.at("by_colour") == "| `by_colour` | object |  | keys red, green, blue | always |  |");
  CHECK(rows.at("nested.only_computed") == "| `nested.only_computed` | integer |  |  | not always |  |");
  CHECK(rows.at("extra") == "| `extra` | number |  |  | not always | only when computed |");
  CHECK(rows.at("plan") == "| `plan` | object (plan.schema.json) |  |  | always |  |");

  const std::map<std::string, std::string> limited = rowsByKey(
      io::keyTable(io::OutputSchema::described([](io::OutputSchema& a) { describe(a, Limited{}); }).keys()));
  CHECK(limited.at("dt") == "| `dt` | number | s | > 0 | always |  |");
  CHECK(limited.at("duty_factor") == "| `duty_factor` | number |  | in (0.75, 1) | always |  |");
  CHECK(limited.at("margin") == "| `margin` | number |  | in [0, 1) | always |  |");
  CHECK(limited.at("order") == "| `order` | 4 strings |  |  | always |  |");
  CHECK(limited.at("stages") == "| `stages` | list of strings |  | 1 to 2 items | always |  |");
  CHECK(limited.at("hips") == "| `hips` | list of objects |  | 2 to 4 items | always |  |");
  CHECK(limited.at("valid") == "| `valid` | bool |  | always true | always |  |");
  CHECK(limited.at("symmetric") == "| `symmetric` | bool |  | always true | not always |  |");
  CHECK(limited.at("maybe_valid") == "| `maybe_valid` | bool or null |  | true | always |  |");
}

TEST_CASE("schema NAME --keys of an output lists its sections' keys after its own") {
  io::OutputFormat f{"demo", "a demo", "for the test",
                     [] { return io::OutputSchema::described([](io::OutputSchema& a) { describe(a, Limited{}); }); }};
  f.sections.emplace_back("extra_section", [] {
    return io::outputSection("a section", [](io::OutputSchema& a) { describe(a, Report{}); });
  });
  const std::map<std::string, std::string> rows = rowsByKey(f.keyTable());
  CHECK(rows.at("extra_section") == "| `extra_section` | object |  |  | not always | a section |");
  CHECK(rows.at("extra_section.items[i].weight") == "| `extra_section.items[i].weight` | number | kg |  | always |  |");
  CHECK(rows.count("dt") == 1);
  // The schema's section: its doc first, then its object schema (as before the tables).
  const Schema s = f.schema();
  CHECK(s["properties"]["extra_section"].begin().key() == "description");
  CHECK(s["properties"]["extra_section"]["description"] == "a section");
}
