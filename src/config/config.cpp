// YAML experiment files -> Experiment. The pipeline of this file:
//   text --parse--> tree --overrides--> tree --sweep axes--> one tree per grid point
//        --schema check + typed read--> RunSettings per point --dump--> resolved YAML
// Each grid point is read from a fresh tree so that every error names the place in the
// file (or the --set argument) where the offending value was written.
#include "config/config.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "config/config_schema.hpp"
#include "controllers/registry.hpp"
#include "solvers/ua_dare.hpp"
#include "error.hpp"
#include "numbers.hpp"
#include "suggest.hpp"
#include "world/data_dir.hpp"
#include "world/human.hpp"
#include "world/trajectory.hpp"

namespace uampc {

namespace fs = std::filesystem;
using config::KeyKind;

namespace {

// ---------------------------------------------------------------------------------------
// Scalars: YAML 1.2 core-schema numbers and booleans, parsed strictly.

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

std::string mark_text(const std::string& file, const YAML::Mark& m) {
  return fmt::format("{}:{}:{}", file, m.line + 1, m.column + 1);
}

// ---------------------------------------------------------------------------------------
// Trees: the parsed file with the command line applied, and where each part came from.

struct Tree {
  YAML::Node root;
  // Path -> where its value was written, for values that did not come from the file
  // ("--set k=v"); "" means "the node's own mark is right" (sweep values).
  std::map<std::string, std::string> origin;
};

std::string override_text(const Override& o) { return fmt::format("--set {}={}", o.key, o.value); }

YAML::Node load_override_value(const Override& o) {
  try {
    return YAML::Load(o.value);
  } catch (const YAML::Exception& e) {
    throw usage_error("{}: the value is not valid YAML: {}", override_text(o), e.msg);
  }
}

bool is_under(std::string_view path, std::string_view prefix) {
  return path.size() > prefix.size() && path.substr(0, prefix.size()) == prefix &&
         path[prefix.size()] == '.';
}

// Sets `key` (dot-separated) to `value`, creating the maps on the way. `origin` is
// recorded for the key and `created` for the maps made here.
void set_path(Tree& t, const std::string& key, const YAML::Node& value, const std::string& origin,
              const std::string& created, const std::string& what) {
  const auto parts = config::split_path(key);
  YAML::Node cur = t.root;
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    path += (i ? "." : "") + parts[i];
    YAML::Node child = cur[parts[i]];
    if (!child.IsDefined() || child.IsNull()) {
      cur[parts[i]] = YAML::Node(YAML::NodeType::Map);
      t.origin.emplace(path, created);
    } else if (!child.IsMap()) {
      throw usage_error("{}: cannot set {}: {} is {}, not a map of keys", what, key, path,
                        value_text(child));
    }
    YAML::Node next = cur[parts[i]];
    cur.reset(next);
  }
  cur[parts.back()] = value;
  for (auto it = t.origin.begin(); it != t.origin.end();) {
    it = is_under(it->first, key) ? t.origin.erase(it) : std::next(it);
  }
  t.origin[key] = origin;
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

// ---------------------------------------------------------------------------------------
// Reader: typed access to one tree, each failure located.

class Reader {
 public:
  Reader(std::string file, fs::path dir, Tree tree)
      : file_(std::move(file)), dir_(std::move(dir)), tree_(std::move(tree)) {}

  const YAML::Node& root() const { return tree_.root; }
  YAML::Node get(std::string_view path) const { return lookup(tree_.root, path); }
  bool given(std::string_view path) const {
    const auto n = get(path);
    return n.IsDefined() && !n.IsNull();
  }

  // The --set argument that wrote `path` (or a map above it), if any.
  std::optional<std::string> command_line_origin(std::string_view path) const {
    for (std::string p(path);; p = std::string(config::parent_of(p))) {
      if (auto it = tree_.origin.find(p); it != tree_.origin.end()) {
        if (it->second.empty()) return std::nullopt;
        if (it->second.substr(0, 6) == "--set ") return it->second;
        return std::nullopt;
      }
      if (p.empty()) return std::nullopt;
    }
  }

