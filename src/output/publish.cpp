#include "output/publish.hpp"

#include <fstream>
#include <ostream>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "error.hpp"
#include "output/compare.hpp"
#include "output/output.hpp"
#include "plants/plant.hpp"
#include "uampc/version.hpp"

namespace uampc {

namespace {

// How trial k draws its human, by the resolved config's human.draws.
std::string seed_rule(const std::string& resolved) {
  bool independent = false;
  try {
    const YAML::Node root = YAML::Load(resolved);
    if (root.IsMap())
      if (const YAML::Node human = root["human"]; human && human.IsMap())
        if (const YAML::Node draws = human["draws"]; draws && draws.IsScalar())
          independent = draws.Scalar() == "independent";
  } catch (const YAML::Exception&) {
    // Not the resolved YAML of an experiment (a test's stand-in): the default rule.
  }
  return independent ? "trial k of a grid point draws its human from derive_seed(seed, k, digest of the values of the "
                       "point's labels), its own at every grid point"
                     : "trial k draws its human from derive_seed(seed, k), the same for every grid point";
}

}  // namespace

std::string format_manifest(const Table& table, const RunInfo& info, const std::vector<FileDigest>& outputs) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << std::string(kManifestFormat);
  y << YAML::Key << "uampc" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "version" << YAML::Value << kVersion;
  y << YAML::Key << "git_revision" << YAML::Value << kGitRevision;
  y << YAML::EndMap;
  y << YAML::Key << "command" << YAML::Value << info.command;
  if (!info.argv.empty()) y << YAML::Key << "argv" << YAML::Value << YAML::Flow << info.argv;
  y << YAML::Key << "config" << YAML::Value << info.config_file;
  if (!info.output_directory.empty()) y << YAML::Key << "output_directory" << YAML::Value << info.output_directory;
  y << YAML::Key << "seed" << YAML::Value << info.seed;
  y << YAML::Key << "seed_rule" << YAML::Value << seed_rule(info.resolved);
  y << YAML::Key << "grid_points" << YAML::Value << table.rows.size();
  y << YAML::Key << "controllers" << YAML::Value << YAML::Flow << table.controllers;
  y << YAML::Key << "baseline" << YAML::Value << table.controllers[table.baseline];
  if (info.threads > 0) y << YAML::Key << "threads" << YAML::Value << info.threads;
  if (!info.shards.empty()) y << YAML::Key << "shards" << YAML::Value << info.shards;
  if (!info.resumed.empty()) y << YAML::Key << "resumed" << YAML::Value << info.resumed;
  y << YAML::Key << "wall_seconds" << YAML::Value << fmt::format("{:.3f}", info.wall_seconds);
  if (!info.reference.empty()) y << YAML::Key << "reference" << YAML::Value << info.reference;
  // Where, when and by what build it ran (the keys that differ between identical runs are
  // listed in docs/outputs.md).
  if (!info.started.empty()) y << YAML::Key << "started" << YAML::Value << info.started;
  if (!info.finished.empty()) y << YAML::Key << "finished" << YAML::Value << info.finished;
  y << YAML::Key << "host" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "name" << YAML::Value << host_name();
  y << YAML::Key << "os" << YAML::Value << os_description();
  y << YAML::EndMap;
  const BuildDescription& build = build_description();
  y << YAML::Key << "build" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "compiler" << YAML::Value << build.compiler;
  y << YAML::Key << "build_type" << YAML::Value << build.build_type;
  y << YAML::Key << "libraries" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, version] : build.libraries) y << YAML::Key << name << YAML::Value << version;
  y << YAML::EndMap << YAML::EndMap;
  if (!info.shard_runs.empty()) {
    y << YAML::Key << "shard_runs" << YAML::Value << YAML::BeginSeq;
    for (const auto& [shard, place] : info.shard_runs)
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "shard" << YAML::Value << shard << YAML::Key << "host"
        << YAML::Value << place.host << YAML::Key << "os" << YAML::Value << place.os << YAML::Key << "started"
        << YAML::Value << place.started << YAML::Key << "finished" << YAML::Value << place.finished << YAML::EndMap;
    y << YAML::EndSeq;
  }
  y << YAML::Key << "inputs" << YAML::Value << YAML::BeginSeq;
  for (const InputFile& f : info.inputs)
    y << YAML::Flow << YAML::BeginMap << YAML::Key << "role" << YAML::Value << f.role << YAML::Key << "path"
      << YAML::Value << f.path.string() << YAML::Key << "sha256" << YAML::Value << f.sha256 << YAML::EndMap;
  y << YAML::EndSeq;
  y << YAML::Key << "resolved_config" << YAML::Value << YAML::Literal << info.resolved;
  // Last, since a large run lists every per-step file: what `uampc verify` checks.
  y << YAML::Key << "outputs" << YAML::Value << YAML::BeginMap;
  for (const FileDigest& d : outputs) y << YAML::Key << d.name << YAML::Value << d.sha256;
  y << YAML::EndMap;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

namespace {

std::string trial_rows_of(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw run_error("{}: cannot read the trial rows back for the comparison", file.string());
  return text.str();
}

}  // namespace

