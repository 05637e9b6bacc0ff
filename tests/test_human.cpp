// The human process: sampler moments and determinism, replay files, and the
// estimation of mu and Sigma (paper eq. 3-4), also through `uampc estimate`.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "error.hpp"
#include "world/human.hpp"
#include "world/random.hpp"
#include "test_files.hpp"
#include "world/trajectory.hpp"

namespace fs = std::filesystem;
using namespace uampc;

namespace {

fs::path fresh_dir(const std::string& tag) { return testing::fresh_dir("human_" + tag); }
using testing::read_text;
using testing::write_text;

// A full-rank, correlated covariance (m^2) and a mean of the size the paper uses.
Mat3 test_sigma() {
  Mat3 a;
  a << 0.014, 0.0, 0.0,  //
      0.006, 0.025, 0.0,  //
      -0.004, 0.003, 0.010;
  return a * a.transpose();
}
Vec3 test_mu() { return Vec3(0.00525, 0.00475, 0.002); }

struct Moments {
  Vec3 mean = Vec3::Zero();
  Mat3 cov = Mat3::Zero();
};
Moments moments(const std::vector<Vec3>& xs) {
  Moments m;
  for (const auto& x : xs) m.mean += x;
  m.mean /= static_cast<double>(xs.size());
  for (const auto& x : xs) m.cov += (x - m.mean) * (x - m.mean).transpose();
  m.cov /= static_cast<double>(xs.size() - 1);
  return m;
}

// Sample mean and covariance against the truth, each entry within `k` standard errors:
// se(mean_i) = sqrt(S_ii / n), se(cov_ij) = sqrt((S_ii S_jj + S_ij^2) / n) (Gaussian).
void check_within_sampling_error(const Vec3& mean, const Mat3& cov, const Vec3& mu,
                                 const Mat3& sigma, int n, double k) {
  for (int i = 0; i < 3; ++i) {
    INFO("mean " << i << ": " << mean(i) << " vs " << mu(i));
    CHECK(std::abs(mean(i) - mu(i)) <= k * std::sqrt(sigma(i, i) / n));
    for (int j = 0; j < 3; ++j) {
      const double se = std::sqrt((sigma(i, i) * sigma(j, j) + sigma(i, j) * sigma(i, j)) / n);
      INFO("cov " << i << j << ": " << cov(i, j) << " vs " << sigma(i, j) << " (se " << se << ")");
      CHECK(std::abs(cov(i, j) - sigma(i, j)) <= k * se);
    }
  }
}

std::vector<Vec3> increments(const HumanPath& p) {
  std::vector<Vec3> w;
  for (std::size_t t = 1; t < p.h.size(); ++t) w.push_back(p.h[t] - p.h[t - 1]);
  return w;
}

int run_command(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("the engine and the normal sampler are reproducible from the seed", "[human][random]") {
  Engine a(12345), b(12345), c(12346);
  bool any_differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.next();
    REQUIRE(x == b.next());
    any_differs = any_differs || x != c.next();
  }
  CHECK(any_differs);

  NormalSampler n1(7), n2(7), n3(8);
  int differs = 0;
  for (int i = 0; i < 1001; ++i) {  // odd count: exercises the kept spare
    const double x = n1();
    const double y = n2();
    REQUIRE(std::memcmp(&x, &y, sizeof x) == 0);
    differs += x != n3();
  }
  CHECK(differs > 990);
}

TEST_CASE("derive_seed gives every (base, a, b) its own stream", "[human][random]") {
  // Trials are seeded by derive_seed(seed, trial): each argument must reach the result, or
  // trials (or runs with different seeds) would replay one human.
  std::set<std::uint64_t> seeds;
  for (std::uint64_t base : {0ULL, 1ULL, 7ULL})
    for (std::uint64_t a = 0; a < 40; ++a)
      for (std::uint64_t b : {0ULL, 1ULL, 2ULL}) seeds.insert(derive_seed(base, a, b));
  CHECK(seeds.size() == 3 * 40 * 3);
  CHECK(derive_seed(7, 3) == derive_seed(7, 3, 0));
  // Distinct streams: the first draws of neighbouring trials differ.
  NormalSampler t0(derive_seed(7, 0)), t1(derive_seed(7, 1));
  int differs = 0;
  for (int i = 0; i < 100; ++i) differs += t0() != t1();
  CHECK(differs == 100);
}

TEST_CASE("the normal sampler has zero mean, unit variance and no skew", "[human][random]") {
  NormalSampler normal(2024);
  const int n = 400000;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = normal();
    s1 += z;
    s2 += z * z;
    s3 += z * z * z;
    s4 += z * z * z * z;
  }
  // Standard errors of the moments of N(0,1): sqrt(1/n), sqrt(2/n), sqrt(15/n), sqrt(96/n).
  CHECK(std::abs(s1 / n) < 5 * std::sqrt(1.0 / n));
  CHECK(std::abs(s2 / n - 1.0) < 5 * std::sqrt(2.0 / n));
  CHECK(std::abs(s3 / n) < 5 * std::sqrt(15.0 / n));
  CHECK(std::abs(s4 / n - 3.0) < 5 * std::sqrt(96.0 / n));
}