  std::string where(std::string_view path, const YAML::Node& node) const {
    for (std::string p(path);; p = std::string(config::parent_of(p))) {
      if (auto it = tree_.origin.find(p); it != tree_.origin.end()) {
        if (!it->second.empty()) return it->second;
        break;
      }
      if (p.empty()) break;
    }
    if (node.IsDefined()) return mark_text(file_, node.Mark());
    // A default: point at the nearest section the user did write.
    for (std::string p(config::parent_of(path)); !p.empty(); p = std::string(config::parent_of(p))) {
      if (const auto n = get(p); n.IsDefined()) return where(p, n);
    }
    return file_;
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
    const auto v = parse_real(n.Scalar());
    if (!v) fail(path, n, "{} must be {}, got {}", shown, accepted, value_text(n));
    if (!std::isfinite(*v))
      fail(path, n, "{} must be {}, got {} (NaN and infinity are not accepted)", shown, accepted,
           value_text(n));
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
    if (n.IsScalar()) v = parse_integer<long long>(n.Scalar());
    if (!v || *v < lo || *v > hi) fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    return *v;
  }

  bool boolean_at(std::string_view path, bool fallback) const {
    const auto n = get(path);
    if (!n.IsDefined()) return fallback;
    std::optional<bool> v;
    if (n.IsScalar()) v = parse_bool(n.Scalar());
    if (!v) fail(path, n, "{} must be true or false, got {}", path, value_text(n));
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
    const auto v = text(path, n, std::string(path));
    if (std::find(choices.begin(), choices.end(), v) != choices.end()) return v;
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : " | ") + c;
    fail(path, n, "{} must be one of {}, got {}{}", path, list, value_text(n), did_you_mean(v, choices));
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
    const fs::path base = command_line_origin(key) ? fs::current_path() : dir_;
    return (base / p).lexically_normal();
  }
  void require_file(std::string_view key, const YAML::Node& n, const std::string& shown,
                    const fs::path& p) const {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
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
    using Mat = Eigen::Matrix<double, N, N>;
    const auto n = get(path);
    if (!n.IsDefined()) return Mat::Identity();
    const std::string accepted =
        allow_short_forms
            ? fmt::format("a number (times the {0}x{0} identity), a list of {0} numbers (the "
                          "diagonal) or a {0}x{0} list of lists",
                          N)
            : fmt::format("a {0}x{0} list of lists", N);
    if (allow_short_forms && n.IsScalar())
      return real(path, n, std::string(path), accepted) * Mat::Identity();
    if (!n.IsSequence() || n.size() != N) fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    const bool rows = n[0].IsSequence();
    if (!rows && !allow_short_forms) fail(path, n, "{} must be {}, got {}", path, accepted, value_text(n));
    Mat m = Mat::Zero();
    for (int i = 0; i < N; ++i) {
      const YAML::Node row = n[i];
      if (!rows) {
        m(i, i) = real(path, row, fmt::format("{}[{}]", path, i), "a number");
        continue;
      }
      if (!row.IsSequence() || row.size() != N)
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
      out.push_back({name, it->first, it->second});
    }
    return out;
  }

 private:
  std::string file_;
  fs::path dir_;
  Tree tree_;
};

// ---------------------------------------------------------------------------------------
// Schema: every key of the tree is known, sections are maps, no key is given twice.

void check_section(const Reader& r, const YAML::Node& node, const std::string& path) {
  if (node.IsNull()) return;
  if (!node.IsMap()) {
    if (path.empty())
      r.fail(path, node, "an experiment file must be a map of sections (robot, simulation, "
                         "controller, human, trajectories, ...), got {}",
             value_text(node));
    r.fail(path, node, "{} must be a map of keys, got {}", path, value_text(node));
  }
  std::map<std::string, int> seen;  // key -> line
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    if (!key.IsScalar())
      r.fail(path, key, "keys{} must be names, got {}", path.empty() ? "" : " of " + path, value_text(key));
    const std::string name = key.Scalar();
    const std::string full = path.empty() ? name : path + "." + name;
    if (auto [pos, fresh] = seen.emplace(name, key.Mark().line + 1); !fresh)
      r.fail(full, key, "duplicate key '{}' (first given at line {})", full, pos->second);
    if (path == "sweep") continue;  // axes are checked with the sweep
    if (config::named_entry_parent(full)) continue;
    const auto* info = config::find_key(full);
    if (!info) r.fail(full, key, "unknown key '{}'{}", full, config::unknown_key_hint(full));
    if (info->kind == KeyKind::section || info->kind == KeyKind::names) check_section(r, it->second, full);
  }
}

// ---------------------------------------------------------------------------------------
// The experiment: file, command line, sweep.

struct Axis {
  std::string key;
  std::vector<std::string> texts;  // values as written
  std::string origin;              // "--set ..." when the values came from the command line
  std::optional<Override> single;  // --set key=value replacing the axis
  std::string location;            // where the axis is declared
};

