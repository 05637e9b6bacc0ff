// Test and benchmark support: an orocos-kdl chain built from the same URDF through
// urdfdom, as an independent kinematics to check uampc's own against.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <kdl/chain.hpp>

namespace uampc::testing {

// The chain root -> tip of a URDF with every movable joint as a KDL joint (locked
// joints included: the caller sets their values) and fixed joints as KDL fixed joints.
struct KdlChain {
  KDL::Chain chain;
  std::vector<std::string> joint_names;  // movable joints in chain order (KDL's q order)
};

// Throws std::runtime_error when the file does not parse or the links do not form a chain.
KdlChain make_kdl_chain(const std::filesystem::path& urdf, const std::string& root,
                        const std::string& tip);

}  // namespace uampc::testing
