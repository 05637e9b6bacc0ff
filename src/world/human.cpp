#include "world/human.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "error.hpp"
#include "world/numeric_csv.hpp"
#include "world/random.hpp"

namespace uampc {

namespace {
constexpr const char* kHumanHeader = "t,hx,hy,hz";
}

const char* to_string(HumanProcess p) {
  switch (p) {
    case HumanProcess::random_walk:
      return "random_walk";
    case HumanProcess::offset:
      return "offset";
  }
  return "random_walk";
}

HumanProcess parse_human_process(const std::string& name) {
  if (name == "random_walk") return HumanProcess::random_walk;
  if (name == "offset") return HumanProcess::offset;
  throw usage_error("unknown human process '{}' (expected random_walk or offset)", name);
}

Mat3 covariance_factor(const Mat3& sigma) {
  if (!sigma.allFinite()) throw usage_error("human covariance must be finite");
  const double scale = std::max(1.0, sigma.cwiseAbs().maxCoeff());
  if ((sigma - sigma.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    throw usage_error("human covariance must be symmetric");
  }
  // The symmetric square root V sqrt(L) V' is unique for a PSD matrix, so the draws do
  // not depend on how the eigen solver orders or signs its eigenvectors; for a diagonal
  // Sigma it is diag(sigma_i), each standard normal driving one axis. Rank deficiency
  // is fine: zero eigenvalues just contribute nothing.
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (sigma + sigma.transpose()));
  Vec3 root = eig.eigenvalues();
  for (int i = 0; i < 3; ++i) {
    if (root(i) < -1e-12 * scale) {
      throw usage_error("human covariance must be positive semidefinite (eigenvalue {})",
                        root(i));
    }
    root(i) = std::sqrt(std::max(0.0, root(i)));
  }
  return eig.eigenvectors() * root.asDiagonal() * eig.eigenvectors().transpose();
}

HumanPath sample_human(HumanProcess process, const Vec3& mu, const Mat3& sigma, int T,
                       std::uint64_t seed) {
  return sample_human(process, std::vector<HumanSegment>{HumanSegment{0, mu, sigma}}, T, seed);
}

HumanPath sample_human(HumanProcess process, const std::vector<HumanSegment>& segments, int T,
                       std::uint64_t seed) {
  if (T < 0) throw usage_error("human path needs T >= 0 steps, got {}", T);
  if (segments.empty() || segments.front().from_step != 0)
    throw usage_error("the human's segments must start at step 0");
  std::vector<Mat3> factors;
  factors.reserve(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (i > 0 && segments[i].from_step <= segments[i - 1].from_step)
      throw usage_error("the human's segments must start at strictly increasing steps, got {} after {}",
                        segments[i].from_step, segments[i - 1].from_step);
    if (!segments[i].mu.allFinite()) throw usage_error("human mean must be finite");
    factors.push_back(covariance_factor(segments[i].sigma));
  }
  NormalSampler normal(seed);
  std::size_t active = 0;
  // One step w(t) = mu + F z under the segment that holds at t, the three normals drawn in
  // axis order x, y, z.
  auto draw = [&](std::size_t t) {
    while (active + 1 < segments.size() && static_cast<std::size_t>(segments[active + 1].from_step) <= t) ++active;
    Vec3 z;
    z(0) = normal();
    z(1) = normal();
    z(2) = normal();
    return Vec3(segments[active].mu + factors[active] * z);
  };
  HumanPath path;
  path.h.resize(static_cast<std::size_t>(T) + 1);
  if (process == HumanProcess::random_walk) {
    path.h[0].setZero();
    for (std::size_t t = 1; t < path.h.size(); ++t) path.h[t] = path.h[t - 1] + draw(t);
  } else {
    for (std::size_t t = 0; t < path.h.size(); ++t) path.h[t] = draw(t);
  }
  return path;
}

HumanPath read_human_path(const std::filesystem::path& file) {
  HumanPath path;
  const auto rows = read_numeric_csv(file, kHumanHeader, "human replay");
  path.h.reserve(rows.size());
  for (const auto& row : rows) path.h.emplace_back(row[0], row[1], row[2]);
  return path;
}

std::string format_human_path(const HumanPath& path) {
  std::string out = kHumanHeader;
  out += '\n';
  for (std::size_t t = 0; t < path.h.size(); ++t) {
    const Vec3& h = path.h[t];
    fmt::format_to(std::back_inserter(out), "{},{},{},{}\n", t, h(0), h(1), h(2));
  }
  return out;
}

namespace {

// Eq. 3-4 with Bessel's correction on the samples w. Finite offsets can still overflow in
// an increment, the sum or a squared deviation (values near 1e308 of opposite signs); such
// an estimate would be NaN or infinite, so it is refused at the sample where it first
// overflows, which `where(k)` names.
template <class Where>
Estimate moments(const std::vector<Vec3>& w, HumanProcess process, const Where& where) {
  const char* sample = process == HumanProcess::offset ? "human offset" : "increment of the human offset";
  const int n = static_cast<int>(w.size());
  if (n < 2) {
    throw usage_error("estimating the human model needs at least 2 samples, got {} ({} process)",
                      n, to_string(process));
  }
  constexpr const char* kRange =
      "mu and Sigma must be finite: offsets, their increments and squared deviations must stay "
      "within +-1.7976931348623157e308";
  Estimate e;
  e.samples = n;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!w[k].allFinite())
      throw usage_error("{}: the {} overflows to [{}, {}, {}]; {}", where(k), sample, w[k](0),
                        w[k](1), w[k](2), kRange);
    e.mu += w[k];  // eq. 3
    if (!e.mu.allFinite())
      throw usage_error("{}: the sum of the samples for mu overflows; {}", where(k), kRange);
  }
  e.mu /= n;
  for (std::size_t k = 0; k < w.size(); ++k) {
    e.sigma += (w[k] - e.mu) * (w[k] - e.mu).transpose();  // eq. 4
    if (!e.sigma.allFinite())
      throw usage_error("{}: the covariance of the samples overflows; {}", where(k), kRange);
  }
  e.sigma /= (n - 1);  // Bessel's correction
  return e;
}