class Loader {
 public:
  Loader(const fs::path& file, const std::vector<Override>& overrides)
      : file_(file), name_(file.string()), overrides_(overrides) {
    std::error_code ec;
    const auto st = fs::status(file, ec);
    if (ec || !fs::exists(st))
      throw usage_error("{}: cannot read the experiment file: {}", name_,
                        (ec ? ec : std::make_error_code(std::errc::no_such_file_or_directory)).message());
    if (fs::is_directory(st))
      throw usage_error("{}: cannot read the experiment file: it is a directory", name_);
    std::ifstream in(file, std::ios::binary);
    if (!in) throw usage_error("{}: cannot read the experiment file: permission denied or unreadable", name_);
    std::ostringstream s;
    s << in.rdbuf();
    text_ = s.str();
    dir_ = fs::absolute(file).parent_path().lexically_normal();

    // The file alone first, so that its own mistakes are reported at their place.
    {
      const Reader r(name_, dir_, parse_file());
      check_section(r, r.root(), "");
    }
    for (const auto& o : overrides_) {
      if (!config::is_settable(o.key)) {
        const bool axis = o.key.substr(0, 6) == "sweep.";
        throw usage_error("{}: unknown key '{}'{}", override_text(o), o.key,
                          config::unknown_path_hint(axis ? o.key.substr(6) : o.key, axis));
      }
      (o.key == "sweep" || o.key.substr(0, 6) == "sweep." ? sweep_overrides_ : plain_).push_back(o);
    }
    read_axes();
  }

  Experiment load() {
    Experiment e;
    e.config_file = file_;
    std::size_t points = 1;
    for (const auto& a : axes_) {
      e.axes.push_back({a.key, a.texts});
      points *= a.texts.size();
      if (points > 10'000'000)
        throw usage_error("{}: the sweep has more than 10^7 grid points", a.location);
    }
    std::optional<Reader> first;
    for (std::size_t index = 0; index < points; ++index) {
      Tree t = with_overrides();
      GridPoint gp;
      gp.index = static_cast<int>(index);
      std::size_t rest = index;
      std::vector<std::size_t> digit(axes_.size());
      for (std::size_t k = axes_.size(); k-- > 0;) {  // last axis varies fastest
        digit[k] = rest % axes_[k].texts.size();
        rest /= axes_[k].texts.size();
      }
      for (std::size_t k = 0; k < axes_.size(); ++k) {
        const Axis& a = axes_[k];
        const YAML::Node sweep = lookup(t.root, "sweep");
        const YAML::Node v = a.single ? load_override_value(*a.single) : sweep[a.key][digit[k]];
        set_path(t, a.key, v, a.origin, a.origin.empty() ? a.location : a.origin, a.location);
        gp.coordinates.push_back({a.key, a.texts[digit[k]]});
      }
      Reader r(name_, dir_, std::move(t));
      check_section(r, r.root(), "");
      gp.settings = read_run(r);
      if (index == 0) {
        read_experiment(r, e);
        first.emplace(std::move(r));
      }
      e.grid.push_back(std::move(gp));
    }
    for (const auto& c : e.grid.front().settings.controllers) e.controller_names.push_back(c.name);
    e.baseline = 1;
    e.resolved = dump(*first, e);
    return e;
  }

 private:
  Tree parse_file() const {
    Tree t;
    try {
      t.root = YAML::Load(text_);
    } catch (const YAML::Exception& ex) {
      throw usage_error("{}: not valid YAML: {}", mark_text(name_, ex.mark), ex.msg);
    }
    if (!t.root.IsDefined() || t.root.IsNull()) t.root = YAML::Node(YAML::NodeType::Map);
    return t;
  }

  void apply(Tree& t, const Override& o) const {
    const std::string origin = override_text(o);
    if (o.key.substr(0, 6) != "sweep.") {
      set_path(t, o.key, load_override_value(o), origin, origin, origin);
      return;
    }
    // "sweep.controller.Q": the axis key itself contains dots.
    YAML::Node sweep = t.root["sweep"];
    if (!sweep.IsDefined() || sweep.IsNull()) t.root["sweep"] = YAML::Node(YAML::NodeType::Map);
    else if (!sweep.IsMap()) throw usage_error("{}: cannot set an axis: sweep is not a map", origin);
    YAML::Node s = t.root["sweep"];
    s[o.key.substr(6)] = load_override_value(o);
    axis_origin_[o.key.substr(6)] = origin;
  }

