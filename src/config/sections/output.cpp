// output: where and what `uampc run` writes; and the sweep, as the dump shows it.
#include "config/sections/sections.hpp"

namespace uampc::config {

void read_output(const Reader& r, Experiment& e) {
  OutputSettings& o = e.output;
  const auto dir = r.path_at("output.directory");
  o.directory = dir ? *dir : (fs::current_path() / "out" / fs::path(r.file()).stem()).lexically_normal();
  o.reference = r.path_at("output.reference");
  if (o.reference) r.require_file("output.reference", r.get("output.reference"), "output.reference", *o.reference);
}

void dump_output(Dump& d, std::string_view key, const Experiment& e) {
  if (key == "output.directory") d.line("output.directory", yaml_string(e.output.directory.string()));
  if (key == "output.reference")
    d.line("output.reference", e.output.reference ? yaml_string(e.output.reference->string()) : "null");
}

void dump_sweep(Dump& d, std::string_view, const Experiment&) {
  const Reader& r = d.reader;
  if (!d.axes.empty()) {
    d.head("sweep");
    for (const auto& a : d.axes) {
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
      d.out += fmt::format("  {}: [{}]{}\n", a.key, values, a.origin.empty() ? "" : "  # --set");
    }
  }
}

void identify_output(Identity& id, std::string_view key, const Experiment& e, const RunSettings&) {
  // The published table decides the comparison files: its contents, wherever it lies.
  if (key == "output.reference") {
    if (e.output.reference) id.file(*e.output.reference);
    else id.text("null");
  }
}

void identify_sweep(Identity& id, std::string_view, const Experiment& e, const RunSettings&) {
  // The axes as written: their values label the rows of the table.
  id.integer(static_cast<long long>(e.axes.size()));
  for (const auto& a : e.axes) {
    id.text(a.key).integer(static_cast<long long>(a.values.size()));
    for (const auto& v : a.values) id.text(v);
  }
}

}  // namespace uampc::config
