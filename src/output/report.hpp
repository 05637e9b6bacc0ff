// Results as CSV text. Formatting only: the numbers come from the runner, the files are
// written by the publish stage (atomically).
// The names of columns and files are built in output/names.hpp.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "experiment/results.hpp"
#include "experiment/simulate.hpp"
#include "output/names.hpp"

namespace uampc {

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

// The cells those files hold, before formatting: a label, a count, or a statistic (NaN or
// infinite when undefined, written as an empty cell). The CSV writers format these, and the
// Python module hands the same doubles over as numbers.
using TableCell = std::variant<std::string, long long, double>;
struct TableCells {
  std::vector<std::string> header;           // columns_of(output_names(t), table_csv)
  std::vector<std::vector<TableCell>> rows;  // one per grid point, header.size() cells each
};
TableCells table_cells(const Table& t);
// One cell as table.csv writes it: csv_cell, the count, or format_cell.
std::string format_table_cell(const TableCell& c);

// OUT/trials.csv: point, labels, trial, every controller's cost, every difference.
std::string trials_csv_header(const Table& t);
std::string format_trial_row(const Table& t, const TrialCosts& r);
// The cells of one trials.csv row, in its header's order.
std::vector<TableCell> trial_cells(const Table& t, const TrialCosts& r);

// Per-step CSV of one run (header names every column).
std::string format_steps_csv(const Trace& trace);
// The stem of the per-step file names of one trial (steps_file_name, human_steps_file_name).
std::string steps_file_stem(int point, int trial);

}  // namespace uampc