  Tree with_sweep_overrides() const {
    Tree t = parse_file();
    for (const auto& o : sweep_overrides_) apply(t, o);
    return t;
  }

  Tree with_overrides() const {
    Tree t = with_sweep_overrides();
    for (const auto& o : plain_) apply(t, o);
    return t;
  }

  void read_axes() {
    const Tree t = with_sweep_overrides();
    const Reader r(name_, dir_, t);
    const auto sweep = r.get("sweep");
    if (!sweep.IsDefined() || sweep.IsNull()) return check_plain_against_axes();
    if (!sweep.IsMap())
      r.fail("sweep", sweep, "sweep must be a map of key path -> list of values, got {}", value_text(sweep));
    for (auto it = sweep.begin(); it != sweep.end(); ++it) {
      Axis a;
      a.key = r.text("sweep", it->first, "a sweep axis");
      if (auto o = axis_origin_.find(a.key); o != axis_origin_.end()) a.origin = o->second;
      else if (auto w = r.command_line_origin("sweep")) a.origin = *w;
      a.location = a.origin.empty() ? mark_text(name_, it->first.Mark()) : a.origin;
      if (!config::is_sweepable(a.key)) {
        const auto* info = config::find_key(a.key);
        const std::string why =
            info ? fmt::format("{} is not a setting of one run and cannot be swept", a.key)
                 : fmt::format("unknown sweep axis '{}'{}", a.key, config::unknown_path_hint(a.key, true));
        throw usage_error("{}: {}", a.location, why);
      }
      for (const auto& b : axes_) {
        if (is_under(a.key, b.key) || is_under(b.key, a.key))
          throw usage_error("{}: sweep axes {} and {} overlap; sweep one of them", a.location, b.key, a.key);
      }
      const YAML::Node values = it->second;
      if (!values.IsSequence() || values.size() == 0)
        throw usage_error("{}: sweep axis {} must be a non-empty list of values, got {}",
                          a.origin.empty() ? mark_text(name_, values.Mark()) : a.origin, a.key,
                          value_text(values));
      for (std::size_t i = 0; i < values.size(); ++i) a.texts.push_back(value_text(values[i]));
      axes_.push_back(std::move(a));
    }
    check_plain_against_axes();
  }

  // `--set` on a swept key replaces the axis by that single value (the axis stays, so
  // the table keeps its columns).
  void check_plain_against_axes() {
    std::vector<Override> rest;
    for (const auto& o : plain_) {
      bool taken = false;
      for (auto& a : axes_) {
        if (o.key == a.key) {
          a.single = o;
          a.origin = override_text(o);
          a.texts = {value_text(load_override_value(o))};
          taken = true;
        } else if (is_under(o.key, a.key)) {
          throw usage_error("{}: {} lies inside the sweep axis {}; set {} instead", override_text(o),
                            o.key, a.key, a.key);
        }
      }
      if (!taken) rest.push_back(o);
    }
    plain_ = std::move(rest);
  }

  RunSettings read_run(const Reader& r) {
    RunSettings s;
    read_robot(r, s);
    s.simulation.steps = static_cast<int>(
        r.integer_at("simulation.steps", s.simulation.steps, 1, 100'000'000, "an integer >= 1 (control steps T)"));
    s.simulation.tau = r.real_at("simulation.tau", s.simulation.tau, "a number > 0 (seconds per step)",
                                 [](double v) { return v > 0; });
    s.controller.horizon = static_cast<int>(r.integer_at(
        "controller.horizon", s.controller.horizon, 1, kMaxHorizon,
        fmt::format("an integer between 1 and {} (steps of the MPC horizon H)", kMaxHorizon)));
    s.controller.weights.Q = r.weight_at<kPose>("controller.Q", true);
    s.controller.weights.R = r.weight_at<kInput>("controller.R", true);
    check_weights(r, s.controller.weights);
    read_human(r, s);
    read_trajectory(r, s);
    s.controllers = default_controllers();
    return s;
  }

