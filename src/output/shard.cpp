#include "output/shard.hpp"

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "error.hpp"
#include "experiment/fingerprint.hpp"
#include "numbers.hpp"
#include "output/names.hpp"
#include "sha256.hpp"

namespace uampc {

namespace {

// The first line; the number is the format, raised whenever the content changes (3: the
// parts of the cost per controller and their paired differences; 4: the identity key by
// key, and output.per_step; 5: the plants' per-trial measures; 6: the files read by their
// SHA-256, where and when the shard ran, and a SHA-256 checksum in place of FNV-1a).
constexpr std::string_view kMagicPrefix = "uampc-shard ";
constexpr const char* kMagic = "uampc-shard 6";

std::string hex(double x) { return fmt::format("{:a}", x); }

void put_stats(std::string& out, const RunningStats& s) {
  fmt::format_to(std::back_inserter(out), " {} {} {}", s.n, hex(s.mean), hex(s.m2));
}

// Length-prefixed text block, so any content (commas, newlines) survives.
void put_text(std::string& out, const char* key, const std::string& text) {
  fmt::format_to(std::back_inserter(out), "{} {}\n{}\n", key, text.size(), text);
}

struct Reader {
  const std::filesystem::path& file;
  std::istringstream in;
  std::string_view kind = "shard result";
  int line = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw usage_error("{}:{}: not a valid uampc {}: {}", file.string(), line, kind, what);
  }
  std::string next_line() {
    std::string l;
    if (!std::getline(in, l)) fail("unexpected end of file");
    ++line;
    return l;
  }
  std::istringstream expect(const std::string& key) {
    const std::string l = next_line();
    if (l.rfind(key + " ", 0) != 0 && l != key) fail(fmt::format("expected '{}'", key));
    return std::istringstream(l.substr(std::min(l.size(), key.size() + 1)));
  }
  std::string text(const std::string& key) {
    std::size_t n = 0;
    if (!(expect(key) >> n)) fail("bad length of " + key);
    std::string t(n, '\0');
    in.read(t.data(), static_cast<std::streamsize>(n));
    if (static_cast<std::size_t>(in.gcount()) != n) fail("truncated " + key);
    line += static_cast<int>(std::count(t.begin(), t.end(), '\n'));
    next_line();  // the newline closing the block
    return t;
  }
};

double read_double(std::istringstream& in, Reader& r) {
  std::string tok;
  if (!(in >> tok)) r.fail("missing number");
  const auto v = parse_real(tok, RealSyntax::decimal_or_hex);  // written as {:a}
  if (!v) r.fail("bad number '" + tok + "'");
  return *v;
}

void read_stats(std::istringstream& in, Reader& r, RunningStats& s) {
  if (!(in >> s.n)) r.fail("missing count");
  s.mean = read_double(in, r);
  s.m2 = read_double(in, r);
}

std::vector<std::string> split_tabs(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto tab = s.find('\t', start);
    out.push_back(s.substr(start, tab - start));
    if (tab == std::string::npos) return out;
    start = tab + 1;
  }
}

// The records of CSV text: line breaks outside quoted cells (a quoted label may hold one).
std::int64_t csv_records(const std::string& text) {
  std::int64_t n = 0;
  bool quoted = false;
  for (char ch : text) {
    if (ch == '"') quoted = !quoted;  // a doubled quote toggles twice
    else if (ch == '\n' && !quoted) ++n;
  }
  return n;
}

