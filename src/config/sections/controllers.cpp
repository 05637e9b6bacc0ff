// controllers and baseline: the controllers an experiment compares, each a kind of the
// registry (controllers/registry.hpp) with the kind's own parameters, read and dumped from
// the kind's parameter table; and the one the others are compared with.
#include "config/sections/sections.hpp"

#include <cctype>

#include "controllers/registry.hpp"
#include "solvers/ua_dare.hpp"

namespace uampc::config {

namespace {

std::string join(const std::vector<std::string>& v, std::string_view sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : std::string(sep)) + x;
  return s;
}

std::vector<std::string> kind_names() {
  std::vector<std::string> out;
  for (const auto& k : controller_kinds()) out.push_back(k.kind);
  return out;
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates,
                         const std::string& prefix = "") {
  const auto near = nearest(word, candidates);
  return near ? fmt::format("; did you mean '{}{}'?", prefix, *near) : "";
}

// A controller name becomes a CSV column and part of file names.
bool valid_name(const std::string& s) {
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  for (const char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

constexpr std::string_view kBeliefForms =
    "model, none, online, {mu: [3 numbers], stddev: [3 numbers >= 0]}, {mu: [3 numbers], covariance: a 3x3 "
    "list of lists} (mu defaults to zero) or {online: {prior: model | none | {mu, stddev | covariance}, "
    "strength: a number >= 0, forgetting: a number in (0, 1]}}";

constexpr std::string_view kPriorForms =
    "model, none, {mu: [3 numbers], stddev: [3 numbers >= 0]} or {mu: [3 numbers], covariance: a 3x3 list of "
    "lists} (mu defaults to zero)";

std::string accepted(const ParamSpec& p) {
  const bool lo = std::isfinite(p.min), hi = std::isfinite(p.max);
  const auto bounds = [&](std::string_view what) {
    if (lo && hi) return fmt::format("{} between {} and {}", what, real_text(p.min), real_text(p.max));
    if (lo) return fmt::format("{} >= {}", what, real_text(p.min));
    if (hi) return fmt::format("{} <= {}", what, real_text(p.max));
    return std::string(what);
  };
  switch (p.type) {
    case ParamType::real: return bounds("a number");
    case ParamType::integer: return bounds("an integer");
    case ParamType::boolean: return "true or false";
    case ParamType::choice: return "one of " + join(p.choices, " | ");
    case ParamType::belief: return std::string(kBeliefForms);
  }
  return {};
}

// The keys of a map at `key`, each once and each one of `keys`; returns which were given.
std::map<std::string, int> map_keys(const Reader& r, const std::string& key, const YAML::Node& n,
                                    const std::vector<std::string>& keys, std::string_view what) {
  std::map<std::string, int> seen;
  std::string list;
  for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string name = r.text(key, it->first, fmt::format("a key of {}", key));
    const std::string full = key + "." + name;
    if (auto [pos, fresh] = seen.emplace(name, it->first.Mark().line + 1); !fresh)
      r.fail(full, it->first, "duplicate key '{}' (first given at line {})", full, pos->second);
    if (std::find(keys.begin(), keys.end(), name) == keys.end())
      r.fail(full, it->first, "unknown key '{}'{} (keys of {}: {})", full, did_you_mean(name, keys, key + "."), what,
             list);
  }
  return seen;
}

// {mu, stddev | covariance} at `key`: a belief or a prior given by its numbers.
HumanBelief read_given(const Reader& r, const std::string& key, const YAML::Node& n, std::string_view what) {
  const auto seen = map_keys(r, key, n, {"mu", "stddev", "covariance"}, what);
  const bool has_sd = seen.count("stddev") > 0, has_cov = seen.count("covariance") > 0;
  if (has_sd && has_cov)
    r.fail(key + ".covariance", r.get(key + ".covariance"), "give either {0}.stddev or {0}.covariance, not both", key);
  if (!has_sd && !has_cov)
    r.fail(key, n, "{0} must give {0}.stddev or {0}.covariance (and {0}.mu, zero when left out), got {1}", key,
           value_text(n));
  HumanBelief b;
  b.mu = r.vector_at<3>(key + ".mu", Vec3::Zero(), "metres per step");
  if (has_sd) {
    const Vec3 sd = r.vector_at<3>(key + ".stddev", Vec3::Zero(), "standard deviations in metres", true);
    b.sigma = sd.array().square().matrix().asDiagonal();
  } else {
    b.sigma = r.weight_at<3>(key + ".covariance", false);
  }
  try {
    validate_belief(b);
  } catch (const InputError& ex) {
    const std::string at = key + (ex.subject() == "mu" ? ".mu" : has_sd ? ".stddev" : ".covariance");
    r.fail(at, r.get(at), "{}: {} {}", at, ex.subject(), ex.problem());
  }
  return b;
}

// {online: {prior, strength, forgetting}} at `key`; `n` is the value of `online` (null or
// an empty map: every default).
OnlineBeliefSpec read_online(const Reader& r, const std::string& key, const YAML::Node& n) {
  OnlineBeliefSpec o;
  if (!n.IsDefined() || n.IsNull()) return o;
  if (!n.IsMap())
    r.fail(key, n, "{} must be a map {{prior: ..., strength: ..., forgetting: ...}} (each may be left out), got {}", key,
           value_text(n));
  const auto seen = map_keys(r, key, n, {"prior", "strength", "forgetting"}, "an online belief");
  if (seen.count("prior")) {
    const std::string at = key + ".prior";
    const auto p = r.get(at);
    if (p.IsScalar() && p.Scalar() == "model") {
      o.prior = OnlineBeliefSpec::Prior::model;
    } else if (p.IsScalar() && p.Scalar() == "none") {
      o.prior = OnlineBeliefSpec::Prior::none;
    } else if (p.IsMap()) {
      o.prior = OnlineBeliefSpec::Prior::given;
      o.given = read_given(r, at, p, "a prior");
    } else {
      r.fail(at, p, "{} must be {}, got {}{}", at, kPriorForms, value_text(p),
             p.IsScalar() ? did_you_mean(p.Scalar(), {"model", "none"}) : std::string());
    }
  }
  o.strength = r.real_at(key + ".strength", o.strength, "a number >= 0 (the prior's weight in observations)",
                         [](double v) { return v >= 0.0; });
  o.forgetting = r.real_at(key + ".forgetting", o.forgetting,
                           "a number in (0, 1] (lambda: 1 keeps every observation, smaller forgets faster)",
                           [](double v) { return v > 0.0 && v <= 1.0; });
  return o;
}

BeliefSpec read_belief(const Reader& r, const std::string& key, const YAML::Node& n) {
  if (n.IsScalar()) {
    if (n.Scalar() == "model") return {BeliefSpec::Source::model, {}};
    if (n.Scalar() == "none") return {BeliefSpec::Source::none, {}};
    if (n.Scalar() == "online") return {BeliefSpec::Source::online, {}};
    r.fail(key, n, "{} must be {}, got {}{}", key, kBeliefForms, value_text(n),
           did_you_mean(n.Scalar(), {"model", "none", "online"}));
  }
  if (!n.IsMap()) r.fail(key, n, "{} must be {}, got {}", key, kBeliefForms, value_text(n));
  if (n["online"]) {
    const auto seen = map_keys(r, key, n, {"online"}, "an online belief (online alone)");
    (void)seen;
    BeliefSpec b{BeliefSpec::Source::online, {}};
    b.online = read_online(r, key + ".online", r.get(key + ".online"));
    return b;
  }
  BeliefSpec b{BeliefSpec::Source::given, {}};
  b.given = read_given(r, key, n, "a belief");
  return b;
}

ParamValue read_param(const Reader& r, const std::string& key, const YAML::Node& n, const ParamSpec& p) {
  const std::string acc = accepted(p);
  switch (p.type) {
    case ParamType::real: {
      const double v = r.real(key, n, key, acc);
      if (v < p.min || v > p.max) r.fail(key, n, "{} must be {}, got {}", key, acc, value_text(n));
      return v;
    }
    case ParamType::integer: {
      std::optional<long long> v;
      if (n.IsScalar() && n.Tag() != "!") v = parse_integer<long long>(n.Scalar());
      if (!v || static_cast<double>(*v) < p.min || static_cast<double>(*v) > p.max)
        r.fail(key, n, "{} must be {}, got {}{}", key, acc, value_text(n), quoted_note(n, "the number"));
      return *v;
    }
    case ParamType::boolean: {
      std::optional<bool> v;
      if (n.IsScalar() && n.Tag() != "!") v = parse_bool(n.Scalar());
      if (!v) r.fail(key, n, "{} must be true or false, got {}{}", key, value_text(n), quoted_note(n, "true or false"));
      return *v;
    }
    case ParamType::choice: return r.choice(key, n, p.choices);
    case ParamType::belief: return read_belief(r, key, n);
  }
  return p.fallback;
}

// A parameter value as YAML, for the dump and the default tree.
std::string param_text(const ParamValue& v) {
  struct Text {
    std::string operator()(double x) const { return real_text(x); }
    std::string operator()(long long x) const { return std::to_string(x); }
    std::string operator()(bool x) const { return x ? "true" : "false"; }
    std::string operator()(const std::string& x) const { return yaml_string(x); }
    std::string operator()(const BeliefSpec& b) const {
      switch (b.source) {
        case BeliefSpec::Source::model: return "model";
        case BeliefSpec::Source::none: return "none";
        case BeliefSpec::Source::given: break;
        case BeliefSpec::Source::online: {
          const OnlineBeliefSpec& o = b.online;
          if (o.is_default()) return "online";
          const std::string prior =
              o.prior == OnlineBeliefSpec::Prior::model  ? "model"
              : o.prior == OnlineBeliefSpec::Prior::none ? "none"
                                                         : fmt::format("{{mu: {}, covariance: {}}}", list_text(o.given.mu),
                                                                       matrix_text(o.given.sigma, false));
          return fmt::format("{{online: {{prior: {}, strength: {}, forgetting: {}}}}}", prior, real_text(o.strength),
                             real_text(o.forgetting));
        }
      }
      return fmt::format("{{mu: {}, covariance: {}}}", list_text(b.given.mu), matrix_text(b.given.sigma, false));
    }
  };
  return std::visit(Text{}, v);
}

// The keys of a kind's table directly under `group` ("" or "pose."): the plain ones and
// the names of the nested groups (a parameter "pose.every" makes "pose" a group).
std::vector<std::string> group_keys(const ControllerKind& kind, const std::string& group) {
  std::vector<std::string> keys;
  for (const auto& p : kind.params) {
    if (p.name.compare(0, group.size(), group) != 0) continue;
    const std::string rest = p.name.substr(group.size());
    const std::string key = rest.substr(0, rest.find('.'));
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  }
  return keys;
}

// Reads the map `node` at `path` (a controller, or one of its groups) into spec.
void read_params(const Reader& r, const std::string& path, const YAML::Node& node, const ControllerKind& kind,
                 const std::string& group, ControllerSpec& spec) {
  std::vector<std::string> keys = group_keys(kind, group);
  if (group.empty()) keys.insert(keys.begin(), "kind");
  std::map<std::string, int> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = r.text(path, it->first, fmt::format("a key of {}", path));
    const std::string full = path + "." + name;
    if (auto [pos, fresh] = seen.emplace(name, it->first.Mark().line + 1); !fresh)
      r.fail(full, it->first, "duplicate key '{}' (first given at line {})", full, pos->second);
    if (group.empty() && name == "kind") continue;
    // As elsewhere in a file: a dotted key (pose.every: 3) would be read beside its nested
    // spelling (pose: {every: 7}) and one of the two silently win; a file nests keys.
    if (const auto dot = name.find('.'); dot != std::string::npos) {
      std::string nested = value_text(r.child(full, it->second));
      std::string rest = name;
      std::vector<std::string> parts;
      for (std::size_t at = 0; (at = rest.find('.')) != std::string::npos; rest = rest.substr(at + 1))
        parts.push_back(rest.substr(0, at));
      nested = rest + ": " + nested;
      for (auto p = parts.rbegin(); p != parts.rend(); ++p) nested = *p + ": {" + nested + "}";
      r.fail(full, it->first, "key '{}' is written with a '.' in one key; a file nests keys: write {}", full, nested);
    }
    const YAML::Node value = r.child(full, it->second);  // a swept value at this grid point
    const std::string param = group + name;
    const auto p = std::find_if(kind.params.begin(), kind.params.end(), [&](const auto& x) { return x.name == param; });
    if (p != kind.params.end()) {
      spec.params[static_cast<std::size_t>(p - kind.params.begin())].second = read_param(r, full, value, *p);
      continue;
    }
    const std::string sub = param + ".";
    const bool is_group = std::any_of(kind.params.begin(), kind.params.end(),
                                      [&](const auto& x) { return x.name.compare(0, sub.size(), sub) == 0; });
    if (!is_group) {
      if (group.empty())
        r.fail(full, it->first, "unknown key '{}'{} (keys of a {} controller: {})", full,
               did_you_mean(name, keys, path + "."), kind.kind, join(keys));
      r.fail(full, it->first, "unknown key '{}'{} (keys of {}: {})", full, did_you_mean(name, keys, path + "."), path,
             join(keys));
    }
    if (!value.IsMap())
      r.fail(full, value, "{} must be a map {{{}}}, got {}", full, join(group_keys(kind, sub)), value_text(value));
    read_params(r, full, value, kind, sub, spec);
  }
}

}  // namespace

