#include "quadtrack/common/fields.hpp"

#include "quadtrack/common/format.hpp"

namespace quadtrack::fields {

namespace {

std::string bound(double v, bool integer) {
  return integer ? std::to_string(static_cast<long long>(v)) : formatNumber(v);
}

std::string typeText(const FieldInfo& f) {
  using T = FieldInfo::Type;
  switch (f.type) {
    case T::kNumber: return "number";
    case T::kInteger: return "integer";
    case T::kBool: return "true or false";
    case T::kString: return "string";
    case T::kEnum: return "name";
    case T::kVector: {
      std::string count = std::to_string(f.rows);
      if (!f.sizes.empty()) {  // a std::array that may be given shorter
        count.clear();
        for (std::size_t i = 0; i < f.sizes.size(); ++i)
          count += (i == 0 ? "" : i + 1 == f.sizes.size() ? " or " : ", ") + std::to_string(f.sizes[i]);
      }
      return (f.broadcast ? "a number or " : "") + count + (f.integer_items ? " integers" : " numbers");
    }
    case T::kMatrix: return std::to_string(f.rows) + "x" + std::to_string(f.cols) + " matrix";
    case T::kObject: return "mapping";
    case T::kList: return f.empty_name.empty() ? "list" : "list or " + f.empty_name;
    case T::kLimits: return std::to_string(f.rows) + " [min, max]";
    case T::kVariant: return "name";
  }
  return "?";
}

// The rows of a key table: each leaf with its path and, for a variant's
// fields, the alternative they belong to ("type: aruco").
struct Row {
  std::string path;
  const FieldInfo* field;
  std::string when;
};

void tableRows(const std::vector<FieldInfo>& tree, const std::string& prefix, const std::string& when,
               std::vector<Row>* out) {
  for (const FieldInfo& f : tree) {
    const std::string path = join(prefix, f.key);
    if (f.type == FieldInfo::Type::kVariant) {
      out->push_back({path, &f, when});
      for (const FieldInfo& alt : f.children)
        tableRows(alt.children, prefix, f.key + ": " + alt.key, out);
    } else if (f.type == FieldInfo::Type::kObject && !(f.external && f.children.empty())) {
      tableRows(f.children, path, when, out);
    } else if (f.type == FieldInfo::Type::kList && !f.children.empty()) {
      out->push_back({path, &f, when});
      tableRows(f.children, path + "[i]", when, out);
    } else {
      out->push_back({path, &f, when});
    }
  }
}

}  // namespace

std::string expectedName(const std::vector<std::string>& names, const Domain& d) {
  if (d.text != nullptr) return d.text;
  const bool quoted = d.quoted && d.noun == nullptr;
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string name = quoted ? "'" + names[i] + "'" : names[i];
    if (i > 0) out += names.size() == 2 && quoted ? " or " : ", ";
    out += name;
  }
  if (d.noun != nullptr) return std::string("one of ") + d.noun + ": " + out;
  return names.size() == 2 && quoted ? out : "one of " + out;
}

std::string Domain::expected(bool integer, bool read, const char* unit) const {
  if (text != nullptr) return text;
  const std::string zero = or_zero ? "0 (automatic) or " : "";
  const std::string number = integer ? "an integer" : (read ? "a number" : "a finite number");
  const std::string u = unit != nullptr && *unit != '\0' && !integer ? std::string(" ") + unit : "";
  switch (kind) {
    case Kind::kAny: return zero + number;
    case Kind::kPositive: return zero + number + " > 0";
    case Kind::kNonNegative: return zero + number + " >= 0";
    case Kind::kInterval: {
      const std::string n = noun != nullptr ? noun : (integer ? "an integer" : "a value");
      if (std::isinf(hi)) return zero + n + (lo_open ? " > " : " >= ") + bound(lo, integer) + u;
      if (std::isinf(lo)) return zero + n + (hi_open ? " < " : " <= ") + bound(hi, integer) + u;
      return zero + n + " in " + (lo_open ? "(" : "[") + bound(lo, integer) + ", " +
             bound(hi, integer) + (hi_open ? ")" : "]") + u;
    }
  }
  return number;
}