  void read_robot(const Reader& r, RunSettings& s) {
    RobotSpec& spec = s.robot;
    const auto urdf = r.path_at("robot.urdf");
    spec.urdf = urdf ? *urdf : data_file("fetch.urdf");
    r.require_file("robot.urdf", r.get("robot.urdf"), "robot.urdf", spec.urdf);
    spec.root = r.text_at("robot.root", spec.root);
    spec.tip = r.text_at("robot.tip", spec.tip);
    if (r.get("robot.locked").IsDefined()) {
      spec.locked.clear();
      for (const auto& e : r.entries_at("robot.locked", "joint name -> position (m or rad)")) {
        const auto shown = "robot.locked." + e.name;
        spec.locked.push_back({e.name, r.real(shown, e.value, shown, "a joint position (m or rad)")});
      }
    }
    spec.base_model = parse_base_model(r.choice_at("robot.base_model", to_string(spec.base_model),
                                                   {"differential_drive", "unicycle", "heading_only"}));
    spec.track_width = r.real_at("robot.track_width", spec.track_width, "a number > 0 (metres between the wheels)",
                                 [](double v) { return v > 0; });

    const Robot& robot = load_robot(r, spec);
    RobotState& x = s.initial;
    x = default_initial_state();
    x.theta(0) = r.real_at("robot.initial.heading", x.theta(0), "a number (rad)", [](double) { return true; });
    x.base = r.vector_at<2>("robot.initial.base", x.base, "x_b, y_b in metres");

    const auto joints = r.get("robot.initial.joints");
    std::array<YAML::Node, kArm> written;  // per joint, where its value was given
    if (joints.IsDefined() && joints.IsMap()) {
      for (const auto& e : r.entries_at("robot.initial.joints", "joint name -> position (rad)")) {
        const auto shown = "robot.initial.joints." + e.name;
        const int j = robot.joint_index(e.name);
        if (j < 0) {
          std::vector<std::string> names;
          std::string list;
          for (const auto& info : robot.joints()) {
            names.push_back(info.name);
            list += (list.empty() ? "" : ", ") + info.name;
          }
          r.fail(shown, e.key, "'{}' is not a joint of the chain {} -> {}{} (joints: {})", e.name, spec.root,
                 spec.tip, did_you_mean(e.name, names), list);
        }
        x.theta(1 + j) = r.real(shown, e.value, shown, "a joint position (rad)");
        written[static_cast<std::size_t>(j)] = e.value;
      }
    } else if (joints.IsDefined()) {
      if (!joints.IsSequence() || joints.size() != kArm)
        r.fail("robot.initial.joints", joints,
               "robot.initial.joints must be a list of {} joint positions (rad) or a map joint name -> "
               "position, got {}",
               kArm, value_text(joints));
      for (int j = 0; j < kArm; ++j) {
        x.theta(1 + j) = r.real("robot.initial.joints", joints[j], fmt::format("robot.initial.joints[{}]", j),
                                "a joint position (rad)");
        written[static_cast<std::size_t>(j)] = joints[j];
      }
    }
    for (int j = 0; j < kArm; ++j) {
      const auto& info = robot.joints()[static_cast<std::size_t>(j)];
      const double q = x.theta(1 + j);
      if (info.continuous || (q >= info.lower && q <= info.upper)) continue;
      const auto& node = written[static_cast<std::size_t>(j)];
      r.fail("robot.initial.joints", node.IsDefined() ? node : joints,
             "robot.initial.joints: {} = {} is outside the joint's limits [{}, {}]{}", info.name, real_text(q),
             real_text(info.lower), real_text(info.upper), node.IsDefined() ? "" : " (the default position)");
    }
  }

  const Robot& load_robot(const Reader& r, const RobotSpec& spec) {
    std::string key = fmt::format("{}\n{}\n{}\n{}\n{}", spec.urdf.string(), spec.root, spec.tip,
                                  to_string(spec.base_model), spec.track_width);
    for (const auto& l : spec.locked) key += fmt::format("\n{}={}", l.name, l.value);
    if (auto it = robots_.find(key); it != robots_.end()) return it->second;
    try {
      return robots_.emplace(key, Robot::load(spec)).first->second;
    } catch (const Error& ex) {
      // Point at the key the message is about when the file gives it.
      const std::string what = ex.what();
      const char* at = r.given("robot.urdf") ? "robot.urdf" : "robot";
      for (const char* k : {"robot.root", "robot.tip", "robot.locked"}) {
        const bool about = what.find(k) != std::string::npos ||
                           (std::string_view(k) == "robot.locked" && what.find("locked joint") != std::string::npos);
        if (about && r.given(k)) at = k;
      }
      throw usage_error("{}: robot: {}", r.where(at), ex.what());
    }
  }

  static void check_weights(const Reader& r, const Weights& w) {
    // One matrix at a time, so the message points at the one that is wrong.
    Weights q_only;
    q_only.Q = w.Q;
    Weights r_only;
    r_only.R = w.R;
    for (const auto& [key, trial] : {std::pair{"controller.Q", q_only}, std::pair{"controller.R", r_only}}) {
      try {
        validate_weights(trial);
      } catch (const Error& ex) {
        r.fail(key, r.get(key), "{}", ex.what());
      }
    }
  }