// One job's statistics: per controller its cost statistics and quantile sketch, then per
// compared controller the difference, its win count and sketch.
void put_block(std::string& out, const JobBlock& b) {
  fmt::format_to(std::back_inserter(out), "block {}\n", b.point);
  for (std::size_t i = 0; i < b.stats.cost.size(); ++i) {
    out += "cost";
    put_stats(out, b.stats.cost[i]);
    put_stats(out, b.stats.limited[i]);
    fmt::format_to(std::back_inserter(out), " {} {}\n", b.stats.unreachable[i], b.stats.cost_q[i].serialize());
  }
  for (std::size_t j = 0; j < b.stats.diff.size(); ++j) {
    out += "diff";
    put_stats(out, b.stats.diff[j]);
    fmt::format_to(std::back_inserter(out), " {} {}\n", b.stats.wins[j], b.stats.diff_q[j].serialize());
  }
  // Then per controller one line per part (its statistics and sketch), and per compared
  // controller one line of every part's paired difference.
  for (const auto& parts : b.stats.parts)
    for (std::size_t p = 0; p < kPartCount; ++p) {
      fmt::format_to(std::back_inserter(out), "part {}", kPartNames[p]);
      put_stats(out, parts[p].stats);
      fmt::format_to(std::back_inserter(out), " {}\n", parts[p].quantiles.serialize());
    }
  for (const auto& diffs : b.stats.part_diff) {
    out += "part_diff";
    for (const auto& d : diffs) put_stats(out, d);
    out += "\n";
  }
  // Then per controller one line per measure of the plants, and per compared controller
  // one line per measure: the paired difference and the count of trials below the baseline.
  for (const auto& measures : b.stats.measure)
    for (const auto& m : measures) {
      out += "measure";
      put_stats(out, m.stats);
      fmt::format_to(std::back_inserter(out), " {}\n", m.quantiles.serialize());
    }
  for (std::size_t j = 0; j < b.stats.measure_diff.size(); ++j)
    for (std::size_t k = 0; k < b.stats.measure_diff[j].size(); ++k) {
      out += "measure_diff";
      put_stats(out, b.stats.measure_diff[j][k]);
      fmt::format_to(std::back_inserter(out), " {}\n", b.stats.measure_lower[j][k]);
    }
}

JobBlock read_block(Reader& r, std::size_t points, std::size_t controllers, std::size_t baseline,
                    std::size_t measures) {
  JobBlock b;
  if (!(r.expect("block") >> b.point) || b.point < 0 || static_cast<std::size_t>(b.point) >= points)
    r.fail("bad point index");
  b.stats = PointStats(controllers, baseline, measures);
  // The sketch is the rest of the line after the fixed fields.
  auto sketch = [&r](std::istringstream& in) {
    std::string rest;
    std::getline(in >> std::ws, rest);
    try {
      return QuantileSketch::parse(rest);
    } catch (const Error& ex) {
      r.fail(ex.what());
    }
  };
  for (std::size_t c = 0; c < b.stats.cost.size(); ++c) {
    auto in = r.expect("cost");
    read_stats(in, r, b.stats.cost[c]);
    read_stats(in, r, b.stats.limited[c]);
    if (!(in >> b.stats.unreachable[c])) r.fail("missing unreachable count");
    b.stats.cost_q[c] = sketch(in);
  }
  for (std::size_t j = 0; j < b.stats.diff.size(); ++j) {
    auto in = r.expect("diff");
    read_stats(in, r, b.stats.diff[j]);
    if (!(in >> b.stats.wins[j])) r.fail("missing win count");
    b.stats.diff_q[j] = sketch(in);
  }
  for (auto& parts : b.stats.parts)
    for (std::size_t p = 0; p < kPartCount; ++p) {
      auto in = r.expect("part");
      std::string name;
      if (!(in >> name) || name != kPartNames[p])
        r.fail(fmt::format("expected part '{}', got '{}'", kPartNames[p], name));
      read_stats(in, r, parts[p].stats);
      parts[p].quantiles = sketch(in);
    }
  for (auto& diffs : b.stats.part_diff) {
    auto in = r.expect("part_diff");
    for (auto& d : diffs) read_stats(in, r, d);
    std::string rest;
    if (in >> rest) r.fail(fmt::format("unexpected text after the part differences: '{}'", rest));
  }
  for (auto& ms : b.stats.measure)
    for (auto& m : ms) {
      auto in = r.expect("measure");
      read_stats(in, r, m.stats);
      m.quantiles = sketch(in);
    }
  for (std::size_t j = 0; j < b.stats.measure_diff.size(); ++j)
    for (std::size_t k = 0; k < b.stats.measure_diff[j].size(); ++k) {
      auto in = r.expect("measure_diff");
      read_stats(in, r, b.stats.measure_diff[j][k]);
      if (!(in >> b.stats.measure_lower[j][k])) r.fail("missing count of trials below the baseline");
      std::string rest;
      if (in >> rest) r.fail(fmt::format("unexpected text after a measure's difference: '{}'", rest));
    }
  return b;
}

