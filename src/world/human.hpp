// The human partner: the process that moves the held end of the board, its replay
// from a recording, and the estimation of mu and Sigma (paper eq. 2-4).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "world/trajectory.hpp"
#include "types.hpp"

namespace uampc {

enum class HumanProcess {
  random_walk,  // h(t+1) = h(t) + w, w ~ N(mu, Sigma)  (default; model.md decision 1)
  offset,       // h(t) = w(t), i.i.d.
};
const char* to_string(HumanProcess p);
HumanProcess parse_human_process(const std::string& name);  // throws a usage Error

// One realisation of the human offset h(0..T).
struct HumanPath {
  std::vector<Vec3> h;
};

// A factor F with F F' = sigma: the symmetric PSD square root. Throws a usage Error
// when sigma is not finite, not symmetric or has a negative eigenvalue.
Mat3 covariance_factor(const Mat3& sigma);

// Draws h(0..T) from the process with w ~ N(mu, sigma); h(0) = 0 for the random walk,
// h(0) = w(0) for the offset process. sigma must be symmetric PSD (any rank).
HumanPath sample_human(HumanProcess process, const Vec3& mu, const Mat3& sigma, int T,
                       std::uint64_t seed);

// A stretch of the run over which the human's step has one law: w(t) ~ N(mu, sigma) for
// from_step <= t < the next segment's from_step. w(t) is the step that ends at h(t) for
// the random walk (h(t) = h(t-1) + w(t), t >= 1) and h(t) itself for the offset process.
struct HumanSegment {
  int from_step = 0;
  Vec3 mu = Vec3::Zero();
  Mat3 sigma = Mat3::Zero();
  bool operator==(const HumanSegment&) const = default;
};

// The same with a mean and covariance that change: `segments` starts at from_step 0, steps
// strictly increasing. The normals are drawn as for one segment (three per step, in step
// order), so a single segment gives the path of the overload above bit for bit.
HumanPath sample_human(HumanProcess process, const std::vector<HumanSegment>& segments, int T,
                       std::uint64_t seed);

// Replay file: header t,hx,hy,hz, t = 0..T, offsets in metres. Throws a usage Error.
HumanPath read_human_path(const std::filesystem::path& file);
std::string format_human_path(const HumanPath& path);

struct Estimate {
  Vec3 mu = Vec3::Zero();
  Mat3 sigma = Mat3::Zero();
  int samples = 0;
};
// Eq. 3-4 with Bessel's correction: on the offsets D(r~(t) - r(t)) for the offset
// process, on their increments for the random walk. Throws a usage Error when the lengths
// differ, there are fewer than 2 samples, or finite poses overflow in an offset, an
// increment, the sum or the covariance (a NaN or infinite estimate); the message names
// held.name and the line of the row, "FILE:LINE" (row t on line t + 2, after the header).
Estimate estimate_human(const Trajectory& nominal, const Trajectory& held, HumanProcess process);
// The same on observed offsets h(0..T) directly; messages name the sample, "h(t)".
Estimate estimate_from_offsets(const std::vector<Vec3>& offsets, HumanProcess process);

}  // namespace uampc