  void read_human(const Reader& r, RunSettings& s) {
    HumanSettings& h = s.human;
    h.process = parse_human_process(r.choice_at("human.process", to_string(h.process), {"random_walk", "offset"}));
    h.mu = r.vector_at<3>("human.mu", h.mu, "metres per step");
    const bool has_sd = r.given("human.stddev"), has_cov = r.given("human.covariance");
    if (has_sd && has_cov)
      r.fail("human.covariance", r.get("human.covariance"),
             "give either human.stddev or human.covariance, not both (human.stddev is at {})",
             r.where("human.stddev"));
    if (has_sd) {
      const Vec3 sd = r.vector_at<3>("human.stddev", Vec3::Zero(), "standard deviations in metres", true);
      h.covariance = sd.array().square().matrix().asDiagonal();
    } else if (has_cov) {
      h.covariance = r.weight_at<kHuman>("human.covariance", false);
    }
    h.scale = r.real_at("human.scale", h.scale, "a number >= 0 (q, multiplies the covariance)",
                        [](double v) { return v >= 0; });
    HumanBelief b;
    b.mu = h.mu;
    b.sigma = h.sigma();
    try {
      validate_belief(b);
    } catch (const Error& ex) {
      const char* at = has_sd ? "human.stddev" : has_cov ? "human.covariance" : "human.scale";
      r.fail(at, r.get(at), "{}: {} (Sigma = human.scale * {})", at, ex.what(),
             has_sd ? "diag(human.stddev^2)" : "human.covariance");
    }
    h.replay = r.path_at("human.replay");
    if (h.replay) {
      const auto n = r.get("human.replay");
      r.require_file("human.replay", n, "human.replay", *h.replay);
      std::size_t rows = 0;
      if (auto it = replay_rows_.find(h.replay->string()); it != replay_rows_.end()) {
        rows = it->second;
      } else {
        try {
          rows = read_human_path(*h.replay).h.size();
        } catch (const Error& ex) {
          r.fail("human.replay", n, "human.replay: {}", ex.what());
        }
        replay_rows_[h.replay->string()] = rows;
      }
      const auto want = static_cast<std::size_t>(s.simulation.steps) + 1;
      if (rows != want)
        r.fail("human.replay", n,
               "human.replay {} holds h(0..{}), {} rows, but simulation.steps is {}: it must hold h(0..T), {} rows",
               h.replay->string(), static_cast<long long>(rows) - 1, rows, s.simulation.steps, want);
    }
  }

  void read_trajectory(const Reader& r, RunSettings& s) {
    const auto entries = r.entries_at("trajectories", "name -> trajectory CSV file");
    if (entries.empty())
      r.fail("trajectories", r.get("trajectories"),
             "trajectories must name at least one trajectory CSV file (e.g. trajectories: {{A: A.csv}})");
    std::vector<std::string> names;
    std::string list;
    for (const auto& e : entries) {
      const auto shown = "trajectories." + e.name;
      const auto file = r.resolve(shown, e.value, shown);
      r.require_file(shown, e.value, shown, file);
      names.push_back(e.name);
      list += (list.empty() ? "" : ", ") + e.name;
    }
    const auto n = r.get("trajectory");
    if (!n.IsDefined()) {
      if (entries.size() > 1)
        r.fail("trajectory", n,
               "trajectory is required when several trajectories are defined ({}): choose one, or sweep "
               "over trajectory",
               list);
      s.trajectory = entries.front().name;
    } else {
      s.trajectory = r.text("trajectory", n, "trajectory");
      if (std::find(names.begin(), names.end(), s.trajectory) == names.end()) {
        r.fail("trajectory", n, "unknown trajectory '{}'{} (defined in trajectories: {})", s.trajectory,
               did_you_mean(s.trajectory, names), list);
      }
    }
    const auto& e = *std::find_if(entries.begin(), entries.end(), [&](const auto& x) { return x.name == s.trajectory; });
    const auto shown = "trajectories." + e.name;
    s.trajectory_file = r.resolve(shown, e.value, shown);
    int steps = 0;
    if (auto it = trajectory_steps_.find(s.trajectory_file.string()); it != trajectory_steps_.end()) {
      steps = it->second;
    } else {
      try {
        steps = uampc::read_trajectory(s.trajectory_file, s.trajectory).steps();
      } catch (const Error& ex) {
        r.fail(shown, e.value, "{}: {}", shown, ex.what());
      }
      trajectory_steps_[s.trajectory_file.string()] = steps;
    }
    if (steps != s.simulation.steps)
      r.fail(shown, e.value,
             "trajectory '{}' ({}) holds r(0..{}), {} rows, but simulation.steps is {}: it must hold r(0..T), {} rows",
             e.name, s.trajectory_file.string(), steps, steps + 1, s.simulation.steps, s.simulation.steps + 1);
  }

