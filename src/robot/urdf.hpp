// URDF reading: urdfdom parses the file, the checks here refuse what it lets through
// (deep nesting, cycles, a link with two parents), and the chain root -> tip is folded
// into a ChainDescription with the locked joints at their values.
#pragma once

#include "robot/description.hpp"
#include "robot/robot.hpp"

namespace uampc {

// Reads spec.urdf and the chain spec.root -> spec.tip with spec.locked held; throws a
// usage Error naming the file and the problem (missing file, malformed URDF, unknown
// root/tip, locked joint not on the chain, a chain without actuated joints or with more than kMaxJoints,
// ...), or an InputError naming the setting at fault.
ChainDescription read_urdf(const RobotSpec& spec);

}  // namespace uampc