// Samples of w: the offsets themselves (offset process) or their increments (random
// walk), model.md decision 1. Sample k is then h(k) or h(k+1) - h(k).
std::vector<Vec3> samples_of(const std::vector<Vec3>& offsets, HumanProcess process) {
  if (process == HumanProcess::offset) return offsets;
  std::vector<Vec3> w;
  for (std::size_t t = 1; t < offsets.size(); ++t) w.push_back(offsets[t] - offsets[t - 1]);
  return w;
}

std::size_t last_row_of_sample(std::size_t k, HumanProcess process) {
  return process == HumanProcess::offset ? k : k + 1;
}

}  // namespace

Estimate estimate_from_offsets(const std::vector<Vec3>& offsets, HumanProcess process) {
  return moments(samples_of(offsets, process), process, [process](std::size_t k) {
    return process == HumanProcess::offset ? fmt::format("h({})", k)
                                           : fmt::format("h({}) - h({})", k + 1, k);
  });
}

Estimate estimate_human(const Trajectory& nominal, const Trajectory& held, HumanProcess process) {
  if (nominal.poses.size() != held.poses.size()) {
    throw usage_error("the human trajectory has {} rows but the nominal has {}; they must match",
                      held.poses.size(), nominal.poses.size());
  }
  // Row t of both files is on line t + 2, after the header.
  const auto line = [&](std::size_t t) {
    return fmt::format("{}:{} (t = {}, nominal {}:{})", held.name, t + 2, t, nominal.name, t + 2);
  };
  std::vector<Vec3> offsets;
  offsets.reserve(nominal.poses.size());
  const Mat63 D = human_map();
  for (std::size_t t = 0; t < nominal.poses.size(); ++t) {
    offsets.push_back(D.transpose() * (held.poses[t] - nominal.poses[t]));  // D'(r~ - r)
    if (!offsets.back().allFinite())
      throw usage_error("{}: the human offset D'(r~ - r) overflows; the held and nominal poses "
                        "must differ by at most 1.7976931348623157e308 per coordinate",
                        line(t));
  }
  return moments(samples_of(offsets, process), process,
                 [&](std::size_t k) { return line(last_row_of_sample(k, process)); });
}

}  // namespace uampc