  void read_experiment(const Reader& r, Experiment& e) const {
    const auto seed = r.get("seed");
    if (seed.IsDefined()) {
      std::optional<std::uint64_t> v;
      if (seed.IsScalar()) v = parse_integer<std::uint64_t>(seed.Scalar());
      if (!v) r.fail("seed", seed, "seed must be an unsigned 64-bit integer (0 to {}), got {}",
                     std::numeric_limits<std::uint64_t>::max(), value_text(seed));
      e.seed = *v;
    }
    e.trials = static_cast<int>(r.integer_at("trials", e.trials, 1, std::numeric_limits<int>::max(),
                                             "an integer >= 1 (Monte Carlo trials per grid point)"));
    OutputSettings& o = e.output;
    const auto dir = r.path_at("output.directory");
    o.directory = dir ? *dir : (fs::current_path() / "out" / file_.stem()).lexically_normal();
    o.per_step = r.boolean_at("output.per_step", o.per_step);
    o.trials = r.boolean_at("output.trials", o.trials);
    o.reference = r.path_at("output.reference");
    if (o.reference) r.require_file("output.reference", r.get("output.reference"), "output.reference", *o.reference);
  }

  // -------------------------------------------------------------------------------------
  // The resolved experiment as YAML: every key with its value, defaults marked. Loading it
  // again gives the same experiment.
  std::string dump(const Reader& r, const Experiment& e) const {
    const RunSettings& s = e.grid.front().settings;
    std::string out;
    const auto mark = [&](const std::string& key) -> std::string {
      for (const auto& a : axes_) {
        if (a.key == key || is_under(key, a.key)) return "  # swept";
      }
      if (!r.given(key)) return "  # default";
      if (r.command_line_origin(key)) return "  # --set";
      return "";
    };
    const auto line = [&](int indent, const std::string& key, const std::string& value) {
      out += fmt::format("{:{}}{}: {}{}\n", "", indent, config::leaf_of(key), value, mark(key));
    };
    const auto head = [&](int indent, const std::string& key) {
      out += fmt::format("{:{}}{}:\n", "", indent, config::leaf_of(key));
    };

    head(0, "robot");
    line(2, "robot.urdf", yaml_string(s.robot.urdf.string()));
    line(2, "robot.root", yaml_string(s.robot.root));
    line(2, "robot.tip", yaml_string(s.robot.tip));
    std::string locked = "{";
    for (const auto& l : s.robot.locked)
      locked += fmt::format("{}{}: {}", locked.size() > 1 ? ", " : "", yaml_string(l.name), real_text(l.value));
    line(2, "robot.locked", locked + "}");
    line(2, "robot.base_model", to_string(s.robot.base_model));
    line(2, "robot.track_width", real_text(s.robot.track_width));
    head(2, "robot.initial");
    line(4, "robot.initial.heading", real_text(s.initial.theta(0)));
    line(4, "robot.initial.base", list_text(s.initial.base));
    line(4, "robot.initial.joints", list_text(s.initial.theta.tail<kArm>()));
    head(0, "simulation");
    line(2, "simulation.steps", std::to_string(s.simulation.steps));
    line(2, "simulation.tau", real_text(s.simulation.tau));
    head(0, "controller");
    line(2, "controller.horizon", std::to_string(s.controller.horizon));
    line(2, "controller.Q", matrix_text(s.controller.weights.Q, true));
    line(2, "controller.R", matrix_text(s.controller.weights.R, true));
    head(0, "human");
    line(2, "human.process", to_string(s.human.process));
    line(2, "human.mu", list_text(s.human.mu));
    if (r.given("human.stddev"))
      line(2, "human.stddev", list_text(r.vector_at<3>("human.stddev", Vec3::Zero(), "", true)));
    else
      line(2, "human.covariance", matrix_text(s.human.covariance, false));
    line(2, "human.scale", real_text(s.human.scale));
    line(2, "human.replay", s.human.replay ? yaml_string(s.human.replay->string()) : "null");
    head(0, "trajectories");
    for (const auto& entry : r.entries_at("trajectories", "")) {
      const auto key = "trajectories." + entry.name;
      out += fmt::format("  {}: {}{}\n", yaml_string(entry.name),
                         yaml_string(r.resolve(key, entry.value, key).string()), mark(key));
    }
    line(0, "trajectory", yaml_string(s.trajectory));
    line(0, "seed", std::to_string(e.seed));
    line(0, "trials", std::to_string(e.trials));
    if (!axes_.empty()) {
      head(0, "sweep");
      for (const auto& a : axes_) {
        const auto* info = config::find_key(a.key);
        std::string values;
        for (std::size_t i = 0; i < a.texts.size(); ++i) {
          std::string v = a.texts[i];
          if (info && info->is_path) {
            // Paths as resolved, so the dump can be loaded from anywhere.
            const YAML::Node n = YAML::Load(v);
            if (n.IsScalar()) v = yaml_string(r.resolve(a.key, n, a.key).string());
          }
          values += (i ? ", " : "") + v;
        }
        out += fmt::format("  {}: [{}]{}\n", a.key, values, a.origin.empty() ? "" : "  # --set");
      }
    }
    head(0, "output");
    line(2, "output.directory", yaml_string(e.output.directory.string()));
    line(2, "output.per_step", e.output.per_step ? "true" : "false");
    line(2, "output.trials", e.output.trials ? "true" : "false");
    line(2, "output.reference", e.output.reference ? yaml_string(e.output.reference->string()) : "null");
    return out;
  }

