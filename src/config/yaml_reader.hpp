// The located YAML reader: the parsed tree of an experiment, where each part of it was
// written (file:line:col, a --set argument, or a built-in default), and typed accessors
// whose failures name that place, the key and what is accepted.
#pragma once

#include <algorithm>
#include <cmath>
#include <charconv>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <Eigen/Core>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "config/config_schema.hpp"
#include "error.hpp"
#include "numbers.hpp"
#include "suggest.hpp"

namespace uampc::config {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------
// Scalars: YAML 1.2 core-schema numbers and booleans, parsed strictly.

// Numbers: the project's one strict parser (numbers.hpp).
using uampc::parse_integer;
using uampc::parse_real;
using uampc::kRealMagnitudes;
using uampc::underflows;

std::optional<bool> parse_bool(std::string_view s);

// The value as the user wrote it, for messages: scalars verbatim, lists and maps in flow style.
// Invisible characters (a byte-order mark, a zero-width or no-break space, a control
// character) are spelt out as <U+FEFF>, bytes that are not UTF-8 as <byte 0xNN>.
std::string value_text(const YAML::Node& node);
std::string visible_text(std::string_view s);
// `s` without its invisible characters; and their names ("U+FEFF, U+200B"), "" for none.
std::string without_invisible(std::string_view s);
std::string invisible_names(std::string_view s);

// " (a quoted string; write <what> without quotes)" for a quoted scalar, else "".
std::string quoted_note(const YAML::Node& node, std::string_view what);

// The first node in `node` (at `path`) with an explicit tag (!foo, !!str): no key takes one.
struct BadTag {
  std::string path;
  YAML::Node node;
  std::string tag;  // as written, !!str for the core schema's
};
std::optional<BadTag> find_tag(const YAML::Node& node, const std::string& path);

// A string as a YAML scalar, quoted only when it must be.
std::string yaml_string(const std::string& s);

std::string real_text(double v);

template <typename Vec>
std::string list_text(const Vec& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + real_text(v(i));
  return s + "]";
}

// Q, R and Sigma: a scalar when a multiple of the identity, a list when diagonal.
template <typename Mat>
std::string matrix_text(const Mat& m, bool compact) {
  const bool diagonal = (m - Mat(m.diagonal().asDiagonal())).cwiseAbs().maxCoeff() == 0.0;
  const bool scalar = diagonal && (m.diagonal().array() == m(0, 0)).all();
  if (compact && scalar) return real_text(m(0, 0));
  if (compact && diagonal) return list_text(m.diagonal());
  std::string s = "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) s += (i ? ", " : "") + list_text(m.row(i));
  return s + "]";
}

std::string mark_text(const std::string& file, const YAML::Mark& m);

// ---------------------------------------------------------------------------------------
// Trees: the parsed file with the command line applied, and where each part came from.

struct Tree {
  YAML::Node root;
  // Path -> where its value was written, for values that did not come from the file
  // ("--set k=v"); "" means "the node's own mark is right" (sweep values).
  std::map<std::string, std::string> origin;
  // Maps copied (sharing their entries) to set a value at one grid point without touching
  // the base tree, with the mark of the map they copy: yaml-cpp gives a new node no mark.
  std::vector<std::pair<YAML::Node, YAML::Mark>> copies;

  YAML::Mark mark_of(const YAML::Node& n) const {
    for (const auto& [copy, mark] : copies) {
      if (copy.is(n)) return mark;
    }
    return n.Mark();
  }
};

// The origin of a part of the tree that nobody wrote: a built-in default inserted so that
// the command line can modify it (the default controllers). Not "given" for the dump.
inline const std::string kDefaultOrigin = "# default";

// Is `path` strictly below `prefix` ("a.b.c" below "a.b")?
bool is_under(std::string_view path, std::string_view prefix);

// Read-only lookup that never inserts into the tree.
YAML::Node lookup(const YAML::Node& root, std::string_view path);

// ---------------------------------------------------------------------------------------
// Reader: typed access to one tree, each failure located.

// One value of one sweep axis at a grid point: the tree of grid point 0 holds another
// value at `key`; a Reader over that tree with overlays reads this one instead.
struct Overlay {
  std::string_view key;  // an axis key (outlives the Reader: the Expansion holds it)
  YAML::Node value;
};

class Reader {
 public:
  Reader(std::string file, fs::path dir, Tree tree)
      : shared_(std::make_shared<const Shared>(Shared{std::move(file), std::move(dir), std::move(tree)})) {}
  // The tree of `shape` (shared, not copied) with the value of each overlay at its key.
  // Every grid point has the shape of grid point 0 (the same maps, keys and origins; only
  // the values at the axis keys differ), so a point is read over point 0's tree.
  Reader(const Reader& shape, std::vector<Overlay> overlays) : shared_(shape.shared_), overlays_(std::move(overlays)) {}

