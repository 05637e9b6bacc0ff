#include "config/yaml_reader.hpp"

#include <cstdint>
#include <limits>

namespace uampc::config {

std::optional<bool> parse_bool(std::string_view s) {
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  return std::nullopt;
}

namespace {

// The code point of the UTF-8 sequence at s[i], and its length; nullopt for a byte that
// does not begin a valid sequence.
std::optional<std::pair<char32_t, std::size_t>> decode(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  if (b < 0x80) return std::pair<char32_t, std::size_t>{b, 1};
  std::size_t n = b >= 0xF0 && b < 0xF5 ? 4 : b >= 0xE0 ? 3 : b >= 0xC2 && b < 0xE0 ? 2 : 0;
  if (b >= 0xF5) n = 0;
  if (n == 0 || i + n > s.size()) return std::nullopt;
  char32_t c = b & (0xFF >> (n + 1));
  for (std::size_t k = 1; k < n; ++k) {
    const auto t = static_cast<unsigned char>(s[i + k]);
    if ((t & 0xC0) != 0x80) return std::nullopt;
    c = (c << 6) | (t & 0x3F);
  }
  const char32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
  if (c < least[n] || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return std::nullopt;
  return std::pair<char32_t, std::size_t>{c, n};
}

// Characters a terminal shows as nothing, or as a space that is not one.
bool invisible(char32_t c) {
  return c < 0x20 || c == 0x7F || (c >= 0x80 && c <= 0xA0) || c == 0xAD || c == 0x034F || c == 0x061C ||
         c == 0x115F || c == 0x1160 || c == 0x180E || (c >= 0x2000 && c <= 0x200F) ||
         (c >= 0x2028 && c <= 0x202F) || (c >= 0x205F && c <= 0x206F) || c == 0x3000 || c == 0x3164 ||
         (c >= 0xFE00 && c <= 0xFE0F) || c == 0xFEFF || c == 0xFFA0 || (c >= 0xFFF0 && c <= 0xFFFB) ||
         (c >= 0xE0000 && c <= 0xE0FFF);
}

}  // namespace

std::string visible_text(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const auto d = decode(s, i);
    if (!d) {
      out += fmt::format("<byte 0x{:02X}>", static_cast<unsigned char>(s[i]));
      ++i;
      continue;
    }
    if (invisible(d->first) && d->first != ' ') out += fmt::format("<U+{:04X}>", static_cast<std::uint32_t>(d->first));
    else out.append(s.substr(i, d->second));
    i += d->second;
  }
  return out;
}

std::string without_invisible(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const auto d = decode(s, i);
    const std::size_t n = d ? d->second : 1;
    if (d && !(invisible(d->first) && d->first != ' ')) out.append(s.substr(i, n));
    i += n;
  }
  return out;
}

std::string invisible_names(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const auto d = decode(s, i);
    std::string one;
    if (!d) one = fmt::format("the byte 0x{:02X} (not UTF-8)", static_cast<unsigned char>(s[i]));
    else if (invisible(d->first) && d->first != ' ') one = fmt::format("U+{:04X}", static_cast<std::uint32_t>(d->first));
    if (!one.empty() && out.find(one) == std::string::npos) out += (out.empty() ? "" : ", ") + one;
    i += d ? d->second : 1;
  }
  return out;
}

// The value as the user wrote it, for messages: scalars verbatim (invisible characters
// spelt out), lists and maps in flow style.
std::string value_text(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  if (node.IsNull()) return "null";
  if (node.IsScalar()) {
    const std::string v = visible_text(node.Scalar());
    return node.Tag() == "!" ? fmt::format("'{}'", v) : v;
  }
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  out << node;
  return visible_text(out.c_str());
}

std::string quoted_note(const YAML::Node& node, std::string_view what) {
  if (node.IsDefined() && node.IsScalar() && node.Tag() == "!")
    return fmt::format(" (a quoted string; write {} without quotes)", what);
  return {};
}

namespace {
std::string tag_text(const std::string& tag) {
  const std::string core = "tag:yaml.org,2002:";
  return tag.rfind(core, 0) == 0 ? "!!" + tag.substr(core.size()) : tag;
}
}  // namespace

std::optional<BadTag> find_tag(const YAML::Node& node, const std::string& path) {
  if (!node.IsDefined()) return std::nullopt;
  const std::string& tag = node.Tag();
  if (!tag.empty() && tag != "?" && tag != "!") return BadTag{path, node, tag_text(tag)};
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (auto b = find_tag(node[i], fmt::format("{}[{}]", path, i))) return b;
    }
  } else if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string name = it->first.IsScalar() ? it->first.Scalar() : value_text(it->first);
      const std::string sub = path.empty() ? name : path + "." + name;
      if (auto b = find_tag(it->first, sub)) return b;
      if (auto b = find_tag(it->second, sub)) return b;
    }
  }
  return std::nullopt;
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