void read_controllers(const Reader& r, Caches&, RunSettings& s) {
  const auto kinds = kind_names();
  const auto n = r.get("controllers");
  if (!n.IsDefined() || n.IsNull() || (n.IsMap() && n.size() == 0))
    r.fail("controllers", n, "controllers must define at least one controller, name -> {{kind: K, ...}} (kinds: {})",
           join(kinds));
  s.controllers.clear();
  for (const auto& e : r.entries_at("controllers", "controller name -> {kind: K, parameters of K}")) {
    const std::string path = "controllers." + e.name;
    if (!valid_name(e.name))
      r.fail(path, e.key,
             "controller name '{}' is not accepted: a name is a letter followed by letters, digits or _ "
             "([A-Za-z][A-Za-z0-9_]*), as it becomes a CSV column and part of file names",
             e.name);
    if (!e.value.IsMap())
      r.fail(path, e.value, "{} must be a map {{kind: K, parameters of K}} (kinds: {}), got {}", path, join(kinds),
             value_text(e.value));
    const auto kind_node = r.get(path + ".kind");
    if (!kind_node.IsDefined())
      r.fail(path, e.key, "{}.kind is required: the kind of controller (kinds: {})", path, join(kinds));
    const std::string kind_name = r.text(path + ".kind", kind_node, path + ".kind");
    const ControllerKind* kind = find_controller_kind(kind_name);
    if (!kind)
      r.fail(path + ".kind", kind_node, "unknown controller kind '{}'{} (kinds: {})", kind_name,
             did_you_mean(kind_name, kinds), join(kinds));

    ControllerSpec spec = spec_with_defaults(*kind, e.name);
    read_params(r, path, e.value, *kind, "", spec);
    s.controllers.push_back(std::move(spec));
  }
}