  const YAML::Node& root() const { return tree().root; }
  const std::string& file() const { return shared_->file; }
  YAML::Node get(std::string_view path) const {
    for (const auto& o : overlays_) {
      if (path == o.key) return o.value;
      if (is_under(path, o.key)) return lookup(o.value, path.substr(o.key.size() + 1));
    }
    return lookup(tree().root, path);
  }
  // The node at `path` that a caller found as `stored` by walking the maps above it: the
  // overlay's value when `path` is an overlay key, else `stored` itself.
  YAML::Node child(std::string_view path, const YAML::Node& stored) const {
    for (const auto& o : overlays_) {
      if (path == o.key) return o.value;
    }
    return stored;
  }
  bool has_overlays() const { return !overlays_.empty(); }
  // Written in the file or on the command line (not a built-in default).
  bool given(std::string_view path) const {
    const auto n = get(path);
    return n.IsDefined() && !n.IsNull() && origin_of(path) != kDefaultOrigin;
  }

  // The recorded origin of `path` or of the nearest map above it that has one ("" when
  // the node's own mark is right).
  std::string origin_of(std::string_view path) const {
    for (std::string p(path);; p = std::string(config::parent_of(p))) {
      if (auto it = tree().origin.find(p); it != tree().origin.end()) return it->second;
      if (p.empty()) return {};
    }
  }

  // The --set argument that wrote `path` (or a map above it), if any.
  std::optional<std::string> command_line_origin(std::string_view path) const {
    for (std::string p(path);; p = std::string(config::parent_of(p))) {
      if (auto it = tree().origin.find(p); it != tree().origin.end()) {
        if (it->second.empty()) return std::nullopt;
        if (it->second.substr(0, 6) == "--set ") return it->second;
        return std::nullopt;
      }
      if (p.empty()) return std::nullopt;
    }
  }

  std::string where(std::string_view path, const YAML::Node& node) const {
    for (std::string p(path);; p = std::string(config::parent_of(p))) {
      if (auto it = tree().origin.find(p); it != tree().origin.end()) {
        if (it->second == kDefaultOrigin) return file();
        if (!it->second.empty()) return it->second;
        break;
      }
      if (p.empty()) break;
    }
    // A node made in code (by a command's options) has no place in the file: never "0:0".
    if (node.IsDefined() && !tree().mark_of(node).is_null()) return mark_text(file(), tree().mark_of(node));
    // A default: point at the nearest section the user did write.
    for (std::string p(config::parent_of(path)); !p.empty(); p = std::string(config::parent_of(p))) {
      if (const auto n = get(p); n.IsDefined() && !tree().mark_of(n).is_null()) return where(p, n);
    }
    return file();
  }
  std::string where(std::string_view path) const { return where(path, get(path)); }

  template <typename... A>
  [[noreturn]] void fail(std::string_view path, const YAML::Node& node, fmt::format_string<A...> f,
                         A&&... a) const {
    throw usage_error("{}: {}", where(path, node), fmt::format(f, std::forward<A>(a)...));
  }