  fs::path file_;
  std::string name_;
  fs::path dir_;
  std::string text_;
  std::vector<Override> overrides_, sweep_overrides_, plain_;
  mutable std::map<std::string, std::string> axis_origin_;
  std::vector<Axis> axes_;
  std::map<std::string, Robot> robots_;
  std::map<std::string, int> trajectory_steps_;
  std::map<std::string, std::size_t> replay_rows_;
};

}  // namespace

Override parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw usage_error("--set {}: expected key.path=value (e.g. --set controller.horizon=10)", text);
  Override o;
  o.key = text.substr(0, eq);
  o.value = text.substr(eq + 1);
  const auto trim = [](std::string& s) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? std::string{} : s.substr(b, e - b + 1);
  };
  trim(o.key);
  if (o.key.empty()) throw usage_error("--set {}: the key before '=' is empty", text);
  return o;
}

Experiment load_experiment(const fs::path& file, const std::vector<Override>& overrides) {
  return Loader(file, overrides).load();
}

namespace {
std::string trim_right(std::string s) {
  s.erase(s.find_last_not_of(' ') + 1);
  return s;
}
}  // namespace

std::string describe_experiment(const Experiment& e) {
  std::string out = fmt::format(
      "# experiment {}, fully resolved\n"
      "# \"# default\": not given, the default; \"# swept\": a sweep axis (grid point 0 shown);\n"
      "# \"# --set\": given on the command line\n",
      e.config_file.string());
  out += e.resolved;
  std::string axes;
  for (const auto& a : e.axes) axes += fmt::format("{}{} ({})", axes.empty() ? "" : " x ", a.key, a.values.size());
  out += fmt::format("# grid: {} point{}{}{}, {} trial{} each, seed {}\n", e.grid.size(), e.grid.size() == 1 ? "" : "s",
                     axes.empty() ? "" : " = ", axes, e.trials, e.trials == 1 ? "" : "s", e.seed);
  // A table: index, then one column per axis, each as wide as its widest entry.
  std::vector<std::size_t> width;
  for (const auto& a : e.axes) {
    std::size_t w = a.key.size();
    for (const auto& v : a.values) w = std::max(w, v.size());
    width.push_back(w);
  }
  const std::size_t iw = std::max<std::size_t>(5, std::to_string(e.grid.size()).size());
  std::string row = fmt::format("# {:>{}}", "index", iw);
  for (std::size_t k = 0; k < e.axes.size(); ++k) row += fmt::format("  {:<{}}", e.axes[k].key, width[k]);
  out += trim_right(row) + "\n";
  for (const auto& gp : e.grid) {
    row = fmt::format("# {:>{}}", gp.index, iw);
    for (std::size_t k = 0; k < gp.coordinates.size(); ++k)
      row += fmt::format("  {:<{}}", gp.coordinates[k].value, width[k]);
    out += trim_right(row) + "\n";
  }
  return out;
}

}  // namespace uampc