TEST_CASE("the random walk starts at 0 and its steps have mean mu and covariance Sigma",
          "[human]") {
  const int T = 200000;
  const HumanPath p = sample_human(HumanProcess::random_walk, test_mu(), test_sigma(), T, 99);
  REQUIRE(p.h.size() == static_cast<std::size_t>(T) + 1);
  CHECK(p.h[0] == Vec3::Zero());
  const Moments m = moments(increments(p));
  check_within_sampling_error(m.mean, m.cov, test_mu(), test_sigma(), T, 5.0);
}

TEST_CASE("the offset process draws each h(t) independently from N(mu, Sigma)", "[human]") {
  const int T = 200000;
  const HumanPath p = sample_human(HumanProcess::offset, test_mu(), test_sigma(), T, 5);
  REQUIRE(p.h.size() == static_cast<std::size_t>(T) + 1);
  CHECK(p.h[0] != Vec3::Zero());
  const Moments m = moments(p.h);
  check_within_sampling_error(m.mean, m.cov, test_mu(), test_sigma(), T + 1, 5.0);
  // Independence: the lag-1 cross-covariance is zero within its standard error.
  for (int i = 0; i < 3; ++i) {
    double lag = 0.0;
    for (int t = 0; t < T; ++t) {
      lag += (p.h[static_cast<std::size_t>(t)](i) - m.mean(i)) *
             (p.h[static_cast<std::size_t>(t) + 1](i) - m.mean(i));
    }
    lag /= T;
    CHECK(std::abs(lag) < 5.0 * test_sigma()(i, i) / std::sqrt(T));
  }
}

TEST_CASE("the covariance factor squares to Sigma for any rank", "[human]") {
  const Vec3 v(0.3, -0.2, 0.1);
  const Mat3 rank1 = v * v.transpose();
  const Mat3 rank2 = rank1 + Vec3(0.0, 0.1, 0.2) * Vec3(0.0, 0.1, 0.2).transpose();
  for (const Mat3& s : {test_sigma(), rank1, rank2, Mat3(Mat3::Zero())}) {
    const Mat3 f = covariance_factor(s);
    CHECK((f * f.transpose() - s).cwiseAbs().maxCoeff() < 1e-15);
  }
  // A diagonal Sigma is factored exactly by the per-axis standard deviations.
  const Mat3 diag = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.010 * 0.010).asDiagonal();
  const Mat3 f = covariance_factor(diag);
  CHECK((f - Mat3(Vec3(0.014, 0.025, 0.010).asDiagonal())).cwiseAbs().maxCoeff() < 1e-17);
}

TEST_CASE("a rank-one Sigma moves the human only along its direction", "[human]") {
  const Vec3 v(0.02, -0.01, 0.005);
  const HumanPath p =
      sample_human(HumanProcess::random_walk, test_mu(), v * v.transpose(), 2000, 3);
  double along = 0.0;
  for (const Vec3& w : increments(p)) {
    const Vec3 d = w - test_mu();
    CHECK(d.cross(v).norm() < 1e-14);
    along += std::abs(d.dot(v));
  }
  CHECK(along > 0.0);
}

