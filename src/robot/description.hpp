// The robot description apart from any file format: the serial chain from the root link
// to the tip link with its fixed and locked joints folded away, so that what remains is
// one entry per actuated joint. robot/urdf.cpp reads it from a URDF; the kinematics
// (Robot::from_description) and a physics plant build their models from it.
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "types.hpp"

namespace uampc {

enum class JointType : unsigned char { revolute, continuous, prismatic };

// One actuated joint: the fixed transform from the previous actuated joint's moving frame
// (or the root) to this joint's frame, then the joint's own motion about or along `axis`.
struct ChainJoint {
  std::string name;
  JointType type = JointType::revolute;
  Mat3 origin_rotation = Mat3::Identity();  // parent -> joint frame
  Vec3 origin_translation = Vec3::Zero();   // in the parent frame
  Vec3 axis = Vec3::UnitZ();                // unit, in the joint frame
  // Position limits (rad or m); -inf, +inf for a continuous joint or one without limits.
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  // Velocity limit (rad/s or m/s) as written; 0 means none (a URDF convention), +inf
  // when there is no limit at all.
  double max_velocity = std::numeric_limits<double>::infinity();
};

struct ChainDescription {
  std::filesystem::path source;  // where it was read from, for messages ("" when built in code)
  std::string root, tip;         // link names
  std::vector<ChainJoint> joints;  // root -> tip order
  // After the last actuated joint: the fixed transform to the tip frame.
  Mat3 tip_rotation = Mat3::Identity();
  Vec3 tip_translation = Vec3::Zero();
};

}  // namespace uampc