// What a correct run writes: every count is the block's trial count n, means are finite,
// variances non-negative, and win and unreachable counts lie in [0, n].
bool block_consistent(const JobBlock& b) {
  const std::int64_t n = b.stats.trials();
  auto bad = [&](const RunningStats& x) { return x.n != n || !std::isfinite(x.mean) || !(x.m2 >= 0.0); };
  bool inconsistent = n < 1;
  for (std::size_t c = 0; c < b.stats.cost.size(); ++c)
    inconsistent = inconsistent || bad(b.stats.cost[c]) || bad(b.stats.limited[c]) || b.stats.cost_q[c].count() != n ||
                   b.stats.unreachable[c] < 0 || b.stats.unreachable[c] > n;
  for (std::size_t j = 0; j < b.stats.diff.size(); ++j)
    inconsistent = inconsistent || bad(b.stats.diff[j]) || b.stats.diff_q[j].count() != n || b.stats.wins[j] < 0 ||
                   b.stats.wins[j] > n;
  for (const auto& parts : b.stats.parts)
    for (const auto& p : parts) inconsistent = inconsistent || bad(p.stats) || p.quantiles.count() != n;
  for (const auto& diffs : b.stats.part_diff)
    for (const auto& d : diffs) inconsistent = inconsistent || bad(d);
  // A measure has every trial, or none where the point's plant does not declare it; a
  // difference has a trial wherever both controllers have the measure.
  auto bad_measure = [&](const RunningStats& x) { return x.n == 0 ? x.mean != 0.0 || x.m2 != 0.0 : bad(x); };
  for (std::size_t c = 0; c < b.stats.measure.size(); ++c)
    for (std::size_t k = 0; k < b.stats.measure[c].size(); ++k) {
      const PartStats& m = b.stats.measure[c][k];
      inconsistent = inconsistent || bad_measure(m.stats) || m.quantiles.count() != m.stats.n;
    }
  for (std::size_t j = 0; j < b.stats.measure_diff.size(); ++j)
    for (std::size_t k = 0; k < b.stats.measure_diff[j].size(); ++k) {
      const RunningStats& d = b.stats.measure_diff[j][k];
      const std::int64_t have = std::min(b.stats.measure[b.stats.baseline][k].stats.n,
                                         b.stats.measure[b.stats.others[j]][k].stats.n);
      inconsistent = inconsistent || bad_measure(d) || d.n != have || b.stats.measure_lower[j][k] < 0 ||
                     b.stats.measure_lower[j][k] > d.n;
    }
  return !inconsistent;
}

std::string read_text(const std::filesystem::path& file, std::string_view what) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw usage_error("{}: cannot read {} (missing file?)", file.string(), what);
  std::stringstream buf;
  buf << f.rdbuf();
  return buf.str();
}

// The last line of every shard result, piece and record of pieces: "sha256 H", H the
// SHA-256 of every byte before it.
constexpr std::string_view kChecksumKey = "sha256 ";

// Strips the checksum line from the text of `file`, which must be the SHA-256 of every byte
// before it; `what` names the kind of file and `rerun` the remedy in the error.
void strip_checksum(std::string& text, const std::filesystem::path& file, std::string_view what,
                    std::string_view rerun) {
  const auto at = text.rfind(kChecksumKey);
  const bool has = at != std::string::npos && (at == 0 || text[at - 1] == '\n') &&
                   text.size() == at + kChecksumKey.size() + 65 && text.back() == '\n';
  const std::string_view want = has ? std::string_view(text).substr(at + kChecksumKey.size(), 64) : "";
  if (!has || sha256_hex(std::string_view(text).substr(0, at)) != want)
    throw usage_error("{}: not a valid uampc {}: its checksum does not match its content (edited, truncated or "
                      "damaged); {}",
                      file.string(), what, rerun);
  text.resize(at);
}

void put_checksum(std::string& out) {
  const std::string digest = sha256_hex(out);
  out += kChecksumKey;
  out += digest;
  out += '\n';
}

