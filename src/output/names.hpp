// Every name the outputs of an experiment contain, built in one place: the columns of
// table.csv and trials.csv, the per-step file names, and the fixed files of the output
// directory. The header writers take their columns from here, and a layout whose names
// collide (a controller named `human`, `trials`, `diff`, or `x_sd` beside a controller `x`)
// is refused before anything runs, naming the controller and what it collides with.
//
// Column names for N controllers (docs/outputs.md): each controller's columns carry its
// name (`bhu`, `bhu_sd`, `bhu_median`, ...); the paired columns of a non-baseline
// controller c are `ratio_c` (baseline / c), `diff_c` (baseline - c, per trial),
// `diff_c_sd`, ..., `diff_c_median` and `c_win_fraction`. When only one controller is
// compared with the baseline the suffix is dropped (`ratio`, `diff`, `diff_sd`, ...), which
// gives exactly the columns of the default pair bhu / nbhu.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "experiment/results.hpp"

namespace uampc {

// Where a name is: a column of table.csv or trials.csv, a file of OUT/steps, or a file of
// OUT itself.
enum class NameSpace { table_csv, trials_csv, steps_dir, out_dir };
std::string_view name_space_text(NameSpace s);

struct OutputName {
  NameSpace where;
  std::string name;        // the column, or the file name (per-step files: with kStepsStemPattern)
  std::string controller;  // the controller whose name built it, or empty (a label, a fixed name)
  std::string what;        // what it holds, for messages: "the mean cost of controller bhu"
  bool own = false;        // the controller's name itself: its cost column or its per-step file
};

// The non-baseline controllers in file order (what PointStats::others holds): the order of
// the paired columns, in the header and in every row.
std::vector<std::size_t> compared_controllers(const Table& t);
// The parts whose paired difference has columns: the two that add up to the cost.
inline constexpr Part kDiffParts[] = {Part::tracking, Part::effort};

// The stem of every per-step file name, as output_names shows it; a run writes
// steps_file_stem(point, trial) in its place.
inline constexpr std::string_view kStepsStemPattern = "pointPPP_trialTTTTT";

// Every name the outputs of `layout` (its label_header, controllers and baseline; rows are
// not read) can contain, whether or not output.trials and output.per_step ask for those
// files, each file's names in file order (the headers are these names, in this order).
std::vector<OutputName> output_names(const Table& layout);

// The header of one file: the names output_names gives for it, in order.
std::vector<std::string> columns_of(const std::vector<OutputName>& names, NameSpace where);

// The name stem of the paired columns of `other` (an index into stats.others): "diff" or
// "diff_<name>"; and "ratio" or "ratio_<name>".
std::string diff_column(const Table& t, std::size_t other);
std::string ratio_column(const Table& t, std::size_t other);

// OUT/steps/<stem>_<controller>.csv and <stem>_human.csv.
std::string steps_file_name(std::string_view stem, std::string_view controller);
std::string human_steps_file_name(std::string_view stem);
// True for a name of either form, for any grid point, trial and controller name.
bool is_steps_file_name(std::string_view name);

// The files of OUT itself, none built from a controller's name (beside them: steps/, and
// shards/ of `run --shard`).
inline constexpr std::string_view kOutputFiles[] = {"table.csv",      "trials.csv",    "manifest.yaml",
                                                    "comparison.csv", "comparison.md", "comparison_figures.csv"};

// Two names of `layout` that are the same (file names also when they differ only in case,
// as they are on a file system that ignores case): the controller to rename and why.
struct NameClash {
  std::string controller;  // the controller to rename (only controller names can make two names the same)
  std::string message;     // "controllers.NAME: the name gives ..., which is also ...; choose another name"
};
std::optional<NameClash> find_name_clash(const Table& layout);

}  // namespace uampc
