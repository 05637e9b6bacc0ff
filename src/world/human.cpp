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

Estimate estimate_from_offsets(const std::vector<Vec3>& offsets, HumanProcess process) {
  // Samples of w: the offsets themselves (offset process) or their increments
  // (random walk), model.md decision 1.
  std::vector<Vec3> w;
  if (process == HumanProcess::offset) {
    w = offsets;
  } else {
    for (std::size_t t = 1; t < offsets.size(); ++t) w.push_back(offsets[t] - offsets[t - 1]);
  }
  const int n = static_cast<int>(w.size());
  if (n < 2) {
    throw usage_error("estimating the human model needs at least 2 samples, got {} ({} process)",
                      n, to_string(process));
  }
  Estimate e;
  e.samples = n;
  for (const Vec3& x : w) e.mu += x;  // eq. 3
  e.mu /= n;
  for (const Vec3& x : w) e.sigma += (x - e.mu) * (x - e.mu).transpose();  // eq. 4
  e.sigma /= (n - 1);  // Bessel's correction
  return e;
}

Estimate estimate_human(const Trajectory& nominal, const Trajectory& held, HumanProcess process) {
  if (nominal.poses.size() != held.poses.size()) {
    throw usage_error("the human trajectory has {} rows but the nominal has {}; they must match",
                      held.poses.size(), nominal.poses.size());
  }
  std::vector<Vec3> offsets;
  offsets.reserve(nominal.poses.size());
  const Mat63 D = human_map();
  for (std::size_t t = 0; t < nominal.poses.size(); ++t) {
    offsets.push_back(D.transpose() * (held.poses[t] - nominal.poses[t]));  // D'(r~ - r)
  }
  return estimate_from_offsets(offsets, process);
}

}  // namespace uampc
