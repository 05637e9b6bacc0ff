// Shard results survive a round trip bitwise, and merge refuses what does not fit.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "error.hpp"
#include "output/output.hpp"
#include "world/random.hpp"
#include "output/shard.hpp"

using namespace uampc;

namespace {

ShardResult make_shard(int index, int count, std::size_t total, std::uint64_t fp = 0xabcdef) {
  ShardResult s;
  s.fingerprint = fp;
  s.shard = {index, count};
  s.total_jobs = total;
  s.range = shard_range(total, s.shard);
  s.config_file = "configs/x.yaml";
  s.resolved = "seed: 1\ntrials: 100\n";
  s.label_header = {"trajectory", "Q", "q"};
  s.labels = {{"A", "10000", "1"}, {"A", "5000", "1"}};
  NormalSampler z(static_cast<std::uint64_t>(index));
  for (std::size_t j = s.range.begin; j < s.range.end; ++j) {
    PairedStats st;
    for (int i = 0; i < 5; ++i) st.add(100 + z(), 101 + z());
    s.blocks.emplace_back(static_cast<int>(j % 2), st);
  }
  s.has_trials = true;
  s.trial_rows = fmt::format("0,A,10000,1,{},1.5,2.5,1\n", index);
  return s;
}

std::filesystem::path temp_dir() {
  auto d = std::filesystem::temp_directory_path() / fmt::format("uampc-shard-test-{}", ::getpid());
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("a shard result reads back bitwise", "[shard]") {
  const ShardResult s = make_shard(2, 3, 10);
  const auto file = temp_dir() / "s.txt";
  write_file_atomic(file, format_shard(s));
  const ShardResult r = parse_shard_file(file);
  CHECK(r.fingerprint == s.fingerprint);
  CHECK(r.range.begin == s.range.begin);
  CHECK(r.range.end == s.range.end);
  CHECK(r.labels == s.labels);
  CHECK(r.resolved == s.resolved);
  CHECK(r.trial_rows == s.trial_rows);
  REQUIRE(r.blocks.size() == s.blocks.size());
  for (std::size_t i = 0; i < r.blocks.size(); ++i) {
    CHECK(r.blocks[i].first == s.blocks[i].first);
    CHECK(r.blocks[i].second.bhu.mean == s.blocks[i].second.bhu.mean);
    CHECK(r.blocks[i].second.diff.m2 == s.blocks[i].second.diff.m2);
    CHECK(r.blocks[i].second.bhu_wins == s.blocks[i].second.bhu_wins);
  }
  CHECK(format_shard(r) == format_shard(s));
}

TEST_CASE("shard ranges partition the job list", "[shard]") {
  for (std::size_t jobs : {1u, 7u, 18u, 100u}) {
    for (int n = 1; n <= 7; ++n) {
      std::size_t next = 0;
      for (int i = 1; i <= n; ++i) {
        const JobRange r = shard_range(jobs, Shard{i, n});
        CHECK(r.begin == next);
        next = r.end;
      }
      CHECK(next == jobs);
    }
  }
  CHECK_THROWS_WITH(parse_shard("0/3"), Catch::Contains("1 <= i <= n"));
  CHECK_THROWS_WITH(parse_shard("4/3"), Catch::Contains("got '4/3'"));
  CHECK_THROWS_WITH(parse_shard("x"), Catch::Contains("--shard must be i/n"));
  CHECK(parse_shard("2/5").index == 2);
}

TEST_CASE("merge folds shards in job order and refuses mismatches", "[shard]") {
  std::vector<ShardResult> all = {make_shard(3, 3, 10), make_shard(1, 3, 10), make_shard(2, 3, 10)};
  const MergedShards m = merge_shards(all);
  REQUIRE(m.table.rows.size() == 2);
  PairedStats expect0;
  for (int i : {1, 2, 3})
    for (const auto& [p, st] : make_shard(i, 3, 10).blocks)
      if (p == 0) expect0.merge(st);
  CHECK(m.table.rows[0].stats.bhu.mean == expect0.bhu.mean);
  CHECK(m.table.rows[0].stats.bhu.n == expect0.bhu.n);
  CHECK(m.trial_rows.find("0,A,10000,1,1,") == 0);  // shard 1's rows first

  CHECK_THROWS_WITH(merge_shards({make_shard(1, 3, 10), make_shard(3, 3, 10)}),
                    Catch::Contains("missing shard(s) 2 of 3"));
  CHECK_THROWS_WITH(merge_shards({make_shard(1, 2, 10), make_shard(2, 2, 10, 0x1234)}),
                    Catch::Contains("belongs to a different experiment"));
  CHECK_THROWS_WITH(merge_shards({make_shard(1, 2, 10), make_shard(1, 2, 10)}),
                    Catch::Contains("given more than once"));
}

TEST_CASE("a damaged shard file is refused with its name and line", "[shard]") {
  const auto file = temp_dir() / "bad.txt";
  std::string text = format_shard(make_shard(1, 2, 4));
  text.resize(text.size() / 2);
  write_file_atomic(file, text);
  CHECK_THROWS_WITH(parse_shard_file(file), Catch::Contains("bad.txt") && Catch::Contains("not a valid uampc shard"));
  CHECK_THROWS_WITH(parse_shard_file(temp_dir() / "none.txt"), Catch::Contains("cannot read shard result"));
}

TEST_CASE("the experiment fingerprint ignores the output section and annotations", "[shard]") {
  const std::string a = "seed: 1\ntrials: 10  # --set\noutput:\n  directory: /x/out\n  trials: true\n";
  const std::string b = "seed: 1\ntrials: 10\noutput:\n  directory: /y/elsewhere\n";
  const std::string c = "seed: 2\ntrials: 10\noutput:\n  directory: /x/out\n";
  CHECK(experiment_fingerprint(a) == experiment_fingerprint(b));
  CHECK(experiment_fingerprint(a) != experiment_fingerprint(c));
}