// A file of another format than `magic` (of the family `prefix`) is refused first, naming
// the file, the two formats and `rerun`; formats up to `last_fnv` had an FNV-1a checksum.
void refuse_other_format(const std::string& text, const std::filesystem::path& file, std::string_view prefix,
                         std::string_view magic, int last_fnv, std::string_view what, std::string_view rerun) {
  const std::string_view first = std::string_view(text).substr(0, text.find('\n'));
  if (!first.starts_with(prefix) || first == magic) return;
  const auto number = parse_integer<long long>(first.substr(prefix.size()));
  throw usage_error("{}: {} format '{}' is not '{}', the one this uampc reads (it was written by another version{}); "
                    "{}",
                    file.string(), what, first, magic,
                    number && *number <= last_fnv ? ", with an FNV-1a checksum where this version checks SHA-256" : "",
                    rerun);
}

void put_identity(std::string& out, const ExperimentIdentity& id) {
  fmt::format_to(std::back_inserter(out), "fingerprint {:016x}\nidentity {}\n", id.fingerprint, id.keys.size());
  for (const auto& [key, digest] : id.keys) fmt::format_to(std::back_inserter(out), "{:016x} {}\n", digest, key);
}

ExperimentIdentity read_identity(Reader& r) {
  ExperimentIdentity id;
  {
    auto in = r.expect("fingerprint");
    std::string h;
    in >> h;
    id.fingerprint = std::strtoull(h.c_str(), nullptr, 16);
  }
  std::size_t keys = 0;
  if (!(r.expect("identity") >> keys)) r.fail("bad identity line");
  for (std::size_t i = 0; i < keys; ++i) {
    const std::string l = r.next_line();
    const auto space = l.find(' ');
    if (space != 16 || space + 1 >= l.size()) r.fail("bad identity key line");
    id.keys.emplace_back(l.substr(space + 1), std::strtoull(l.substr(0, space).c_str(), nullptr, 16));
  }
  return id;
}

}  // namespace

ShardResult make_shard_result(const Experiment& e, const Results& r, Shard shard, std::string trial_rows,
                              RunPlace place) {
  ShardResult s;
  s.inputs = e.inputs;
  s.place = std::move(place);
  s.identity = e.identity;
  s.shard = shard;
  s.total_jobs = r.total_jobs;
  s.range = {r.first_job, r.end_job};
  s.config_file = e.config_file.string();
  s.reference = e.output.reference ? e.output.reference->string() : std::string();
  s.resolved = e.resolved;
  s.label_header = r.table.label_header;
  for (const auto& row : r.table.rows) s.labels.push_back(row.labels);
  s.controllers = r.table.controllers;
  s.baseline = r.table.baseline;
  s.measures = r.table.measures;
  s.blocks = r.blocks;
  s.has_trials = e.output.trials;
  s.per_step = e.output.per_step;
  s.trial_rows = std::move(trial_rows);
  return s;
}

std::filesystem::path shard_file_name(const std::filesystem::path& dir, Shard s) {
  return dir / "shards" / fmt::format("shard-{:04}-of-{:04}.txt", s.index, s.count);
}

