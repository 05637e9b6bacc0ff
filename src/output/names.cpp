#include "output/names.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <utility>

#include <fmt/format.h>

namespace uampc {

namespace {

constexpr const char* kQuantileNames[] = {"median", "q25", "q75", "q05", "q95"};
constexpr const char* kIntervalNames[] = {"sd", "se", "ci95_lo", "ci95_hi"};
constexpr const char* kIntervalTexts[] = {"standard deviation", "standard error", "95% CI low end",
                                          "95% CI high end"};
constexpr const char* kTrialFields[] = {"tracking", "effort", "max_position_error", "rms_position_error",
                                        "rms_orientation_error", "limited_steps", "unreachable"};
constexpr const char* kTrialFieldTexts[] = {"tracking", "effort", "max_position_error", "rms_position_error",
                                            "rms_orientation_error", "limited steps", "unreachable flag"};

// The columns of a part or a measure per controller (mean and median with their intervals),
// and of its paired difference (the mean with its interval).
constexpr const char* kMeanMedianFields[] = {"mean", "ci95_lo", "ci95_hi", "median", "median_ci95_lo", "median_ci95_hi"};
constexpr const char* kMeanFields[] = {"mean", "ci95_lo", "ci95_hi"};

bool is_file(NameSpace s) { return s == NameSpace::steps_dir || s == NameSpace::out_dir; }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::vector<std::size_t> compared_controllers(const Table& t) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < t.controllers.size(); ++i)
    if (i != t.baseline) out.push_back(i);
  return out;
}

std::string_view name_space_text(NameSpace s) {
  switch (s) {
    case NameSpace::table_csv: return "table.csv";
    case NameSpace::trials_csv: return "trials.csv";
    case NameSpace::steps_dir: return "steps/";
    case NameSpace::out_dir: return "the output directory";
  }
  return {};
}

std::string diff_column(const Table& t, std::size_t other) {
  if (t.controllers.size() == 2) return "diff";
  return fmt::format("diff_{}", t.controllers[compared_controllers(t)[other]]);
}

std::string ratio_column(const Table& t, std::size_t other) {
  if (t.controllers.size() == 2) return "ratio";
  return fmt::format("ratio_{}", t.controllers[compared_controllers(t)[other]]);
}

std::string steps_file_name(std::string_view stem, std::string_view controller) {
  return fmt::format("{}_{}.csv", stem, controller);
}

std::string human_steps_file_name(std::string_view stem) { return fmt::format("{}_human.csv", stem); }

