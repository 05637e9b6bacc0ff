#include "kdl_chain.hpp"

#include <algorithm>
#include <stdexcept>

#include <urdf_parser/urdf_parser.h>

namespace uampc::testing {

namespace {

KDL::Frame to_kdl(const urdf::Pose& pose) {
  const auto& q = pose.rotation;
  return KDL::Frame(KDL::Rotation::Quaternion(q.x, q.y, q.z, q.w),
                    KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

// A URDF joint as a KDL segment: the joint sits at the joint origin of the parent
// link's frame, its axis expressed in the parent frame; the segment ends in the
// child link's frame.
KDL::Segment to_segment(const urdf::Joint& j) {
  const KDL::Frame origin = to_kdl(j.parent_to_joint_origin_transform);
  const KDL::Vector axis = origin.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Segment(j.child_link_name, KDL::Joint(j.name, origin.p, axis, KDL::Joint::RotAxis),
                          origin);
    case urdf::Joint::PRISMATIC:
      return KDL::Segment(j.child_link_name,
                          KDL::Joint(j.name, origin.p, axis, KDL::Joint::TransAxis), origin);
    case urdf::Joint::FIXED:
      return KDL::Segment(j.child_link_name, KDL::Joint(j.name, KDL::Joint::Fixed), origin);
    default:
      throw std::runtime_error("joint '" + j.name + "' has a type KDL chains here do not model");
  }
}

}  // namespace

KdlChain make_kdl_chain(const std::filesystem::path& urdf, const std::string& root,
                        const std::string& tip) {
  const auto model = urdf::parseURDFFile(urdf.string());
  if (!model) throw std::runtime_error(urdf.string() + ": urdfdom could not parse the file");
  auto link = model->getLink(tip);
  if (!link || !model->getLink(root)) throw std::runtime_error("unknown root or tip link");

  std::vector<urdf::JointConstSharedPtr> joints;
  while (link->name != root) {
    if (!link->parent_joint) throw std::runtime_error(tip + " is not below " + root);
    joints.push_back(link->parent_joint);
    link = model->getLink(link->parent_joint->parent_link_name);
  }
  std::reverse(joints.begin(), joints.end());

  KdlChain out;
  for (const auto& j : joints) {
    out.chain.addSegment(to_segment(*j));
    if (j->type != urdf::Joint::FIXED) out.joint_names.push_back(j->name);
  }
  return out;
}

}  // namespace uampc::testing