std::string format_shard(const ShardResult& s) {
  std::string out = std::string(kMagic) + "\n";
  // The identity: its fingerprint, then each key's digest ("DIGEST KEY", the key to the
  // end of the line).
  put_identity(out, s.identity);
  fmt::format_to(std::back_inserter(out), "shard {} {}\njobs {} {} {}\n", s.shard.index, s.shard.count,
                 s.range.begin, s.range.end, s.total_jobs);
  put_text(out, "config", s.config_file);
  put_text(out, "reference", s.reference);
  put_text(out, "resolved", s.resolved);
  put_text(out, "header", fmt::format("{}", fmt::join(s.label_header, "\t")));
  fmt::format_to(std::back_inserter(out), "points {}\n", s.labels.size());
  for (const auto& l : s.labels) put_text(out, "label", fmt::format("{}", fmt::join(l, "\t")));
  put_text(out, "controllers", fmt::format("{}", fmt::join(s.controllers, "\t")));
  fmt::format_to(std::back_inserter(out), "baseline {}\n", s.baseline);
  put_text(out, "measures", fmt::format("{}", fmt::join(s.measures, "\t")));
  // The files the experiment read (role, digest, path: tab-separated), then where and when
  // the shard ran.
  fmt::format_to(std::back_inserter(out), "inputs {}\n", s.inputs.size());
  for (const InputFile& f : s.inputs) put_text(out, "input", fmt::format("{}\t{}\t{}", f.role, f.sha256, f.path.string()));
  put_text(out, "host", s.place.host);
  put_text(out, "os", s.place.os);
  put_text(out, "started", s.place.started);
  put_text(out, "finished", s.place.finished);
  // Per block: one line per controller (its cost statistics and quantile sketch), then one
  // per compared controller (the difference, its win count and sketch).
  fmt::format_to(std::back_inserter(out), "blocks {}\n", s.blocks.size());
  for (const auto& b : s.blocks) put_block(out, b);
  fmt::format_to(std::back_inserter(out), "trials {}\nper_step {}\n", s.has_trials ? 1 : 0, s.per_step ? 1 : 0);
  put_text(out, "rows", s.trial_rows);
  out += "end\n";
  // The checksum of everything above it: an edited shard is refused, not merged.
  put_checksum(out);
  return out;
}

ShardResult parse_shard_file(const std::filesystem::path& file) {
  std::string text = read_text(file, "shard result");
  // Another format is refused before anything else, with what to do about it.
  refuse_other_format(text, file, kMagicPrefix, kMagic, 5, "shard result", "rerun that shard with this version");
  ShardResult s;
  s.file_sha256 = sha256_hex(text);
  strip_checksum(text, file, "shard result", "rerun that shard");
  Reader r{file, std::istringstream(text), "shard result"};
  if (r.next_line() != kMagic) r.fail(fmt::format("the first line must be '{}'", kMagic));
  s.identity = read_identity(r);
  if (!(r.expect("shard") >> s.shard.index >> s.shard.count)) r.fail("bad shard line");
  if (!(r.expect("jobs") >> s.range.begin >> s.range.end >> s.total_jobs)) r.fail("bad jobs line");
  s.config_file = r.text("config");
  s.reference = r.text("reference");
  s.resolved = r.text("resolved");
  s.label_header = split_tabs(r.text("header"));
  std::size_t points = 0, blocks = 0;
  if (!(r.expect("points") >> points)) r.fail("bad points line");
  for (std::size_t i = 0; i < points; ++i) s.labels.push_back(split_tabs(r.text("label")));
  s.controllers = split_tabs(r.text("controllers"));
  if (s.controllers.empty() || s.controllers.front().empty()) r.fail("no controllers");
  if (!(r.expect("baseline") >> s.baseline) || s.baseline >= s.controllers.size()) r.fail("bad baseline index");
  if (const std::string m = r.text("measures"); !m.empty()) s.measures = split_tabs(m);
  std::size_t inputs = 0;
  if (!(r.expect("inputs") >> inputs)) r.fail("bad inputs line");
  for (std::size_t i = 0; i < inputs; ++i) {
    const std::string line = r.text("input");
    const auto tab1 = line.find('\t'), tab2 = tab1 == std::string::npos ? tab1 : line.find('\t', tab1 + 1);
    if (tab2 == std::string::npos || !is_sha256_hex(line.substr(tab1 + 1, tab2 - tab1 - 1)))
      r.fail("bad input: expected ROLE, SHA-256 and PATH separated by tabs");
    s.inputs.push_back(InputFile{line.substr(0, tab1), line.substr(tab2 + 1), line.substr(tab1 + 1, tab2 - tab1 - 1)});
  }
  s.place.host = r.text("host");
  s.place.os = r.text("os");
  s.place.started = r.text("started");
  s.place.finished = r.text("finished");
  if (!(r.expect("blocks") >> blocks)) r.fail("bad blocks line");
  if (blocks != s.range.end - s.range.begin) r.fail("block count does not match the job range");
  for (std::size_t i = 0; i < blocks; ++i)
    s.blocks.push_back(read_block(r, points, s.controllers.size(), s.baseline, s.measures.size()));
  int trials = 0;
  if (!(r.expect("trials") >> trials)) r.fail("bad trials line");
  s.has_trials = trials != 0;
  int per_step = 0;
  if (!(r.expect("per_step") >> per_step)) r.fail("bad per_step line");
  s.per_step = per_step != 0;
  s.trial_rows = r.text("rows");
  if (r.next_line() != "end") r.fail("expected 'end'");
  // What a correct run writes, and nothing else: its range is its part of the job list,
  // counts are consistent, means finite, and it holds one trial row per trial.
  if (s.shard.count < 1 || s.shard.index < 1 || s.shard.index > s.shard.count)
    r.fail(fmt::format("bad shard {}/{}", s.shard.index, s.shard.count));
  const JobRange expected = shard_range(s.total_jobs, s.shard);
  if (s.range.begin != expected.begin || s.range.end != expected.end)
    r.fail(fmt::format("jobs {}..{} are not part {}/{} of {} jobs ({}..{})", s.range.begin, s.range.end, s.shard.index,
                       s.shard.count, s.total_jobs, expected.begin, expected.end));
  std::int64_t trials_total = 0;
  for (const auto& b : s.blocks) {
    if (!block_consistent(b)) r.fail(fmt::format("the statistics of a block of point {} are inconsistent", b.point));
    trials_total += b.stats.trials();
  }
  if (s.has_trials && csv_records(s.trial_rows) != trials_total)
    r.fail(fmt::format("it holds {} trial rows for {} trials", csv_records(s.trial_rows), trials_total));
  return s;
}

