#include "output/resume.hpp"

#include <algorithm>
#include <ostream>
#include <system_error>

#include <fmt/format.h>

#include "error.hpp"
#include "output/names.hpp"
#include "output/output.hpp"
#include "output/report.hpp"
#include "output/shard.hpp"
#include "uampc/version.hpp"

namespace uampc {

namespace {

constexpr const char* kHeaderFile = "experiment.txt";

std::string this_build() { return fmt::format("uampc {} ({})", kVersion, kGitRevision); }

std::size_t count_entries(const std::filesystem::path& dir) {
  std::error_code ec;
  std::size_t n = 0;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
    if (it->path().filename().string().rfind("job-", 0) == 0) ++n;
  return n;
}

}  // namespace

JobPieces::JobPieces(std::filesystem::path dir, const Experiment& e, bool resume, std::ostream& notes)
    : dir_(std::move(dir)), e_(e), layout_(make_layout(e)), jobs_(expand_jobs(e)), done_(jobs_.size(), false) {
  std::error_code ec;
  const bool exists = std::filesystem::is_directory(dir_, ec);
  remove_stale_temporaries(dir_);
  const PiecesHeader here{e.identity, jobs_.size(), this_build()};
  if (resume && exists && std::filesystem::exists(dir_ / kHeaderFile)) {
    PiecesHeader before;
    try {
      before = parse_pieces_header(dir_ / kHeaderFile);
    } catch (const Error& err) {
      throw usage_error("--resume: the record of the interrupted run is damaged ({}); run without --resume to "
                        "start afresh",
                        err.what());
    }
    if (before.build != here.build)
      throw usage_error("--resume: the finished jobs in {} were computed by {}, this is {}; their results could "
                        "differ: run without --resume to start afresh",
                        dir_.string(), before.build, here.build);
    if (before.identity.fingerprint != here.identity.fingerprint || before.total_jobs != here.total_jobs) {
      const auto keys = here.identity.differences(before.identity);
      throw usage_error("--resume: the interrupted run kept in {} is of another experiment{}; resume it with the "
                        "config and --set it ran with, or run without --resume to start afresh (which discards "
                        "its {} finished jobs)",
                        dir_.string(),
                        keys.empty() ? std::string() : fmt::format(" (they differ in {})", fmt::join(keys, ", ")),
                        count_entries(dir_));
    }
    std::size_t dropped = 0;
    for (std::size_t j = 0; j < jobs_.size(); ++j) {
      std::string problem;
      done_[j] = load(j, problem);
      if (problem.empty()) continue;
      // The first few are named; a kill in the middle of publishing can drop them all.
      if (++dropped <= 3)
        notes << fmt::format("uampc: --resume: dropping the piece {} ({}); its job runs again\n",
                             piece_file(j).string(), problem);
    }
    if (dropped > 3) notes << fmt::format("uampc: --resume: {} more pieces dropped\n", dropped - 3);
    resumed_ = count();
    notes << fmt::format("uampc: resuming: {} of {} jobs were finished before and are kept\n", resumed_,
                         jobs_.size());
    return;
  }
  if (resume)
    notes << fmt::format("uampc: --resume: no interrupted run of this output directory to continue; running "
                         "from the start\n");
  else if (const std::size_t left = exists ? count_entries(dir_) : 0; left > 0)
    notes << fmt::format("uampc: discarding the {} finished jobs an interrupted run left in {} (--resume would "
                         "have continued from them)\n",
                         left, dir_.string());
  ec.clear();
  if (exists) std::filesystem::remove_all(dir_, ec);
  if (ec) throw run_error("cannot remove {}: {}", dir_.string(), ec.message());
  write_file_atomic(dir_ / kHeaderFile, format_pieces_header(here));
}

std::filesystem::path JobPieces::piece_file(std::size_t job) const {
  return dir_ / fmt::format("job-{:06}.txt", job);
}

std::size_t JobPieces::count() const { return static_cast<std::size_t>(std::count(done_.begin(), done_.end(), true)); }

bool JobPieces::load(std::size_t job, std::string& problem) {
  const auto file = piece_file(job);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return false;
  const Job& want = jobs_[job];
  try {
    const JobPiece p = parse_piece_file(file, e_.grid.size(), layout_.controllers.size(), layout_.baseline,
                                        layout_.measures.size());
    if (p.fingerprint != e_.identity.fingerprint || p.job != job || p.total_jobs != jobs_.size())
      problem = "it belongs to another job or experiment";
    else if (p.block.point != want.point || p.block.stats.trials() != want.trials)
      problem = fmt::format("it holds {} trials of point {}, the job is {} trials of point {}",
                            p.block.stats.trials(), p.block.point, want.trials, want.point);
    else if (p.has_trials != e_.output.trials)
      problem = "its trial rows do not match output.trials";
    else if (e_.output.per_step)
      for (int t = want.first_trial; t < want.first_trial + want.trials && problem.empty(); ++t) {
        const std::string stem = steps_file_stem(want.point, t);
        std::vector<std::string> names{human_steps_file_name(stem)};
        for (const auto& c : layout_.controllers) names.push_back(steps_file_name(stem, c));
        for (const auto& n : names)
          if (!std::filesystem::exists(steps_dir() / n, ec)) {
            problem = fmt::format("its per-step file steps/{} is missing", n);
            break;
          }
      }
  } catch (const Error& err) {
    problem = err.what();
  }
  if (problem.empty()) return true;
  std::filesystem::remove(file, ec);
  return false;
}

void JobPieces::keep(std::size_t job, const JobBlock& block, const std::string& trial_rows) {
  JobPiece p{e_.identity.fingerprint, job, jobs_.size(), block, e_.output.trials, trial_rows};
  write_file_atomic(piece_file(job), format_piece(p));
  done_[job] = true;
}

Table JobPieces::assemble(const std::filesystem::path& into) const {
  Table table = make_table(e_);
  std::optional<AtomicFile> trials;
  if (e_.output.trials) {
    trials.emplace(into / "trials.csv");
    trials->stream() << trials_csv_header(table);
  }
  for (std::size_t j = 0; j < jobs_.size(); ++j) {
    if (!done_[j]) throw std::logic_error(fmt::format("JobPieces::assemble: job {} is not finished", j));
    JobPiece p;
    try {
      p = parse_piece_file(piece_file(j), e_.grid.size(), table.controllers.size(), table.baseline,
                           table.measures.size());
    } catch (const Error& err) {
      throw run_error("cannot read back the result of job {}: {}", j, err.what());
    }
    table.rows[static_cast<std::size_t>(p.block.point)].stats.merge(p.block.stats);
    if (trials) trials->stream() << p.trial_rows;
  }
  if (trials) trials->commit();
  return table;
}

void JobPieces::remove() {
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

void PieceSink::trials(std::span<const TrialCosts> rows) {
  for (const auto& r : rows) rows_ += format_trial_row(table_, r);
}

void PieceSink::finished(std::size_t job, int point, const PointStats& stats) {
  pieces_.keep(job, JobBlock{point, stats}, rows_);
  rows_.clear();
}

}  // namespace uampc
