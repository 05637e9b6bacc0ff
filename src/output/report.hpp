// Reduce results into tables and write them as CSV text. Formatting only: the numbers
// come from the runner, the files are written by the caller (atomically).
#pragma once

#include <string>
#include <vector>

#include "experiment/experiment.hpp"
#include "experiment/simulate.hpp"
#include "experiment/stats.hpp"

namespace uampc {

struct TableRow {
  std::vector<std::string> labels;  // trajectory, Q, q, then any other sweep axes
  PairedStats stats;
};

struct Table {
  std::vector<std::string> label_header;
  std::vector<TableRow> rows;  // one per grid point, in grid order
};

// The rows of an experiment's table with labels filled in and empty statistics.
Table make_table(const Experiment& e);
// Q as the scalar when it is a multiple of the identity, else its diagonal or full matrix.
std::string format_weight(const Mat6& Q);

// OUT/table.csv: labels, trials, bhu, nbhu (means), ratio = nbhu/bhu, diff = nbhu - bhu,
// then sd, standard error and 95% CI of bhu, nbhu and diff, and the BHU win fraction.
std::string format_table_csv(const Table& t);

std::string trials_csv_header(const Table& t);
std::string format_trial_row(const Table& t, int point, int trial, double bhu, double nbhu);

// Per-step CSV of one run (header names every column).
std::string format_steps_csv(const std::vector<StepRecord>& trace);

}  // namespace uampc