MergedShards merge_shards(std::vector<ShardResult> shards) {
  if (shards.empty()) throw usage_error("merge: no shard results given");
  std::sort(shards.begin(), shards.end(),
            [](const ShardResult& a, const ShardResult& b) { return a.shard.index < b.shard.index; });
  const ShardResult& first = shards.front();
  const int n = first.shard.count;
  for (const auto& s : shards) {
    const bool same = s.identity.fingerprint == first.identity.fingerprint && s.total_jobs == first.total_jobs;
    const auto keys = same ? std::vector<std::string>{} : s.identity.differences(first.identity);
    // Shards that differ in output.trials alone are told so in those words.
    if (s.has_trials != first.has_trials && (same || keys == std::vector<std::string>{"output.trials"}))
      throw usage_error("merge: shard {}/{} {} per-trial rows and shard {}/{} {}; run all shards with the "
                        "same output.trials",
                        s.shard.index, s.shard.count, s.has_trials ? "has" : "has no", first.shard.index,
                        first.shard.count, first.has_trials ? "has" : "has none");
    if (!same)
      throw usage_error(
          "merge: shard {}/{} (config {}) belongs to a different experiment than shard {}/{} "
          "(config {}); merge only shards of one config and --set{}",
          s.shard.index, s.shard.count, s.config_file, first.shard.index, first.shard.count, first.config_file,
          keys.empty() ? std::string() : fmt::format(" (they differ in {})", fmt::join(keys, ", ")));
    if (s.shard.count != n)
      throw usage_error("merge: shards of different splits: {}/{} and {}/{}", s.shard.index,
                        s.shard.count, first.shard.index, n);
  }
  std::vector<int> missing;
  for (int i = 1, k = 0; i <= n; ++i) {
    int seen = 0;
    while (k < static_cast<int>(shards.size()) && shards[static_cast<std::size_t>(k)].shard.index == i) {
      ++seen;
      ++k;
    }
    if (seen > 1) throw usage_error("merge: shard {}/{} is given more than once", i, n);
    if (seen == 0) missing.push_back(i);
  }
  if (!missing.empty())
    throw usage_error("merge: missing shard(s) {} of {}; run them with --shard i/{}",
                      fmt::join(missing, ", "), n, n);

  MergedShards m;
  m.table.label_header = first.label_header;
  m.table.controllers = first.controllers;
  m.table.baseline = first.baseline;
  m.table.measures = first.measures;
  // The names are checked as a run checks them (load_experiment); a shard holds names that
  // clash only when it was written by a version that did not check them, or forged.
  if (const auto clash = find_name_clash(m.table))
    throw usage_error("merge: {}: {}", first.config_file, clash->message);
  for (const auto& l : first.labels)
    m.table.rows.push_back(TableRow{l, PointStats(first.controllers.size(), first.baseline, first.measures.size())});
  m.has_trials = first.has_trials;
  for (const auto& s : shards) {
    for (const auto& b : s.blocks) m.table.rows[static_cast<std::size_t>(b.point)].stats.merge(b.stats);
    m.trial_rows += s.trial_rows;
  }
  require_finite_statistics(m.table);
  m.first = std::move(shards.front());
  return m;
}