  // --- scalars ------------------------------------------------------------------------
  double real(std::string_view path, const YAML::Node& n, const std::string& shown,
              std::string_view accepted) const {
    if (!n.IsScalar()) fail(path, n, "{} must be {}, got {}", shown, accepted, value_text(n));
    const auto v = n.Tag() != "!" ? parse_real(n.Scalar()) : std::nullopt;
    if (!v) fail(path, n, "{} must be {}, got {}{}", shown, accepted, value_text(n), quoted_note(n, "the number"));
    if (!std::isfinite(*v))
      fail(path, n, "{} must be {}, got {} (NaN and infinity are not accepted)", shown, accepted,
           value_text(n));
    if (underflows(n.Scalar(), *v))
      fail(path, n, "{} must be {}, got {}: {} (it would be read as {})", shown, accepted, value_text(n),
           kRealMagnitudes, *v);
    return *v;
  }

  // A number at `path`, or `fallback`; `ok` is the accepted range, described by `accepted`.
  template <typename Ok>
  double real_at(std::string_view path, double fallback, std::string_view accepted, Ok ok) const {
    const auto n = get(path);
    if (!n.IsDefined()) return fallback;
    const double v = real(path, n, std::string(path), accepted);
    if (!ok(v)) fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    return v;
  }

  long long integer_at(std::string_view path, long long fallback, long long lo, long long hi,
                       std::string_view accepted) const {
    const auto n = get(path);
    if (!n.IsDefined()) return fallback;
    std::optional<long long> v;
    if (n.IsScalar() && n.Tag() != "!") v = parse_integer<long long>(n.Scalar());
    if (!v || *v < lo || *v > hi)
      fail(path, n, "{} must be {}, got {}{}", path, accepted, value_text(n), quoted_note(n, "the number"));
    return *v;
  }

  bool boolean_at(std::string_view path, bool fallback) const {
    const auto n = get(path);
    if (!n.IsDefined()) return fallback;
    std::optional<bool> v;
    if (n.IsScalar() && n.Tag() != "!") v = parse_bool(n.Scalar());
    if (!v) fail(path, n, "{} must be true or false, got {}{}", path, value_text(n), quoted_note(n, "true or false"));
    return *v;
  }

  std::string text(std::string_view path, const YAML::Node& n, const std::string& shown) const {
    if (!n.IsScalar() || n.Scalar().empty())
      fail(path, n, "{} must be a non-empty name, got {}", shown, value_text(n));
    return n.Scalar();
  }
  std::string text_at(std::string_view path, const std::string& fallback) const {
    const auto n = get(path);
    return n.IsDefined() ? text(path, n, std::string(path)) : fallback;
  }

  std::string choice_at(std::string_view path, const std::string& fallback,
                        const std::vector<std::string>& choices) const {
    const auto n = get(path);
    if (!n.IsDefined()) return fallback;
    return choice(path, n, choices);
  }
  std::string choice(std::string_view path, const YAML::Node& n, const std::vector<std::string>& choices) const {
    const auto v = text(path, n, std::string(path));
    if (std::find(choices.begin(), choices.end(), v) != choices.end()) return v;
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : " | ") + c;
    const auto near = nearest(v, choices);
    fail(path, n, "{} must be one of {}, got {}{}", path, list, value_text(n),
         near ? fmt::format("; did you mean '{}'?", *near) : "");
  }

  // A path: relative to the config file's directory, or to the current directory when
  // given on the command line. Null means "none".
  std::optional<fs::path> path_at(std::string_view key) const {
    const auto n = get(key);
    if (!n.IsDefined() || n.IsNull()) return std::nullopt;
    return resolve(key, n, std::string(key));
  }
  fs::path resolve(std::string_view key, const YAML::Node& n, const std::string& shown) const {
    if (!n.IsScalar() || n.Scalar().empty())
      fail(key, n, "{} must be a file path, got {}", shown, value_text(n));
    const fs::path p = n.Scalar();
    if (p.is_absolute()) return p.lexically_normal();
    const fs::path base = command_line_origin(key) ? fs::current_path() : shared_->dir;
    return (base / p).lexically_normal();
  }
  void require_file(std::string_view key, const YAML::Node& n, const std::string& shown,
                    const fs::path& p) const {
    std::error_code ec;
    const auto st = fs::status(p, ec);
    if (fs::is_directory(st)) fail(key, n, "{}: {} is a directory, not a file", shown, p.string());
    if (fs::exists(st) && !fs::is_regular_file(st))
      fail(key, n, "{}: {} is not a regular file (a file is expected)", shown, p.string());
    if (!fs::is_regular_file(st))
      fail(key, n, "{}: file not found: {}{}", shown, p.string(),
           command_line_origin(key) ? " (relative to the current directory)"
                                    : " (relative paths are relative to the config file)");
  }

