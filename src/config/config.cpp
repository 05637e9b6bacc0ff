// YAML experiment files -> Experiment. The pipeline:
//   text --parse once--> tree --defaults, --set--> base tree --sweep axes--> the tree of
//        grid point 0, and per grid point its axis values laid over that tree (expand.cpp)
//        --schema check + section readers--> RunSettings per point --section dumpers-->
//        resolved YAML
// The located reader is yaml_reader.hpp; each section's reader and dumper is in
// sections/<section>.cpp.
#include "config/config.hpp"

#include <algorithm>
#include <fstream>
#include <optional>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "config/expand.hpp"
#include "config/config_schema.hpp"
#include "config/identity.hpp"
#include "config/sections/sections.hpp"
#include "config/yaml_reader.hpp"
#include "error.hpp"
#include "experiment/results.hpp"
#include "output/names.hpp"
#include "sha256.hpp"

namespace uampc {

namespace fs = std::filesystem;

namespace {

using config::Reader;
using config::Tree;

std::string read_text(const fs::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  const auto st = fs::status(file, ec);
  if (ec || !fs::exists(st))
    throw usage_error("{}: cannot read the experiment file: {}", name,
                      (ec ? ec : std::make_error_code(std::errc::no_such_file_or_directory)).message());
  if (fs::is_directory(st)) throw usage_error("{}: cannot read the experiment file: it is a directory", name);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw usage_error("{}: cannot read the experiment file: permission denied or unreadable", name);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Where each YAML document of a stream starts; nothing else.
struct DocumentStarts : YAML::EventHandler {
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// The line (0-based) of the '---' that opens the document starting at `start`: the last
// such line at or before it, else the start's own line.
int marker_line(const std::string& text, const YAML::Mark& start) {
  int line = 0, found = -1;
  for (std::size_t bol = 0; bol < text.size() && line <= start.line; ++line) {
    const auto eol = text.find('\n', bol);
    const std::string_view l(text.data() + bol, (eol == std::string::npos ? text.size() : eol) - bol);
    if (l.substr(0, 3) == "---" && (l.size() == 3 || l[3] == ' ' || l[3] == '\t' || l[3] == '\r')) found = line;
    if (eol == std::string::npos) break;
    bol = eol + 1;
  }
  return found >= 0 ? found : start.line;
}

Tree parse(const std::string& name, const std::string& text) {
  Tree t;
  try {
    t.root = YAML::Load(text);
    // YAML::Load reads the first document only: a second one would be ignored silently.
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentStarts docs;
    while (docs.starts.size() < 2 && parser.HandleNextDocument(docs)) {
    }
    if (docs.starts.size() > 1)
      throw usage_error("{}:{}:1: a second YAML document begins here; an experiment file holds one document "
                        "(remove the '---' line and what follows, or merge it into the first)",
                        name, marker_line(text, docs.starts[1]) + 1);
  } catch (const YAML::Exception& ex) {
    throw usage_error("{}: not valid YAML: {}", config::mark_text(name, ex.mark), ex.msg);
  }
  if (!t.root.IsDefined() || t.root.IsNull()) t.root = YAML::Node(YAML::NodeType::Map);
  if (const auto bad = config::find_tag(t.root, ""))
    throw usage_error("{}: {}: the tag '{}' is not accepted; write the value without a tag",
                      config::mark_text(name, bad->node.Mark()), bad->path.empty() ? "the file" : bad->path,
                      bad->tag);
  return t;
}

// One grid point. A point read over grid point 0's tree (its axis values laid over it)
// skips the schema check: the check looks at the maps and keys, never at a value at an
// axis key (axes are values or named entries), and every point has point 0's maps and keys.
RunSettings read_run(const Reader& r, config::Caches& caches) {
  if (!r.has_overlays()) config::check_section(r, r.root(), "");
  RunSettings s;
  s.initial = default_initial_state();
  config::read_run_sections(r, caches, s);
  return s;
}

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
  const std::string name = file.string();
  const fs::path dir = fs::absolute(file).parent_path().lexically_normal();
  const std::string text = read_text(file);
  Tree tree = parse(name, text);
  // The file alone first, so that its own mistakes are reported at their place.
  config::check_section(Reader(name, dir, tree), tree.root, "");
  const config::Expansion expansion(name, dir, std::move(tree), overrides, config::tree_defaults());

  Experiment e;
  e.config_file = file;
  for (const auto& a : expansion.axes()) e.axes.push_back({a.key, a.texts});
  config::Caches caches;
  // A swept key's own value in the file is checked like any other, though the axis replaces it.
  if (auto base = expansion.base_values()) read_run(Reader(name, dir, std::move(*base)), caches);

  const Reader first(name, dir, expansion.first());
  for (std::size_t index = 0; index < expansion.points(); ++index) {
    GridPoint gp;
    gp.index = static_cast<int>(index);
    auto values = expansion.point(index, gp.coordinates);
    gp.settings = index == 0 ? read_run(first, caches) : read_run(Reader(first, std::move(values)), caches);
    e.grid.push_back(std::move(gp));
  }
  config::read_experiment_sections(first, e);
  e.measures = table_measures(e);
  // Every name the outputs will contain is a different name (docs/config.md#controller-names):
  // refused here, before anything runs, so that run, run --shard and validate refuse alike.
  if (const auto clash = find_name_clash(make_layout(e))) {
    const std::string path = "controllers." + clash->controller;
    YAML::Node at = first.get(path);
    for (const auto& entry : first.get("controllers"))
      if (entry.first.IsScalar() && entry.first.Scalar() == clash->controller) at = entry.first;
    first.fail(path, at, "{}", clash->message);
  }
  config::Dump dump(first, expansion.axes());
  config::dump_sections(dump, e);
  e.resolved = std::move(dump.out);
  std::vector<std::vector<std::string>> canonical;
  e.inputs = {InputFile{"config", file, sha256_hex(text)}};
  e.identity = config::experiment_identity(e, &canonical, &e.inputs);
  // The robot presets the grid's points took values from: their values are in the resolved
  // config (and so in the identity), their files are inputs like any other.
  for (const GridPoint& g : e.grid) {
    const std::string& name = g.settings.robot_origins.preset;
    if (name == "none") continue;
    const fs::path file = config::load_preset(name).file;
    if (std::none_of(e.inputs.begin(), e.inputs.end(), [&](const InputFile& f) { return f.path == file; }))
      e.inputs.push_back(InputFile{"robot.preset", file, sha256_file(file)});
  }
  for (std::size_t i = 0; i < e.grid.size(); ++i)
    for (std::size_t k = 0; k < e.grid[i].coordinates.size(); ++k)
      e.grid[i].coordinates[k].canonical = canonical.at(i).at(k);
  return e;
}

RunSettings load_robot_options(const std::vector<RobotOption>& options) {
  Tree tree;
  tree.root = YAML::Node(YAML::NodeType::Map);
  for (const auto& o : options) {
    const std::string origin =
        o.option == "--set" ? fmt::format("--set {}={}", o.key, o.value) : fmt::format("{} {}", o.option, o.value);
    const auto parts = config::split_path(o.key);
    if (parts.size() < 2 || parts.front() != "robot" || (!config::find_key(o.key) && !config::named_entry_parent(o.key)))
      throw usage_error("{}: {} is not a key of the robot section{}", origin, o.key,
                        config::unknown_path_hint(o.key, false));
    YAML::Node value;
    try {
      value = YAML::Load(o.value);
    } catch (const YAML::Exception& ex) {
      throw usage_error("{}: not a valid YAML value: {}", origin, ex.msg);
    }
    // The maps on the way, made as needed (reset rebinds `at`; assigning would overwrite).
    YAML::Node at = tree.root;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      if (!at[parts[i]].IsMap()) at[parts[i]] = YAML::Node(YAML::NodeType::Map);
      at.reset(at[parts[i]]);
    }
    at[parts.back()] = value;
    tree.origin[o.key] = origin;
  }
  const Reader r("the command line", fs::current_path(), std::move(tree));
  config::Caches caches;
  RunSettings s;
  s.initial = default_initial_state();
  config::read_robot_section(r, caches, s);
  return s;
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
      "# \"# default\": not given, the default; \"# preset NAME\": not given, the robot preset's;\n"
      "# \"# from the URDF\": not given, read from robot.urdf; \"# swept\": a sweep axis (grid point 0\n"
      "# shown); \"# --set\": given on the command line\n",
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
