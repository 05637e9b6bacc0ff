// URDF reading: urdfdom parses the file, the checks here refuse what it lets through
// (deep nesting, cycles, a link with two parents), and the chain root -> tip is folded
// into a ChainDescription with the locked joints at their values.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "robot/description.hpp"
#include "robot/robot.hpp"

namespace uampc {

// Reads spec.urdf and the chain spec.root -> spec.tip with spec.locked held; throws a
// usage Error naming the file and the problem (missing file, malformed URDF, unknown
// root/tip, locked joint not on the chain, a chain without actuated joints or with more than kMaxJoints,
// ...), or an InputError naming the setting at fault.
ChainDescription read_urdf(const RobotSpec& spec);

// The link tree of a URDF, for choosing a chain in it: its links, each link's parent link
// (links without a parent joint absent) and the root link urdfdom finds. Throws a usage
// Error for a file read_urdf would refuse before it looks at the chain (missing, malformed).
struct UrdfTree {
  std::string root;
  std::vector<std::string> links;
  std::map<std::string, std::string> parent;
};
UrdfTree read_urdf_tree(const std::filesystem::path& urdf);

}  // namespace uampc
