// Trajectory files: CSV with header t,x,y,z,roll,pitch,yaw, one row per step r(0..T).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "types.hpp"

namespace uampc {

struct Trajectory {
  std::string name;
  std::vector<Vec6> poses;  // r(0..T)
  int steps() const { return static_cast<int>(poses.size()) - 1; }  // T
  // r(t), holding the last sample beyond the end (model.md).
  const Vec6& at(int t) const {
    return poses[static_cast<std::size_t>(t < steps() ? t : steps())];
  }
};

// Throws a usage Error naming the file and line: missing file, wrong header, a row
// with the wrong number of fields, non-numeric or non-finite values, t not 0,1,2,...
Trajectory read_trajectory(const std::filesystem::path& file, const std::string& name);
std::string format_trajectory(const Trajectory& traj);

}  // namespace uampc