bool is_steps_file_name(std::string_view name) {
  // point<digits>_trial<digits>_<name>.csv, <name> a letter then letters, digits or '_'
  // (the human's file is named like a controller's: "human").
  const auto digits = [&name](std::string_view prefix) {
    if (name.substr(0, prefix.size()) != prefix) return false;
    name.remove_prefix(prefix.size());
    std::size_t n = 0;
    while (n < name.size() && std::isdigit(static_cast<unsigned char>(name[n]))) ++n;
    name.remove_prefix(n);
    return n > 0;
  };
  if (!digits("point") || !digits("_trial") || name.size() < 6 || name[0] != '_' ||
      name.substr(name.size() - 4) != ".csv")
    return false;
  const std::string_view controller = name.substr(1, name.size() - 5);
  if (!std::isalpha(static_cast<unsigned char>(controller[0]))) return false;
  return std::all_of(controller.begin(), controller.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

std::vector<OutputName> output_names(const Table& t) {
  std::vector<OutputName> out;
  const auto cmp = compared_controllers(t);
  const std::size_t m = cmp.size();
  const std::string base = t.controllers.empty() ? std::string() : t.controllers[t.baseline];
  auto add = [&out](NameSpace where, std::string name, const std::string& owner, std::string what, bool own = false) {
    out.push_back({where, std::move(name), owner, std::move(what), own});
  };
  auto of = [](const std::string& c) { return fmt::format("controller {}", c); };
  auto other = [&](std::size_t j) -> const std::string& { return t.controllers[cmp[j]]; };
  auto pair = [&](std::size_t j) { return fmt::format("the paired difference {} - {}", base, other(j)); };
  auto labels = [&](NameSpace where) {
    for (const auto& l : t.label_header) add(where, l, "", fmt::format("the label column {}", l));
  };

  // table.csv
  {
    const NameSpace T = NameSpace::table_csv;
    labels(T);
    add(T, "trials", "", "the number of trials");
    for (const auto& c : t.controllers) add(T, c, c, fmt::format("the mean cost of {}", of(c)), true);
    for (std::size_t j = 0; j < m; ++j) {
      add(T, ratio_column(t, j), other(j), fmt::format("the ratio of the mean costs {} / {}", base, other(j)));
      add(T, diff_column(t, j), other(j), fmt::format("the mean of {}", pair(j)));
    }
    for (const auto& c : t.controllers)
      for (std::size_t f = 0; f < std::size(kIntervalNames); ++f)
        add(T, fmt::format("{}_{}", c, kIntervalNames[f]), c,
            fmt::format("the {} of the cost of {}", kIntervalTexts[f], of(c)));
    for (std::size_t j = 0; j < m; ++j)
      for (std::size_t f = 0; f < std::size(kIntervalNames); ++f)
        add(T, fmt::format("{}_{}", diff_column(t, j), kIntervalNames[f]), other(j),
            fmt::format("the {} of {}", kIntervalTexts[f], pair(j)));
    for (std::size_t j = 0; j < m; ++j)
      add(T, other(j) + "_win_fraction", other(j), fmt::format("the win fraction of {}", of(other(j))));
    for (const auto& c : t.controllers)
      for (const char* q : kQuantileNames)
        add(T, fmt::format("{}_{}", c, q), c, fmt::format("the {} of the cost of {}", q, of(c)));
    for (std::size_t j = 0; j < m; ++j)
      add(T, diff_column(t, j) + "_median", other(j), fmt::format("the median of {}", pair(j)));
    for (const auto& c : t.controllers) {
      add(T, c + "_limited_steps", c, fmt::format("the mean limited steps of {}", of(c)));
      add(T, c + "_unreachable_fraction", c, fmt::format("the unreachable fraction of {}", of(c)));
    }
    // The parts of the cost (TrialOutcome), after every cost column so those keep their places.
    for (const auto& c : t.controllers)
      for (const char* p : kPartNames)
        for (const char* f : kMeanMedianFields)
          add(T, fmt::format("{}_{}_{}", c, p, f), c, fmt::format("the {} of the {} of {}", f, p, of(c)));
    for (std::size_t j = 0; j < m; ++j)
      for (Part p : kDiffParts) {
        const char* part = kPartNames[static_cast<std::size_t>(p)];
        for (const char* f : kMeanFields)
          add(T, fmt::format("{}_{}_{}", diff_column(t, j), part, f), other(j),
              fmt::format("the {} of the paired {} difference {} - {}", f, part, base, other(j)));
      }
    // The plants' per-trial measures (Table::measures), after everything else.
    for (const auto& c : t.controllers)
      for (const auto& k : t.measures)
        for (const char* f : kMeanMedianFields)
          add(T, fmt::format("{}_{}_{}", c, k, f), c, fmt::format("the {} of the {} of {}", f, k, of(c)));
    for (std::size_t j = 0; j < m; ++j)
      for (const auto& k : t.measures) {
        for (const char* f : kMeanFields)
          add(T, fmt::format("{}_{}_{}", diff_column(t, j), k, f), other(j),
              fmt::format("the {} of the paired {} difference {} - {}", f, k, base, other(j)));
        add(T, fmt::format("{}_{}_lower_fraction", other(j), k), other(j),
            fmt::format("the fraction of trials in which the {} of {} is below {}'s", k, of(other(j)), base));
      }
  }

  // trials.csv
  {
    const NameSpace R = NameSpace::trials_csv;
    add(R, "point", "", "the grid point index");
    labels(R);
    add(R, "trial", "", "the trial index");
    for (const auto& c : t.controllers) add(R, c, c, fmt::format("the cost of {}", of(c)), true);
    for (std::size_t j = 0; j < m; ++j) add(R, diff_column(t, j), other(j), pair(j));
    for (const auto& c : t.controllers)
      for (std::size_t f = 0; f < std::size(kTrialFields); ++f)
        add(R, fmt::format("{}_{}", c, kTrialFields[f]), c, fmt::format("the {} of {}", kTrialFieldTexts[f], of(c)));
    for (const auto& c : t.controllers)
      for (const auto& k : t.measures) add(R, fmt::format("{}_{}", c, k), c, fmt::format("the {} of {}", k, of(c)));
  }

  // OUT/steps: one file per controller and the human's, per trial.
  for (const auto& c : t.controllers)
    add(NameSpace::steps_dir, steps_file_name(kStepsStemPattern, c), c, fmt::format("the per-step trace of {}", of(c)),
        true);
  add(NameSpace::steps_dir, human_steps_file_name(kStepsStemPattern), "", "the human's offsets file");

  // OUT itself: fixed names, none built from a controller's.
  for (const auto f : kOutputFiles) add(NameSpace::out_dir, std::string(f), "", fmt::format("the output file {}", f));
  for (const char* d : {"steps", "shards"}) add(NameSpace::out_dir, d, "", fmt::format("the output file {}", d));
  return out;
}

std::vector<std::string> columns_of(const std::vector<OutputName>& names, NameSpace where) {
  std::vector<std::string> out;
  for (const auto& n : names)
    if (n.where == where) out.push_back(n.name);
  return out;
}

std::optional<NameClash> find_name_clash(const Table& layout) {
  const auto names = output_names(layout);
  // File names are compared as a file system that ignores case does (macOS, Windows).
  std::map<std::pair<NameSpace, std::string>, const OutputName*> seen;
  for (const auto& n : names) {
    const auto [it, fresh] = seen.emplace(std::pair(n.where, is_file(n.where) ? lower(n.name) : n.name), &n);
    if (fresh) continue;
    const OutputName& a = *it->second;
    // The one to rename: the controller whose own name is the name both give (x_sd beside
    // x, diff_x beside x, human beside the human's file), else the longer name.
    const bool blame_first = n.controller.empty() || (!a.controller.empty() && !n.own &&
                                                       (a.own || a.controller.size() > n.controller.size()));
    const OutputName& blamed = blame_first ? a : n;
    const OutputName& other = blame_first ? n : a;
    const bool file = is_file(n.where);
    const std::string dir = n.where == NameSpace::steps_dir ? "steps/" : "";
    NameClash c;
    c.controller = blamed.controller;
    c.message = fmt::format(
        "controllers.{}: the name gives the {} {}{}{} ({}), which is also {}{}; choose another name (the names a "
        "controller cannot take: docs/config.md#controller-names)",
        blamed.controller, file ? "file" : "column", dir, blamed.name,
        file ? std::string() : fmt::format(" in {}", name_space_text(n.where)), blamed.what, other.what,
        other.name == blamed.name ? std::string()
                                  : fmt::format(" ({}{}) on a file system that ignores case", dir, other.name));
    return c;
  }
  return std::nullopt;
}

}  // namespace uampc
