#include "world/trajectory.hpp"

#include <fmt/format.h>

#include "world/numeric_csv.hpp"

namespace uampc {

namespace {
constexpr const char* kTrajectoryHeader = "t,x,y,z,roll,pitch,yaw";
}

Trajectory read_trajectory(const std::filesystem::path& file, const std::string& name) {
  Trajectory traj;
  traj.name = name;
  const auto rows = read_numeric_csv(file, kTrajectoryHeader, "trajectory");
  traj.poses.reserve(rows.size());
  for (const auto& row : rows) {
    Vec6 r;
    for (int i = 0; i < kPose; ++i) r(i) = row[static_cast<std::size_t>(i)];
    traj.poses.push_back(r);
  }
  return traj;
}

std::string format_trajectory(const Trajectory& traj) {
  std::string out = kTrajectoryHeader;
  out += '\n';
  for (std::size_t t = 0; t < traj.poses.size(); ++t) {
    const Vec6& r = traj.poses[t];
    fmt::format_to(std::back_inserter(out), "{},{},{},{},{},{},{}\n", t, r(0), r(1), r(2), r(3),
                   r(4), r(5));
  }
  return out;
}

}  // namespace uampc