TEST_CASE("with Sigma = 0 the random walk drifts by exactly mu per step", "[human]") {
  const HumanPath p = sample_human(HumanProcess::random_walk, test_mu(), Mat3::Zero(), 400, 1);
  for (std::size_t t = 1; t < p.h.size(); ++t) {
    CHECK(((p.h[t] - p.h[t - 1]) - test_mu()).cwiseAbs().maxCoeff() < 1e-15);
  }
  CHECK((p.h.back() - 400.0 * test_mu()).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("sampling is deterministic in the seed", "[human]") {
  for (auto process : {HumanProcess::random_walk, HumanProcess::offset}) {
    const HumanPath a = sample_human(process, test_mu(), test_sigma(), 400, 42);
    const HumanPath b = sample_human(process, test_mu(), test_sigma(), 400, 42);
    const HumanPath c = sample_human(process, test_mu(), test_sigma(), 400, 43);
    REQUIRE(a.h.size() == b.h.size());
    CHECK(std::memcmp(a.h.data(), b.h.data(), a.h.size() * sizeof(Vec3)) == 0);
    CHECK(format_human_path(a) == format_human_path(b));
    CHECK(format_human_path(a) != format_human_path(c));
  }
}

TEST_CASE("sample_human rejects a covariance that is not PSD or not symmetric", "[human]") {
  Mat3 negative = Mat3::Identity();
  negative(2, 2) = -0.01;
  CHECK_THROWS_WITH(sample_human(HumanProcess::random_walk, test_mu(), negative, 10, 1),
                    Catch::Contains("positive semidefinite"));
  Mat3 skew = Mat3::Identity();
  skew(0, 1) = 0.5;
  CHECK_THROWS_WITH(sample_human(HumanProcess::random_walk, test_mu(), skew, 10, 1),
                    Catch::Contains("symmetric"));
  Mat3 nan = Mat3::Identity();
  nan(1, 1) = std::nan("");
  CHECK_THROWS_WITH(sample_human(HumanProcess::offset, test_mu(), nan, 10, 1),
                    Catch::Contains("finite"));
}

TEST_CASE("human process names parse and print", "[human]") {
  for (auto p : {HumanProcess::random_walk, HumanProcess::offset}) {
    CHECK(parse_human_process(to_string(p)) == p);
  }
  CHECK_THROWS_WITH(parse_human_process("brownian"),
                    Catch::Contains("'brownian'") && Catch::Contains("random_walk or offset"));
  try {
    parse_human_process("walk");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.exit_status() == 2);
  }
}

TEST_CASE("a replay file reads back bit for bit", "[human][replay]") {
  HumanPath p = sample_human(HumanProcess::random_walk, test_mu(), test_sigma(), 400, 17);
  // Awkward values: negative zero, subnormal, extremes, a sum that is not 0.3.
  p.h[1] = Vec3(-0.0, 5e-324, 0.1 + 0.2);
  p.h[2] = Vec3(1.7976931348623157e308, -2.2250738585072014e-308, 1.0 / 3.0);
  const fs::path dir = fresh_dir("replay");
  const fs::path file = dir / "h.csv";
  write_text(file, format_human_path(p));
  const HumanPath q = read_human_path(file);
  REQUIRE(q.h.size() == p.h.size());
  CHECK(std::memcmp(q.h.data(), p.h.data(), p.h.size() * sizeof(Vec3)) == 0);
  CHECK(read_text(file).rfind("t,hx,hy,hz\n0,0,0,0\n1,-0,", 0) == 0);
  fs::remove_all(dir);
}

TEST_CASE("a malformed replay file is an error naming file and line", "[human][replay]") {
  const fs::path dir = fresh_dir("badreplay");
  const fs::path file = dir / "h.csv";
  auto error_of = [&](const std::string& text) -> std::string {
    write_text(file, text);
    try {
      read_human_path(file);
    } catch (const Error& e) {
      CHECK(e.exit_status() == 2);
      return e.what();
    }
    return "no error";
  };
  const std::string f = file.string();
  CHECK(error_of("t,x,y,z\n0,0,0,0\n") ==
        f + ":1: expected the human replay header 't,hx,hy,hz', got 't,x,y,z'");
  CHECK(error_of("t,hx,hy,hz\n0,0,0,0\n1,0,0\n") ==
        f + ":3: expected 4 fields (t,hx,hy,hz), got 3");
  CHECK(error_of("t,hx,hy,hz\n0,0,0,0\n2,0,0,0\n") ==
        f + ":3: t must be 1 (rows are numbered 0, 1, 2, ...), got '2'");
  CHECK(error_of("t,hx,hy,hz\n0,0,abc,0\n") == f + ":2: hy must be a number, got 'abc'");
  CHECK(error_of("t,hx,hy,hz\n0,0,0,inf\n") == f + ":2: hz must be finite, got 'inf'");
  CHECK_THROWS_WITH(read_human_path(dir / "missing.csv"),
                    (dir / "missing.csv").string() + ": cannot open human replay file");
  fs::remove_all(dir);
}

TEST_CASE("estimate follows eq. 3-4 with Bessel's correction", "[human][estimate]") {
  // Offsets along x: 0, 1, 3, 6. Increments 1, 2, 3: mean 2, variance 1 (n - 1 = 2).
  // Offsets themselves: mean 2.5, variance ((2.5^2 + 1.5^2 + 0.5^2 + 3.5^2) / 3) = 7.
  const std::vector<Vec3> h = {Vec3(0, 0, 0), Vec3(1, 0, 2), Vec3(3, 0, 4), Vec3(6, 0, 6)};
  const Estimate rw = estimate_from_offsets(h, HumanProcess::random_walk);
  CHECK(rw.samples == 3);
  CHECK(rw.mu(0) == 2.0);
  CHECK(rw.mu(2) == 2.0);
  CHECK(rw.sigma(0, 0) == 1.0);
  CHECK(rw.sigma(2, 2) == 0.0);  // z increments are all 2
  CHECK(rw.sigma(1, 1) == 0.0);
  const Estimate off = estimate_from_offsets(h, HumanProcess::offset);
  CHECK(off.samples == 4);
  CHECK(off.mu(0) == 2.5);
  CHECK(off.sigma(0, 0) == Approx(7.0).epsilon(1e-15));
  CHECK(off.sigma(2, 2) == Approx(20.0 / 3.0).epsilon(1e-15));  // z: 0,2,4,6
  CHECK(off.sigma(0, 2) == Approx(20.0 / 3.0).epsilon(1e-15));  // sum (x-2.5)(z-3) / 3
  CHECK(off.sigma(0, 2) == off.sigma(2, 0));

  CHECK_THROWS_WITH(estimate_from_offsets({Vec3::Zero(), Vec3::Ones()}, HumanProcess::random_walk),
                    Catch::Contains("at least 2 samples, got 1"));
}

TEST_CASE("estimate refuses finite inputs whose increments or moments overflow", "[human][estimate]") {
  // Offsets near the largest double of opposite signs: every value is finite, but the
  // increment -2e308, the sum 2e308 or the square 1e600 is not; the estimate would be NaN.
  CHECK_THROWS_WITH(estimate_from_offsets({Vec3::Zero(), Vec3(1e308, 0, 0), Vec3(-1e308, 0, 0)},
                                          HumanProcess::random_walk),
                    Catch::StartsWith("h(2) - h(1): the increment of the human offset overflows"));
  CHECK_THROWS_WITH(estimate_from_offsets({Vec3(1e308, 0, 0), Vec3(1e308, 0, 0)}, HumanProcess::offset),
                    Catch::StartsWith("h(1): the sum of the samples for mu overflows"));
  CHECK_THROWS_WITH(estimate_from_offsets({Vec3(0, 1e300, 0), Vec3(0, -1e300, 0)}, HumanProcess::offset),
                    Catch::StartsWith("h(0): the covariance of the samples overflows"));
  // Through the recording: the held file and its row (line t + 2), beside the nominal's.
  Trajectory nominal{"nominal.csv", {Vec6::Zero(), Vec6::Zero(), Vec6::Zero()}};
  Trajectory held{"held.csv", {Vec6::Zero(), Vec6::Zero(), Vec6::Zero()}};
  held.poses[1](2) = 1e308;
  held.poses[2](2) = -1e308;
  CHECK_THROWS_WITH(estimate_human(nominal, held, HumanProcess::random_walk),
                    Catch::StartsWith("held.csv:4 (t = 2, nominal nominal.csv:4): the increment of the "
                                      "human offset overflows"));
  nominal.poses[1](2) = -1e308;
  CHECK_THROWS_WITH(estimate_human(nominal, held, HumanProcess::offset),
                    Catch::StartsWith("held.csv:3 (t = 1, nominal nominal.csv:3): the human offset "
                                      "D'(r~ - r) overflows"));
  // Large but representable moments are still estimated.
  const Estimate big = estimate_from_offsets({Vec3(1e150, 0, 0), Vec3(-1e150, 0, 0)}, HumanProcess::offset);
  CHECK(big.mu(0) == 0.0);
  CHECK(big.sigma(0, 0) == Approx(2e300));
}

namespace {
// The nominal A-like straight line and the pose the human holds: nominal + D h.
void make_recording(const HumanPath& p, Trajectory& nominal, Trajectory& held) {
  nominal.poses.clear();
  held.poses.clear();
  for (std::size_t t = 0; t < p.h.size(); ++t) {
    Vec6 r;
    r << 0.9 + 0.001 * static_cast<double>(t), 0.0, 0.84, 0.0, 0.0, 0.0;
    nominal.poses.push_back(r);
    held.poses.push_back(r + human_map() * p.h[t]);
  }
}
}  // namespace

TEST_CASE("estimate recovers mu and Sigma of a long generated path", "[human][estimate]") {
  const int T = 100000;
  for (auto process : {HumanProcess::random_walk, HumanProcess::offset}) {
    const HumanPath p = sample_human(process, test_mu(), test_sigma(), T, 2718);
    Trajectory nominal, held;
    make_recording(p, nominal, held);
    const Estimate e = estimate_human(nominal, held, process);
    CHECK(e.samples == (process == HumanProcess::random_walk ? T : T + 1));
    check_within_sampling_error(e.mu, e.sigma, test_mu(), test_sigma(), e.samples, 5.0);
    CHECK(e.sigma == e.sigma.transpose());
  }
  Trajectory nominal, held;
  make_recording(sample_human(HumanProcess::offset, test_mu(), test_sigma(), 10, 1), nominal, held);
  held.poses.pop_back();
  CHECK_THROWS_WITH(estimate_human(nominal, held, HumanProcess::offset),
                    Catch::Contains("10 rows but the nominal has 11"));
}

TEST_CASE("uampc estimate writes a YAML fragment that recovers mu and Sigma", "[human][cli]") {
  const fs::path dir = fresh_dir("cli");
  const int T = 50000;
  for (auto process : {HumanProcess::random_walk, HumanProcess::offset}) {
    const std::string name = to_string(process);
    const HumanPath p = sample_human(process, test_mu(), test_sigma(), T, 31);
    Trajectory nominal, held;
    make_recording(p, nominal, held);
    write_text(dir / "nominal.csv", format_trajectory(nominal));
    write_text(dir / "human.csv", format_trajectory(held));
    const fs::path out = dir / (name + ".yaml");
    const std::string base = fmt::format("'{}' estimate --nominal '{}' --human '{}' --process {}",
                                         UAMPC_BINARY, (dir / "nominal.csv").string(),
                                         (dir / "human.csv").string(), name);
    REQUIRE(run_command(base + fmt::format(" --output '{}'", out.string())) == 0);
    REQUIRE(run_command(base + fmt::format(" > '{}'", (dir / "stdout.yaml").string())) == 0);
    const std::string text = read_text(out);
    CHECK(text == read_text(dir / "stdout.yaml"));
    const int n = process == HumanProcess::random_walk ? T : T + 1;
    CHECK(text.rfind(fmt::format("# uampc estimate: {} samples", n), 0) == 0);

    // A whole `human:` section: a config takes it as it is.
    const YAML::Node root = YAML::Load(text);
    REQUIRE(root.IsMap());
    CHECK(root.size() == 1);
    const YAML::Node y = root["human"];
    REQUIRE(y.IsMap());
    CHECK(y["process"].as<std::string>() == name);
    REQUIRE(y["mu"].size() == 3);
    REQUIRE(y["covariance"].size() == 3);
    Vec3 mu;
    Mat3 sigma;
    for (int i = 0; i < 3; ++i) {
      mu(i) = y["mu"][i].as<double>();
      REQUIRE(y["covariance"][i].size() == 3);
      for (int j = 0; j < 3; ++j) sigma(i, j) = y["covariance"][i][j].as<double>();
    }
    check_within_sampling_error(mu, sigma, test_mu(), test_sigma(), n, 5.0);
    // Full precision: the printed numbers are exactly the library's estimate.
    const Estimate e = estimate_human(read_trajectory(dir / "nominal.csv", "n"),
                                      read_trajectory(dir / "human.csv", "h"), process);
    CHECK(mu == e.mu);
    CHECK(sigma == e.sigma);
  }
  // Bad input: exit status 2, message naming the file; nothing written.
  const fs::path err = dir / "err.txt";
  const fs::path never = dir / "never.yaml";
  CHECK(run_command(fmt::format("'{}' estimate --nominal '{}' --human '{}' --output '{}' 2> '{}'",
                                UAMPC_BINARY, (dir / "nominal.csv").string(),
                                (dir / "absent.csv").string(), never.string(),
                                err.string())) == 2);
  CHECK(read_text(err).find((dir / "absent.csv").string() + ": cannot open trajectory file") !=
        std::string::npos);
  CHECK(!fs::exists(never));
  Trajectory nominal, held;
  make_recording(sample_human(HumanProcess::offset, test_mu(), test_sigma(), 10, 1), nominal, held);
  held.poses.pop_back();
  write_text(dir / "short.csv", format_trajectory(held));
  CHECK(run_command(fmt::format("'{}' estimate --nominal '{}' --human '{}' 2> '{}'", UAMPC_BINARY,
                                (dir / "nominal.csv").string(), (dir / "short.csv").string(),
                                err.string())) == 2);
  CHECK(read_text(err).find("short.csv has 10 rows") != std::string::npos);
  CHECK(run_command(fmt::format("'{}' estimate --nominal '{}' --human '{}' --process brownian 2> '{}'",
                                UAMPC_BINARY, (dir / "nominal.csv").string(),
                                (dir / "human.csv").string(), err.string())) == 2);
  CHECK(read_text(err).find("brownian") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("segments change the human's law at their steps and keep one segment's path", "[human][segments]") {
  // A single segment from step 0 is the plain process, bit for bit.
  for (auto process : {HumanProcess::random_walk, HumanProcess::offset}) {
    const HumanPath plain = sample_human(process, test_mu(), test_sigma(), 300, 17);
    const HumanPath one = sample_human(process, {HumanSegment{0, test_mu(), test_sigma()}}, 300, 17);
    CHECK(plain.h == one.h);
  }
  // A human who lifts for 20000 steps, then lowers with a smaller spread: each stretch's
  // increments have its own mean within 4 standard errors.
  const int half = 20000, T = 2 * half;
  const Vec3 lift = test_mu(), lower(0.003, -0.002, -0.004);
  const Mat3 narrow = 0.25 * test_sigma();
  const HumanPath p = sample_human(HumanProcess::random_walk,
                                   {HumanSegment{0, lift, test_sigma()}, HumanSegment{half + 1, lower, narrow}}, T, 23);
  const std::vector<Vec3> w = increments(p);  // w[t - 1] = h(t) - h(t-1) = w(t)
  const std::vector<Vec3> first(w.begin(), w.begin() + half), second(w.begin() + half, w.end());
  const Moments a = moments(first), b = moments(second);
  check_within_sampling_error(a.mean, a.cov, lift, test_sigma(), half, 4.0);
  check_within_sampling_error(b.mean, b.cov, lower, narrow, half, 4.0);
  // Up to the change the path is the one of the first segment alone.
  const HumanPath before = sample_human(HumanProcess::random_walk, lift, test_sigma(), T, 23);
  CHECK(std::equal(p.h.begin(), p.h.begin() + half + 1, before.h.begin()));
  CHECK(p.h[half + 1] != before.h[half + 1]);

  // The offset process: h(t) itself follows the segment that holds at t.
  const HumanPath o = sample_human(HumanProcess::offset,
                                   {HumanSegment{0, lift, test_sigma()}, HumanSegment{half, lower, narrow}}, T - 1, 5);
  const Moments oa = moments({o.h.begin(), o.h.begin() + half}), ob = moments({o.h.begin() + half, o.h.end()});
  check_within_sampling_error(oa.mean, oa.cov, lift, test_sigma(), half, 4.0);
  check_within_sampling_error(ob.mean, ob.cov, lower, narrow, half, 4.0);

  CHECK_THROWS_WITH(sample_human(HumanProcess::random_walk, {HumanSegment{3, lift, narrow}}, 10, 1),
                    Catch::Contains("must start at step 0"));
  CHECK_THROWS_WITH(sample_human(HumanProcess::random_walk,
                                 {HumanSegment{0, lift, narrow}, HumanSegment{5, lift, narrow}, HumanSegment{5, lift, narrow}},
                                 10, 1),
                    Catch::Contains("strictly increasing steps, got 5 after 5"));
}