void read_baseline(const Reader& r, Experiment& e) {
  const auto& first = e.grid.front().settings.controllers;
  e.controller_names.clear();
  for (const auto& c : first) e.controller_names.push_back(c.name);
  for (const auto& gp : e.grid) {  // only parameters may be swept
    const auto& cs = gp.settings.controllers;
    bool same = cs.size() == first.size();
    for (std::size_t i = 0; same && i < cs.size(); ++i) same = cs[i].name == first[i].name && cs[i].kind == first[i].kind;
    if (!same)
      throw usage_error("{}: grid point {} has other controllers than grid point 0: the sweep may change "
                        "parameters of the controllers, not their names or kinds",
                        r.file(), gp.index);
  }
  const std::string list = join(e.controller_names);
  const auto n = r.get("baseline");
  if (!n.IsDefined() || n.IsNull()) {
    if (first.size() == 1) {
      e.baseline = 0;
      return;
    }
    // Pointed at the controllers: that is where the several were written.
    r.fail("controllers", r.get("controllers"),
           "baseline is required when several controllers are defined ({}): name the one the others are "
           "compared with",
           list);
  }
  const std::string name = r.text("baseline", n, "baseline");
  const auto it = std::find(e.controller_names.begin(), e.controller_names.end(), name);
  if (it == e.controller_names.end())
    r.fail("baseline", n, "unknown controller '{}' in baseline{} (controllers: {})", name,
           did_you_mean(name, e.controller_names), list);
  e.baseline = static_cast<std::size_t>(it - e.controller_names.begin());
}

