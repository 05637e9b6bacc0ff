#include "config/expand.hpp"

#include <atomic>

namespace uampc::config {

std::string override_text(const Override& o) { return fmt::format("--set {}={}", o.key, o.value); }

YAML::Node load_override_value(const Override& o) {
  YAML::Node v;
  try {
    v = YAML::Load(o.value);
  } catch (const YAML::Exception& e) {
    throw usage_error("{}: the value is not valid YAML: {}", override_text(o), e.msg);
  }
  if (const auto bad = find_tag(v, o.key))
    throw usage_error("{}: {}: the tag '{}' is not accepted; write the value without a tag", override_text(o),
                      bad->path, bad->tag);
  return v;
}

namespace {
// "a: {b: {c: value}}" for the path a.b.c.
std::string nested_spelling(const std::vector<std::string>& parts, const std::string& value) {
  std::string s = value;
  for (std::size_t i = parts.size(); i-- > 0;) s = i + 1 == parts.size() ? parts[i] + ": " + s : parts[i] + ": {" + s + "}";
  return s;
}
}  // namespace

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
      r.fail(full, key, "duplicate key '{}' (first given at line {})", visible_text(full), pos->second);
    if (path == "sweep") continue;  // axes are checked with the sweep
    // A dotted key would pass the schema (its path is a key) yet never be looked up, since a
    // lookup follows nested maps: reject it rather than use the default.
    if (name.find('.') != std::string::npos) {
      const auto* section = config::find_key(path);
      if (section && section->kind == KeyKind::names)
        r.fail(full, key, "a name in {} cannot contain '.', got '{}'", path, visible_text(name));
      r.fail(full, key, "key '{}' is written with a '.' in one key; a file nests keys: write {}", visible_text(full),
             nested_spelling(config::split_path(full), value_text(it->second)));
    }
    if (config::named_entry_parent(full)) continue;
    const auto* info = config::find_key(full);
    if (!info) {
      const std::string invisible = invisible_names(full);
      if (invisible.empty()) r.fail(full, key, "unknown key '{}'{}", full, config::unknown_key_hint(full));
      const std::string plain = without_invisible(full);
      r.fail(full, key, "unknown key '{}' (it holds an invisible character, {}){}", visible_text(full), invisible,
             config::find_key(plain) ? did_you_mean(plain) : config::unknown_key_hint(plain));
    }
    if (info->kind == KeyKind::section || info->kind == KeyKind::names) check_section(r, it->second, full);
  }
}

namespace {

std::atomic<std::size_t> g_copied_maps{0};

// A copy of map `m` sharing every entry, in which `leaf` maps to `value` (in its place, or
// appended).
YAML::Node with_entry(Tree& t, const YAML::Node& m, const std::string& leaf, const YAML::Node& value) {
  YAML::Node out(YAML::NodeType::Map);
  bool done = false;
  if (m.IsMap()) {
    for (auto it = m.begin(); it != m.end(); ++it) {
      if (!done && it->first.IsScalar() && it->first.Scalar() == leaf) {
        out.force_insert(it->first, value);
        done = true;
      } else {
        out.force_insert(it->first, it->second);
      }
    }
    t.copies.emplace_back(out, t.mark_of(m));
    ++g_copied_maps;
  }
  if (!done) out.force_insert(leaf, value);
  return out;
}

// set_path for a grid point: the maps on the way are copied, so the tree it shares
// nodes with (the base) is left as it was.
void set_path_copying(Tree& t, const std::string& key, const YAML::Node& value, const std::string& origin,
                      const std::string& created, const std::string& what) {
  const auto parts = config::split_path(key);
  std::vector<YAML::Node> maps{t.root};  // the existing map at each level
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    path += (i ? "." : "") + parts[i];
    const YAML::Node& cur = maps.back();
    const YAML::Node child = cur.IsMap() ? lookup(cur, parts[i]) : YAML::Node(YAML::NodeType::Undefined);
    if (!child.IsDefined() || child.IsNull()) {
      maps.emplace_back(YAML::NodeType::Map);
      t.origin.emplace(path, created);
    } else if (!child.IsMap()) {
      throw usage_error("{}: cannot set {}: {} is {}, not a map of keys", what, key, path, value_text(child));
    } else {
      maps.push_back(child);
    }
  }
  // Handles are rebound with reset(): assigning to one would change the node it shares.
  YAML::Node v;
  v.reset(value);
  for (std::size_t i = parts.size(); i-- > 0;) v.reset(with_entry(t, maps[i], parts[i], v));
  t.root.reset(v);
  for (auto it = t.origin.begin(); it != t.origin.end();) {
    it = is_under(it->first, key) ? t.origin.erase(it) : std::next(it);
  }
  t.origin[key] = origin;
}

}  // namespace

std::size_t copied_maps() { return g_copied_maps.load(); }