  // --- lists and matrices --------------------------------------------------------------
  template <int N>
  Eigen::Matrix<double, N, 1> vector_at(std::string_view path, const Eigen::Matrix<double, N, 1>& fallback,
                                        std::string_view unit, bool nonnegative = false) const {
    const auto n = get(path);
    if (!n.IsDefined()) return fallback;
    const std::string accepted =
        fmt::format("a list of {} {}numbers ({})", N, nonnegative ? "non-negative " : "", unit);
    if (!n.IsSequence() || n.size() != N)
      fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      const auto shown = fmt::format("{}[{}]", path, i);
      v(i) = real(path, n[i], shown, nonnegative ? "a number >= 0" : "a number");
      if (nonnegative && v(i) < 0) fail(path, n[i], "{} must be a number >= 0, got {}", shown, value_text(n[i]));
    }
    return v;
  }

  // Q and R: a scalar times the identity, a diagonal, or a full N x N list of lists.
  template <int N>
  Eigen::Matrix<double, N, N> weight_at(std::string_view path, bool allow_short_forms) const {
    return weight_at<Eigen::Matrix<double, N, N>>(path, allow_short_forms, N);
  }
  // The same for a size known at run time (R: m x m, the robot's input count).
  template <typename Mat>
  Mat weight_at(std::string_view path, bool allow_short_forms, int N) const {
    const auto n = get(path);
    if (!n.IsDefined()) return Mat::Identity(N, N);
    const std::string accepted =
        allow_short_forms
            ? fmt::format("a number (times the {0}x{0} identity), a list of {0} numbers (the "
                          "diagonal) or a {0}x{0} list of lists",
                          N)
            : fmt::format("a {0}x{0} list of lists", N);
    if (allow_short_forms && n.IsScalar())
      return real(path, n, std::string(path), accepted) * Mat::Identity(N, N);
    if (!n.IsSequence() || n.size() != static_cast<std::size_t>(N)) fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    const bool rows = n[0].IsSequence();
    if (!rows && !allow_short_forms) fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    Mat m = Mat::Zero(N, N);
    for (int i = 0; i < N; ++i) {
      const YAML::Node row = n[i];
      if (!rows) {
        m(i, i) = real(path, row, fmt::format("{}[{}]", path, i), "a number");
        continue;
      }
      if (!row.IsSequence() || row.size() != static_cast<std::size_t>(N))
        fail(path, row, "{}[{}] must be a row of {} numbers, got {}", path, i, N, value_text(row));
      for (int j = 0; j < N; ++j) m(i, j) = real(path, row[j], fmt::format("{}[{}][{}]", path, i, j), "a number");
    }
    return m;
  }

  // Entries of a map whose keys are names: (name, key node, value node), in file order.
  struct Entry {
    std::string name;
    YAML::Node key, value;
  };
  std::vector<Entry> entries_at(std::string_view path, std::string_view what) const {
    std::vector<Entry> out;
    const auto n = get(path);
    if (!n.IsDefined() || n.IsNull()) return out;
    if (!n.IsMap()) fail(path, n, "{} must be a map of {}, got {}", path, what, value_text(n));
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string name = text(path, it->first, fmt::format("a key of {}", path));
      for (const auto& e : out) {
        if (e.name == name)
          fail(path, it->first, "duplicate key '{}' in {} (first given at line {})", name, path,
               e.key.Mark().line + 1);
      }
      out.push_back({name, it->first, has_overlays() ? child(fmt::format("{}.{}", path, name), it->second) : it->second});
    }
    return out;
  }

 private:
  struct Shared {
    std::string file;
    fs::path dir;
    Tree tree;
  };
  const Tree& tree() const { return shared_->tree; }

  std::shared_ptr<const Shared> shared_;
  std::vector<Overlay> overlays_;
};

}  // namespace uampc::config