void dump_controllers(Dump& d, std::string_view key, const Experiment& e) {
  if (key == "baseline") {
    d.line("baseline", yaml_string(e.controller_names.at(e.baseline)));
    return;
  }
  d.head("controllers");
  for (const auto& spec : e.grid.front().settings.controllers) {
    const std::string path = "controllers." + spec.name;
    d.head(path);
    d.line(path + ".kind", yaml_string(spec.kind));
    std::string group;  // the nested group whose head was written last
    for (const auto& [name, value] : spec.params) {
      const auto dot = name.rfind('.');
      const std::string g = dot == std::string::npos ? "" : name.substr(0, dot);
      if (!g.empty() && g != group) d.head(path + "." + g);
      group = g;
      d.line(path + "." + name, param_text(value));
    }
  }
}

// In the experiment's identity: every controller's name and kind, and every parameter of
// its kind (ControllerSpec::params, in the kind's declaration order), each under its own
// key controllers.NAME.KEY, so a parameter a kind adds is in the identity without a line here.
void identify_controllers(Identity& id, std::string_view key, const Experiment& e, const RunSettings& s) {
  if (key == "baseline") {
    id.text(e.controller_names.at(e.baseline));
    return;
  }
  id.integer(static_cast<long long>(s.controllers.size()));
  for (const auto& spec : s.controllers) id.text(spec.name);
  for (const auto& spec : s.controllers) {
    const std::string path = "controllers." + spec.name;
    id.at(path + ".kind").text(spec.kind);
    for (const auto& [name, value] : spec.params) id.at(path + "." + name).param(value);
  }
}

std::vector<TreeDefault> controllers_defaults() {
  // The default pair as YAML: each controller's kind and the parameters that differ from
  // the kind's defaults.
  std::string yaml;
  for (const auto& spec : default_controllers()) {
    const ControllerKind& kind = *find_controller_kind(spec.kind);
    std::string entry = "kind: " + yaml_string(spec.kind);
    for (std::size_t i = 0; i < spec.params.size(); ++i) {
      if (param_text(spec.params[i].second) != param_text(kind.params[i].fallback))
        entry += fmt::format(", {}: {}", spec.params[i].first, param_text(spec.params[i].second));
    }
    yaml += fmt::format("{}{}: {{{}}}", yaml.empty() ? "" : ", ", spec.name, entry);
  }
  return {{"controllers", "{" + yaml + "}", ""}, {"baseline", std::string(kDefaultBaseline), "controllers"}};
}

}  // namespace uampc::config