Expansion::Expansion(std::string name, fs::path dir, Tree file, const std::vector<Override>& overrides,
                     const std::vector<TreeDefault>& defaults)
    : name_(std::move(name)), dir_(std::move(dir)) {
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    const auto& o = overrides[i];
    if (!config::is_settable(o.key)) {
      const bool axis = o.key.substr(0, 6) == "sweep.";
      throw usage_error("{}: unknown key '{}'{}", override_text(o), o.key,
                        config::unknown_path_hint(axis ? o.key.substr(6) : o.key, axis));
    }
    if (o.key == "sweep") {
      sweep_overrides_.push_back(o);
      sweep_set_at_ = i;
    } else if (o.key.substr(0, 6) == "sweep.") {
      sweep_overrides_.push_back(o);
      axis_set_at_[o.key.substr(6)] = i;
    } else {
      plain_.push_back(o);
      plain_at_.push_back(i);
    }
  }

  base_ = std::move(file);
  std::vector<std::string> inserted;
  for (const auto& d : defaults) {
    if (lookup(base_.root, d.key).IsDefined()) continue;
    if (!d.depends_on.empty() &&
        std::find(inserted.begin(), inserted.end(), d.depends_on) == inserted.end())
      continue;
    set_path(base_, d.key, YAML::Load(d.yaml), kDefaultOrigin, kDefaultOrigin, d.key);
    inserted.push_back(d.key);
  }

  for (const auto& o : sweep_overrides_) apply(base_, o);
  read_axes(base_);
  check_plain_against_axes();
  for (const auto& o : plain_) apply(base_, o);

  for (const auto& d : defaults) {
    if (d.depends_on.empty() || std::find(inserted.begin(), inserted.end(), d.key) == inserted.end()) continue;
    const auto own = base_.origin.find(d.key);
    const auto dep = base_.origin.find(d.depends_on);
    if (own != base_.origin.end() && own->second == kDefaultOrigin &&
        (dep == base_.origin.end() || dep->second != kDefaultOrigin)) {
      base_.root.remove(d.key);  // top-level defaults only
      base_.origin.erase(own);
    }
  }

  for (const auto& a : axes_) {
    points_ *= a.texts.size();
    if (points_ > 10'000'000) throw usage_error("{}: the sweep has more than 10^7 grid points", a.location);
  }

  // Each axis's values as nodes, parsed once: the sweep's list, or the one --set value.
  const YAML::Node sweep = lookup(base_.root, "sweep");
  for (const auto& a : axes_) {
    auto& v = values_.emplace_back();
    if (a.single) {
      v.push_back(load_override_value(*a.single));
    } else {
      const YAML::Node list = sweep[a.key];  // the axis key itself contains dots
      for (std::size_t i = 0; i < list.size(); ++i) v.push_back(list[i]);
    }
  }
  first_ = build(0);
}

std::vector<std::size_t> Expansion::digits(std::size_t index) const {
  std::size_t rest = index;
  std::vector<std::size_t> digit(axes_.size());
  for (std::size_t k = axes_.size(); k-- > 0;) {  // last axis varies fastest
    digit[k] = rest % axes_[k].texts.size();
    rest /= axes_[k].texts.size();
  }
  return digit;
}

// The tree of grid point `index`: the base with the point's axis values set.
Tree Expansion::build(std::size_t index) const {
  Tree t = base_;  // shares the base's nodes; set_path_copying copies what it changes
  const auto digit = digits(index);
  for (std::size_t k = 0; k < axes_.size(); ++k) {
    const Axis& a = axes_[k];
    set_path_copying(t, a.key, values_[k][digit[k]], a.origin, a.origin.empty() ? a.location : a.origin, a.location);
  }
  return t;
}

std::vector<Overlay> Expansion::point(std::size_t index, std::vector<GridCoordinate>& coordinates) const {
  const auto digit = digits(index);
  std::vector<Overlay> out;
  out.reserve(axes_.size());
  coordinates.clear();
  for (std::size_t k = 0; k < axes_.size(); ++k) {
    const Axis& a = axes_[k];
    out.push_back({a.key, values_[k][digit[k]]});
    coordinates.push_back({a.key, a.texts[digit[k]], {}});
  }
  return out;
}

std::optional<Tree> Expansion::base_values() const {
  Tree t = first_;
  bool any = false;
  for (const auto& a : axes_) {
    if (a.single) continue;  // replaced on the command line, like any key given there
    const YAML::Node own = lookup(base_.root, a.key);
    if (!own.IsDefined()) continue;
    // The origin the value had before the axis replaced it.
    std::string origin;
    for (std::string p(a.key);; p = std::string(config::parent_of(p))) {
      if (auto it = base_.origin.find(p); it != base_.origin.end()) {
        origin = it->second;
        break;
      }
      if (p.empty()) break;
    }
    set_path_copying(t, a.key, own, origin, origin, a.location);
    any = true;
  }
  if (!any) return std::nullopt;
  return t;
}

void Expansion::apply(Tree& t, const Override& o) {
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

void Expansion::read_axes(const Tree& t) {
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
    if (a.key == "controllers" || is_under(a.key, "controllers")) {
      if (!config::is_sweepable(a.key))
        throw usage_error("{}: {} cannot be swept: the controllers, their names, order and kinds are the same "
                          "at every grid point (a parameter of one may be swept: controllers.NAME.KEY)",
                          a.location, a.key);
    } else if (!config::is_sweepable(a.key)) {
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
void Expansion::check_plain_against_axes() {
  std::vector<Override> rest;
  std::vector<std::size_t> rest_at;
  for (std::size_t k = 0; k < plain_.size(); ++k) {
    const auto& o = plain_[k];
    bool taken = false;
    for (auto& a : axes_) {
      // An axis set on the command line after this --set replaces it: later ones win.
      std::optional<std::size_t> axis_at = sweep_set_at_;
      if (auto it = axis_set_at_.find(a.key); it != axis_set_at_.end())
        axis_at = std::max(it->second, axis_at.value_or(0));
      if ((o.key == a.key || is_under(o.key, a.key)) && axis_at && *axis_at > plain_at_[k]) {
        taken = true;
        continue;
      }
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
    if (!taken) {
      rest.push_back(o);
      rest_at.push_back(plain_at_[k]);
    }
  }
  plain_ = std::move(rest);
  plain_at_ = std::move(rest_at);
}

}  // namespace uampc::config