void flattenPaths(const std::vector<FieldInfo>& tree, const std::string& prefix,
                  std::vector<std::pair<std::string, const FieldInfo*>>* out) {
  for (const FieldInfo& f : tree) {
    const std::string path = join(prefix, f.key);
    if (f.type == FieldInfo::Type::kObject && f.external && f.children.empty()) {
      out->emplace_back(path, &f);
    } else if (f.type == FieldInfo::Type::kVariant) {
      out->emplace_back(path, &f);  // the tag; the alternatives' fields sit beside it
      for (const FieldInfo& alt : f.children) flattenPaths(alt.children, prefix, out);
    } else if (f.type == FieldInfo::Type::kObject) {
      flattenPaths(f.children, path, out);
    } else if (f.type == FieldInfo::Type::kList && !f.children.empty()) {
      out->emplace_back(path, &f);
      flattenPaths(f.children, path + "[i]", out);
    } else {
      out->emplace_back(path, &f);
    }
  }
}

bool fillExternal(std::vector<FieldInfo>* tree, const std::string& key,
                  std::vector<FieldInfo> children) {
  for (FieldInfo& f : *tree) {
    if (f.external && f.key == key) {
      f.children = std::move(children);
      return true;
    }
  }
  return false;
}

std::optional<std::string> flagOf(const std::vector<FieldInfo>& tree, const std::string& path) {
  const std::vector<FieldInfo>* level = &tree;
  std::size_t pos = 0;
  while (pos <= path.size()) {
    std::size_t end = path.find('.', pos);
    std::string part = path.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    const std::size_t bracket = part.find('[');
    if (bracket != std::string::npos) part.resize(bracket);
    const FieldInfo* found = nullptr;
    for (const FieldInfo& f : *level)
      if (f.key == part) found = &f;
    if (found == nullptr) return std::nullopt;
    if (end == std::string::npos || found->children.empty())
      return found->flag.empty() ? std::nullopt : std::optional<std::string>(found->flag);
    level = &found->children;
    pos = end + 1;
  }
  return std::nullopt;
}

std::string keyTable(const std::vector<FieldInfo>& tree, const std::string& prefix) {
  std::vector<Row> rows;
  tableRows(tree, prefix, "", &rows);
  std::string out =
      "| key | type | unit | default | allowed | description |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& [path, f, when] : rows) {
    std::string allowed;
    if (f->type == FieldInfo::Type::kEnum || f->type == FieldInfo::Type::kVariant) {
      for (const std::string& n : f->names) allowed += (allowed.empty() ? "" : ", ") + n;
    } else if (f->type == FieldInfo::Type::kString) {
      if (f->domain.non_empty) allowed = "non-empty";
    } else if (f->type == FieldInfo::Type::kList) {
      if (f->domain.kind == Domain::Kind::kInterval) allowed = f->domain.expected(true, true, "");
    } else if (f->type == FieldInfo::Type::kNumber || f->type == FieldInfo::Type::kInteger ||
               f->type == FieldInfo::Type::kVector) {
      if (f->domain.kind != Domain::Kind::kAny || f->domain.text != nullptr)
        allowed = f->domain.expected(f->type == FieldInfo::Type::kInteger, true, f->unit.c_str());
    }
    const std::string def = f->optional ? (f->default_text.empty() ? "—" : f->default_text)
                                        : "required";
    const std::string doc = when.empty() ? f->doc : "(" + when + ") " + f->doc;
    out += "| `" + markdownCell(path) + "` | " + typeText(*f) + " | " + markdownCell(f->unit) + " | " +
           markdownCell(def) + " | " + markdownCell(allowed) + " | " + markdownCell(doc) + " |\n";
  }
  return out;
}

}  // namespace quadtrack::fields