void publish(OutputDirectory& unit, const Table& table, const RunInfo& info, std::ostream& console,
             const std::optional<std::string>& trials_csv) {
  // Build every text first, then write: a failure in one never leaves the others stale.
  const std::string table_csv = format_table_csv(table);
  std::optional<Comparison> comparison;
  if (!info.reference.empty()) {
    comparison = compare_with_reference(table, read_reference_table(info.reference));
    // The one-draw checks need the trial rows: merge hands them over, a run has streamed
    // them into the staging directory (output.trials: true).
    std::optional<std::string> rows = trials_csv;
    if (!rows && std::filesystem::exists(unit.dir() / "trials.csv")) rows = trial_rows_of(unit.dir() / "trials.csv");
    if (rows) add_one_draw_figures(*comparison, read_trial_pairs(table, *comparison, *rows));
  }

  const std::filesystem::path& dir = unit.dir();
  if (trials_csv) write_file_atomic(dir / "trials.csv", *trials_csv);
  write_file_atomic(dir / "table.csv", table_csv);
  if (comparison) {
    write_file_atomic(dir / "comparison.csv", format_comparison_csv(*comparison));
    write_file_atomic(dir / "comparison.md", format_comparison_md(*comparison));
    write_file_atomic(dir / "comparison_figures.csv", format_figures_csv(*comparison));
  }
  // The manifest last, with the digests of every other file the outputs will hold.
  std::vector<std::pair<std::string, std::filesystem::path>> files = unit.files_to_publish();
  std::erase_if(files, [](const auto& f) { return f.first == "manifest.yaml"; });
  RunInfo done = info;
  if (done.finished.empty()) done.finished = utc_now();
  write_file_atomic(dir / "manifest.yaml", format_manifest(table, done, digest_files(std::move(files), info.threads)));
  unit.publish();

  if (comparison) {
    console << format_comparison_md(*comparison);
  } else {
    console << format_summary(table);
  }
  console << fmt::format("\nwrote {} ({} grid points) in {:.2f} s\n", (unit.target() / "table.csv").string(),
                         table.rows.size(), info.wall_seconds);
}

OutputEstimate estimate_outputs(const Experiment& e, std::optional<JobRange> range, bool sharded) {
  OutputEstimate est;
  const auto jobs = expand_jobs(e);
  const JobRange r = range ? *range : JobRange{0, jobs.size()};
  const double controllers = static_cast<double>(e.controller_names.size());
  double measure_cells = 0;  // trials x the measures of each trial's plant
  for (std::size_t j = r.begin; j < r.end && j < jobs.size(); ++j) {
    const double trials = jobs[j].trials;
    const RunSettings& rs = e.grid[static_cast<std::size_t>(jobs[j].point)].settings;
    const double steps = rs.simulation.steps;
    est.trials += trials;
    est.closed_loop_steps += trials * controllers * steps;
    est.physics_steps += trials * controllers * steps * plant_physics_steps(rs.robot, rs.simulation.tau);
    if (e.output.per_step) {
      const double step_bytes = kStepFileBytesPerStep + kColumnBytes * static_cast<double>(plant_step_columns(rs.robot));
      est.files += trials * (controllers + 1);
      est.bytes += trials * (steps + 1) * (controllers * step_bytes + kHumanStepFileBytesPerStep);
    }
    if (e.output.trials) measure_cells += trials * static_cast<double>(plant_measures(rs.robot).size());
  }
  if (e.output.trials) est.bytes += est.trials * 40 * (2 * controllers + 4) + measure_cells * controllers * kColumnBytes;
  est.files += sharded ? 1 : (2 + (e.output.trials ? 1 : 0) + (e.output.reference ? 2 : 0));
  return est;
}

void check_output_limits(const OutputEstimate& est) {
  std::string over;
  if (est.files > kMaxOutputFiles) over += fmt::format("; more than {:.0f} files", kMaxOutputFiles);
  if (est.bytes > kMaxOutputBytes) over += fmt::format("; more than {:.0f} GB", kMaxOutputBytes / 1e9);
  if (est.closed_loop_steps > kMaxClosedLoopSteps)
    over += fmt::format("; more than {:.0e} closed-loop steps", kMaxClosedLoopSteps);
  if (est.physics_steps > kMaxPhysicsSteps)
    over += fmt::format("; more than {:.0e} physics steps (a coarser robot.mujoco.timestep takes fewer)", kMaxPhysicsSteps);
  if (over.empty()) return;
  const std::string physics =
      est.physics_steps > 0 ? fmt::format(" and {:.0f} physics steps", est.physics_steps) : std::string();
  throw usage_error("the run would compute {:.0f} closed-loop steps{} ({:.0f} trials) and write {:.0f} files of "
                    "about {:.3g} GB{}; reduce trials, the grid or output.per_step, or pass --force "
                    "(limits: docs/outputs.md)",
                    est.closed_loop_steps, physics, est.trials, est.files, est.bytes / 1e9, over);
}

FileSink::FileSink(const std::filesystem::path& dir, const Table& table, bool trials, bool steps) : table_(table) {
  if (trials) {
    trials_file_.emplace(dir / "trials.csv");
    trials_file_->stream() << trials_csv_header(table);
  }
  if (steps) steps_dir_ = dir / "steps";
}

void FileSink::trials(std::span<const TrialCosts> rows) {
  if (!trials_file_) return;
  for (const auto& r : rows) trials_file_->stream() << format_trial_row(table_, r);
}

void FileSink::traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) {
  if (steps_dir_.empty()) return;
  // The human of the run too, in the replay format, so that it can be replayed.
  const std::string stem = steps_file_stem(point, trial);
  for (const auto& t : traces) write_file_atomic(steps_dir_ / steps_file_name(stem, *t.name), format_steps_csv(*t.steps));
  write_file_atomic(steps_dir_ / human_steps_file_name(stem), format_human_path(human));
}

void FileSink::commit() {
  if (trials_file_) trials_file_->commit();
}

void ShardSink::trials(std::span<const TrialCosts> rows) {
  for (const auto& r : rows) rows_ += format_trial_row(table_, r);
}

}  // namespace uampc
