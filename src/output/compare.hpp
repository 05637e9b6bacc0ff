// Our table beside a published one (the paper's Table I), row by row, and a verdict on
// each of the paper's claims.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "experiment/results.hpp"
#include "output/report.hpp"

namespace uampc {

struct ReferenceRow {
  std::string trajectory;
  double Q = 0.0, q = 0.0, bhu = 0.0, nbhu = 0.0;
};
// CSV with header trajectory,Q,q,bhu,nbhu. Throws a usage Error naming file and line.
std::vector<ReferenceRow> read_reference_table(const std::filesystem::path& file);

struct ComparisonRow {
  std::string trajectory;
  std::string Q, q;
  double Qv = 0.0, qv = 0.0;  // numeric values, NaN when not scalar
  double bhu = 0.0, nbhu = 0.0;            // per-point means
  double bhu_median = 0.0, nbhu_median = 0.0;  // per-point medians (the mean of one trial)
  double gap_ci_lo = 0.0, gap_ci_hi = 0.0;  // of the gap nbhu - bhu (NaN for one trial)
  // The two parts of the total cost, sum e'Qe and sum u'Ru, as per-point means and medians,
  // and the 95% CI of their paired differences nbhu - bhu (NaN without outcomes).
  double bhu_tracking = 0.0, nbhu_tracking = 0.0, bhu_effort = 0.0, nbhu_effort = 0.0;
  double bhu_tracking_median = 0.0, nbhu_tracking_median = 0.0, bhu_effort_median = 0.0, nbhu_effort_median = 0.0;
  Interval tracking_gap_ci{0.0, 0.0}, effort_gap_ci{0.0, 0.0};
  std::int64_t trials = 0;
  std::optional<ReferenceRow> paper;
};

struct Verdict {
  std::string claim;
  std::string ours;
  std::string paper;
  bool holds_ours = false;
  bool holds_paper = false;
  bool paper_checkable = true;  // false: the published table cannot show it
};

// One summary figure of our table against the published one, computed from either the
// per-point medians or the per-point means (`statistic`). Figures:
//   E36, E_BHU, E_NBHU  root mean square of ln(ours / paper) over the matched costs (both
//                       controllers, BHU only, N-BHU only);
//   E18                 the same over the ratios N-BHU / BHU;
//   q_slope             least-squares slope of the total cost in q, per (controller,
//                       trajectory, Q) series, and per (controller, Q) pooled over the
//                       trajectories (one intercept per trajectory);
//   gap_by_q, gap_by_Q  the mean over rows of the gap N-BHU - BHU at each q / each Q;
//   gap_grows_with_q    per (trajectory, Q) series 1 when the gap rises strictly with q,
//                       else 0; pooled: the number of series in which it does;
//   claim_1 .. claim_N  the verdicts on the paper's claims, judged on the per-point means
//                       (as comparison.md) or medians: 1 when the claim holds, else 0.
// `n` is the number of values (rows, series) behind the figure; a figure without paper
// values has paper = NaN.
struct Figure {
  std::string statistic;  // median | mean
  std::string figure;
  std::string controller;           // bhu | nbhu, or empty
  std::string trajectory, Q, q;     // the group; empty where pooled
  double ours = 0.0, paper = 0.0;
  int n = 0;
};

// Our `bhu` / `nbhu` fields hold the controller compared with the paper's BHU column and
// the baseline (compared with its N-BHU column), whatever their names.
struct Comparison {
  std::string controller, baseline;  // names of the two controllers compared
  std::vector<ComparisonRow> rows;
  std::vector<Verdict> verdicts;
  std::vector<Figure> figures;  // the median figures, then the mean figures, then the one-draw figures
  // The one-draw checks (add_one_draw_figures): the trials behind them, and when there are
  // none, why (no trial rows, or fewer than kOneDrawMinTrials trials).
  int one_draw_trials = 0;
  std::string one_draw_note = "they need the trial rows (output.trials: true)";
};

// A usage Error when the table cannot be compared row by row with a published one: it
// sweeps another axis besides trajectory, Q and q with more than one value, so several
// rows would share the published row's labels and every figure would mix them.
void check_comparable(const Table& table);
Comparison compare_with_reference(const Table& table, const std::vector<ReferenceRow>& reference);
std::string format_comparison_csv(const Comparison& c);
std::string format_comparison_md(const Comparison& c);
// comparison_figures.csv: statistic,figure,controller,trajectory,Q,q,n,ours,paper
std::string format_figures_csv(const Comparison& c);
// The figure with that statistic, name and group, or nullptr.
const Figure* find_figure(const Comparison& c, const std::string& statistic, const std::string& figure,
                          const std::string& controller = "", const std::string& trajectory = "",
                          const std::string& Q = "", const std::string& q = "");
// ---- One draw -------------------------------------------------------------------------
// The paper's table is one realisation per grid point. Each trial index k of a run gives
// one such table (trial k of every grid point), and the one-draw figures place the paper's
// table among those one-trial tables. Statistic `one_draw` holds each figure, and
// `one_draw_ci95_lo` / `one_draw_ci95_hi` its 95% interval (Wilson's score interval of the
// binomial fraction behind it: trials are independent across the trial index). Figures:
//   cell_percentile     (controller bhu | nbhu; trajectory, Q, q) and ratio_percentile
//                       (trajectory, Q, q): 100 x the fraction of one-trial values below
//                       the paper's (ties count one half); paper = the paper's value;
//   cells_below_band, cells_above_band, cells_outside_band: the number of those cells
//                       whose percentile is below 0.5 / above 99.5 / either (outside the
//                       central 99% band); the interval: the cells whose percentile's
//                       interval lies wholly beyond the band, and those it reaches beyond;
//   claim_1 .. claim_4  the fraction of one-trial tables whose verdict on the claim is the
//                       paper's (paper = that verdict);
//   gap_rises_in_series_K  the fraction of one-trial tables in which the gap rises strictly
//                       with q in exactly K of the (trajectory, Q) series;
//   gap_rises_at_least_paper  the fraction in which it rises in at least as many series as
//                       in the paper's table (paper = that count);
//   gap_growth_percentile  the percentile of the paper's relative growth of the mean gap
//                       from the smallest to the largest q, (g_max - g_min) / |g_min|, among
//                       the one-trial tables' (paper = the paper's growth).
// Only grid points the paper holds count, and only trial indices present at all of them.
inline constexpr int kOneDrawMinTrials = 50;
struct TrialPair {
  int point = 0, trial = 0;
  double bhu = 0.0, nbhu = 0.0;  // the costs of the compared controller and of the baseline
};
// The compared controller's and the baseline's cost per trial from the text of trials.csv
// (the table's layout). Throws a run Error naming trials.csv on a malformed row.
std::vector<TrialPair> read_trial_pairs(const Table& table, const Comparison& c, const std::string& trials_csv);
void add_one_draw_figures(Comparison& c, const std::vector<TrialPair>& trials);

// A plain-text summary of a table (when there is nothing to compare with).
std::string format_summary(const Table& table);

}  // namespace uampc
