// Results as CSV text. Formatting only: the numbers come from the runner, the files are
// written by the publish stage (atomically).
//
// Column names for N controllers (docs/outputs.md): each controller's columns carry its
// name (`bhu`, `bhu_sd`, `bhu_median`, ...); the paired columns of a non-baseline
// controller c are `ratio_c` (baseline / c), `diff_c` (baseline - c, per trial),
// `diff_c_sd`, ..., `diff_c_median` and `c_win_fraction`. When only one controller is
// compared with the baseline the suffix is dropped (`ratio`, `diff`, `diff_sd`, ...), which
// gives exactly the columns of the default pair bhu / nbhu.
#pragma once

#include <string>
#include <vector>

#include "experiment/results.hpp"
#include "experiment/simulate.hpp"

namespace uampc {

// The name stem of the paired columns of `other` (an index into stats.others): "diff" or
// "diff_<name>"; and "ratio" or "ratio_<name>".
std::string diff_column(const Table& t, std::size_t other);
std::string ratio_column(const Table& t, std::size_t other);

// One CSV cell as RFC 4180 writes it: quoted, quotes doubled, when it holds a comma, a
// quote or a line break (labels: list-valued sweep axes, trajectory names).
std::string csv_cell(const std::string& c);
// A label as the console and Markdown tables show it, on one line: a line break, carriage
// return or tab as \n, \r, \t, any other control character as \xHH, and (markdown) '|'
// as '\|'. The CSV files keep the label as written (csv_cell).
std::string display_label(const std::string& label, bool markdown = false);

// OUT/table.csv: labels, trials; per controller its mean; per compared controller the
// ratio and mean difference; per controller sd, se and 95% CI; the same for each
// difference; win fractions; then (appended) per controller median, quartiles and the 5% and
// 95% quantiles, and per compared controller the median difference; then per controller each
// part of the cost (Part) with its mean and median and their 95% CIs, and per compared
// controller the paired tracking and effort differences with their 95% CIs.
std::string format_table_csv(const Table& t);

// OUT/trials.csv: point, labels, trial, every controller's cost, every difference.
std::string trials_csv_header(const Table& t);
std::string format_trial_row(const Table& t, const TrialCosts& r);

// Per-step CSV of one run (header names every column).
std::string format_steps_csv(const Trace& trace);
// OUT/steps/<stem>_<controller>.csv and <stem>_human.csv for one trial.
std::string steps_file_stem(int point, int trial);

}  // namespace uampc
