#include "config/yaml_reader.hpp"

#include <limits>

namespace uampc::config {

std::optional<bool> parse_bool(std::string_view s) {
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  return std::nullopt;
}

// The value as the user wrote it, for messages: scalars verbatim, lists and maps in flow style.
std::string value_text(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  if (node.IsNull()) return "null";
  if (node.IsScalar()) return node.Tag() == "!" ? fmt::format("'{}'", node.Scalar()) : node.Scalar();
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  out << node;
  return out.c_str();
}

// A string as a YAML scalar, quoted only when it must be.
std::string yaml_string(const std::string& s) {
  YAML::Emitter out;
  out << s;
  return out.c_str();
}

std::string real_text(double v) { return fmt::format("{}", v); }

std::string mark_text(const std::string& file, const YAML::Mark& m) {
  return fmt::format("{}:{}:{}", file, m.line + 1, m.column + 1);
}

bool is_under(std::string_view path, std::string_view prefix) {
  return path.size() > prefix.size() && path.substr(0, prefix.size()) == prefix &&
         path[prefix.size()] == '.';
}

// Read-only lookup that never inserts into the tree.
YAML::Node lookup(const YAML::Node& root, std::string_view path) {
  YAML::Node cur = root;
  for (const auto& part : config::split_path(path)) {
    if (!cur.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& c = cur;
    YAML::Node next = c[part];
    if (!next.IsDefined()) return next;
    cur.reset(next);
  }
  return cur;
}

}  // namespace uampc::config