namespace {
// 2: the plants' per-trial measures; 3 (and pieces 2): a SHA-256 checksum in place of FNV-1a.
constexpr const char* kPieceMagic = "uampc-piece 3";
constexpr const char* kPiecesHeaderMagic = "uampc-pieces 2";
}  // namespace

std::string format_pieces_header(const PiecesHeader& h) {
  std::string out = std::string(kPiecesHeaderMagic) + "\n";
  put_text(out, "build", h.build);
  fmt::format_to(std::back_inserter(out), "jobs {}\n", h.total_jobs);
  put_identity(out, h.identity);
  out += "end\n";
  put_checksum(out);
  return out;
}

PiecesHeader parse_pieces_header(const std::filesystem::path& file) {
  std::string text = read_text(file, "record of finished jobs");
  refuse_other_format(text, file, "uampc-pieces ", kPiecesHeaderMagic, 1, "record of finished jobs",
                      "run without --resume");
  strip_checksum(text, file, "record of finished jobs", "run without --resume");
  Reader r{file, std::istringstream(text), "record of finished jobs"};
  PiecesHeader h;
  if (r.next_line() != kPiecesHeaderMagic) r.fail(fmt::format("the first line must be '{}'", kPiecesHeaderMagic));
  h.build = r.text("build");
  if (!(r.expect("jobs") >> h.total_jobs)) r.fail("bad jobs line");
  h.identity = read_identity(r);
  if (r.next_line() != "end") r.fail("expected 'end'");
  return h;
}

std::string format_piece(const JobPiece& p) {
  std::string out = std::string(kPieceMagic) + "\n";
  fmt::format_to(std::back_inserter(out), "fingerprint {:016x}\njob {} {}\n", p.fingerprint, p.job, p.total_jobs);
  put_block(out, p.block);
  fmt::format_to(std::back_inserter(out), "trials {}\n", p.has_trials ? 1 : 0);
  put_text(out, "rows", p.trial_rows);
  out += "end\n";
  put_checksum(out);
  return out;
}

JobPiece parse_piece_file(const std::filesystem::path& file, std::size_t points, std::size_t controllers,
                          std::size_t baseline, std::size_t measures) {
  std::string text = read_text(file, "job piece");
  refuse_other_format(text, file, "uampc-piece ", kPieceMagic, 2, "job piece", "its job is run again");
  strip_checksum(text, file, "job piece", "its job is run again");
  Reader r{file, std::istringstream(text), "job piece"};
  JobPiece p;
  if (r.next_line() != kPieceMagic) r.fail(fmt::format("the first line must be '{}'", kPieceMagic));
  {
    auto in = r.expect("fingerprint");
    std::string h;
    in >> h;
    p.fingerprint = std::strtoull(h.c_str(), nullptr, 16);
  }
  if (!(r.expect("job") >> p.job >> p.total_jobs) || p.job >= p.total_jobs) r.fail("bad job line");
  p.block = read_block(r, points, controllers, baseline, measures);
  int trials = 0;
  if (!(r.expect("trials") >> trials)) r.fail("bad trials line");
  p.has_trials = trials != 0;
  p.trial_rows = r.text("rows");
  if (r.next_line() != "end") r.fail("expected 'end'");
  if (!block_consistent(p.block)) r.fail("its statistics are inconsistent");
  if (p.has_trials && csv_records(p.trial_rows) != p.block.stats.trials())
    r.fail(fmt::format("it holds {} trial rows for {} trials", csv_records(p.trial_rows), p.block.stats.trials()));
  return p;
}

}  // namespace uampc
