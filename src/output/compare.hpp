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
  double bhu = 0.0, nbhu = 0.0;
  double gap_ci_lo = 0.0, gap_ci_hi = 0.0;  // of the gap nbhu - bhu (NaN for one trial)
  std::int64_t trials = 0;
  std::optional<ReferenceRow> paper;
};

struct Verdict {
  std::string claim;
  std::string ours;
  std::string paper;
  bool holds_ours = false;
  bool holds_paper = false;
};

// Our `bhu` / `nbhu` fields hold the controller compared with the paper's BHU column and
// the baseline (compared with its N-BHU column), whatever their names.
struct Comparison {
  std::string controller, baseline;  // names of the two controllers compared
  std::vector<ComparisonRow> rows;
  std::vector<Verdict> verdicts;
};

Comparison compare_with_reference(const Table& table, const std::vector<ReferenceRow>& reference);
std::string format_comparison_csv(const Comparison& c);
std::string format_comparison_md(const Comparison& c);
// A plain-text summary of a table (when there is nothing to compare with).
std::string format_summary(const Table& table);

}  // namespace uampc
