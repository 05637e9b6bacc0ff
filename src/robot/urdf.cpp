// URDF reading: the file through urdfdom, the checks it does not make, and the chain
// root -> tip folded into a ChainDescription. The only file that sees urdfdom's types.
#include "robot/urdf.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "error.hpp"
#include "suggest.hpp"

namespace uampc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// urdfdom reports through console_bridge, several lines per problem on stderr. While
// parsing, keep its first error instead so the user sees one line naming the problem.
class ParserLog : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error.empty()) first_error = text;
  }
  std::string first_error;
};

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  const auto first = s.find_first_not_of(" \t");
  const auto last = s.find_last_not_of(" \t");
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

// " (did you mean 'x'?)" for the closest name, when one is reasonably close. URDF names
// are compound ("torso_lift_joint"), so a whole missing word still counts as close.
std::string suggestion(const std::string& wanted, const std::vector<std::string>& names) {
  const int max_edits = std::max(3, static_cast<int>(wanted.size()) / 2);
  const auto best = nearest(wanted, names, max_edits);
  return best ? fmt::format(" (did you mean '{}'?)", *best) : std::string();
}

const char* joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

// A rigid transform as a rotation and a translation: cheaper to compose than an
// Isometry3d and enough for folding fixed parts of the chain.
struct Rigid {
  Mat3 r = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  void then(const Mat3& r2, const Vec3& p2) {  // *this = *this * (r2, p2)
    p += r * p2;
    r = r * r2;
  }
};

Mat3 to_matrix(const urdf::Rotation& q) {
  return Eigen::Quaterniond(q.w, q.x, q.y, q.z).toRotationMatrix();
}

// The deepest element nesting a URDF may have. urdfdom's XML parser recurses once per
// nested element and overflows the stack on deep enough input (100,000 levels crash it);
// a real URDF nests a handful of levels, so the text is refused beyond this depth before
// it reaches the parser.
constexpr int kMaxUrdfDepth = 1000;

// The deepest nesting of elements in an XML text, by a scan of its tags: comments,
// CDATA sections, processing instructions and declarations (<!DOCTYPE ...>) open nothing,
// quoted attribute values are skipped (they may hold '>' or '/'), and <a/> opens and
// closes at once. Stops counting once past `limit`. Malformed text gets some depth; the
// parser rejects it afterwards.
int xml_nesting_depth(const std::string& text, int limit) {
  int depth = 0, deepest = 0;
  const std::size_t n = text.size();
  auto skip_past = [&](std::size_t from, const char* end) {
    const std::size_t at = text.find(end, from);
    return at == std::string::npos ? n : at + std::char_traits<char>::length(end);
  };
  for (std::size_t i = text.find('<'); i < n; i = text.find('<', i)) {
    if (text.compare(i, 4, "<!--") == 0) {
      i = skip_past(i + 4, "-->");
    } else if (text.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past(i + 9, "]]>");
    } else if (text.compare(i, 2, "<?") == 0) {
      i = skip_past(i + 2, "?>");
    } else if (text.compare(i, 2, "<!") == 0) {
      i = skip_past(i + 2, ">");
    } else if (text.compare(i, 2, "</") == 0) {
      if (depth > 0) --depth;
      i = skip_past(i + 2, ">");
    } else {
      // An opening tag: to its '>' outside quotes; "/>" closes it again.
      std::size_t j = i + 1;
      char quote = 0;
      bool self_closing = false;
      for (; j < n; ++j) {
        const char ch = text[j];
        if (quote) {
          if (ch == quote) quote = 0;
        } else if (ch == '"' || ch == '\'') {
          quote = ch;
        } else if (ch == '>') {
          self_closing = text[j - 1] == '/';
          break;
        }
      }
      if (!self_closing && ++depth > deepest) {
        deepest = depth;
        if (deepest > limit) return deepest;
      }
      i = j < n ? j + 1 : n;
    }
  }
  return deepest;
}

// The URDF at `path` parsed by urdfdom, after the checks that keep bad input from it;
// throws a usage Error naming the file (missing, unreadable, too deeply nested, malformed).
urdf::ModelInterfaceSharedPtr parse_urdf_file(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw usage_error("{}: robot URDF file does not exist", file);
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw usage_error("{}: robot URDF is not a regular file", file);
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw usage_error("{}: cannot read the robot URDF", file);

  if (xml_nesting_depth(text.str(), kMaxUrdfDepth) > kMaxUrdfDepth) {
    throw usage_error("{}: malformed URDF: elements are nested more than {} deep", file, kMaxUrdfDepth);
  }

  urdf::ModelInterfaceSharedPtr model;
  {
    // console_bridge's handler is global state: one parse at a time.
    static std::mutex parse_mutex;
    std::lock_guard<std::mutex> lock(parse_mutex);
    ParserLog log;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&log);
    try {
      model = urdf::parseURDF(text.str());
    } catch (const std::exception& e) {
      if (log.first_error.empty()) log.first_error = e.what();
      model.reset();
    }
    console_bridge::useOutputHandler(previous);
    if (!model) {
      std::string why = one_line(log.first_error);
      // urdfdom's words when every link is some joint's child: say what that means.
      if (why.find("No root link found") != std::string::npos)
        why += " (every link is the child of some joint, so the joints form a cycle through the root: one link, "
               "the base, must be no joint's child)";
      throw usage_error("{}: malformed URDF: {}", file, why.empty() ? "the parser rejected it" : why);
    }
  }
  return model;
}

}  // namespace

ChainDescription read_urdf(const RobotSpec& spec) {
  const std::string file = spec.urdf.string();
  const urdf::ModelInterfaceSharedPtr model = parse_urdf_file(spec.urdf);

  // urdfdom's links hold their children by shared_ptr: in a URDF whose joints form a cycle
  // (refused below) the links of the cycle own one another and would outlive the model, a
  // leak at every refusal. Cut the links' hold on one another when the model goes, however
  // this function ends; nothing of the model is kept beyond it.
  struct CutLinks {
    const urdf::ModelInterfaceSharedPtr& model;
    ~CutLinks() {
      for (const auto& [name, link] : model->links_) link->child_links.clear();
    }
  } cut_links{model};

  std::vector<std::string> link_names, joint_names;
  for (const auto& [name, link] : model->links_) link_names.push_back(name);
  for (const auto& [name, joint] : model->joints_) joint_names.push_back(name);
  // A tree: no link is the child of two joints (urdfdom keeps one of them silently), and
  // no link is its own ancestor (urdfdom only finds the one root, and a cycle elsewhere
  // leaves a root to find).
  {
    std::map<std::string, const urdf::Joint*> parent_joint;  // child link -> the joint above it
    for (const auto& [name, joint] : model->joints_) {
      const auto [it, first] = parent_joint.emplace(joint->child_link_name, joint.get());
      if (!first) {
        throw usage_error("{}: malformed URDF: link '{}' is the child of two joints, '{}' and '{}'", file,
                          joint->child_link_name, std::min(it->second->name, name),
                          std::max(it->second->name, name));
      }
    }
    std::map<std::string, int> state;  // 1: on the walk now, 2: known to reach a root
    for (const auto& [start, joint] : parent_joint) {
      std::vector<std::string> walk;
      for (std::string link = start;;) {
        int& s = state[link];
        if (s == 2) break;
        if (s == 1) {
          throw usage_error("{}: malformed URDF: link '{}' is its own ancestor: joint '{}' makes a cycle", file,
                            link, parent_joint.at(link)->name);
        }
        s = 1;
        walk.push_back(link);
        const auto up = parent_joint.find(link);
        if (up == parent_joint.end()) break;
        link = up->second->parent_link_name;
      }
      for (const auto& link : walk) state[link] = 2;
    }
  }
  if (!model->getLink(spec.root)) {
    throw InputError::about(
        "root", fmt::format("'{}' is not a link of the URDF{}", spec.root, suggestion(spec.root, link_names)), file);
  }
  if (!model->getLink(spec.tip)) {
    throw InputError::about(
        "tip", fmt::format("'{}' is not a link of the URDF{}", spec.tip, suggestion(spec.tip, link_names)), file);
  }

  // The chain, walked up from the tip and then reversed into root -> tip order.
  // A walk through more joints than the URDF has has met one twice: a cycle, which
  // urdfdom does not reject when a link outside it is the root.
  std::vector<urdf::JointConstSharedPtr> chain;
  for (auto link = model->getLink(spec.tip); link->name != spec.root;) {
    const auto joint = link->parent_joint;
    if (!joint) {
      throw InputError::about(
          "tip", fmt::format("'{}' is not below the root '{}' in the URDF tree", spec.tip, spec.root), file);
    }
    if (chain.size() >= model->joints_.size()) {
      throw usage_error("{}: malformed URDF: the links above '{}' form a cycle through joint '{}' (parent '{}')",
                        file, spec.tip, joint->name, joint->parent_link_name);
    }
    chain.push_back(joint);
    link = model->getLink(joint->parent_link_name);
    if (!link) {
      throw usage_error("{}: malformed URDF: joint '{}' has the parent link '{}', which does not exist", file,
                        joint->name, joint->parent_link_name);
    }
  }
  std::reverse(chain.begin(), chain.end());

  // Locked joints: each must be a movable joint of this chain, locked within its limits.
  for (std::size_t i = 0; i < spec.locked.size(); ++i) {
    const LockedJoint& l = spec.locked[i];
    const auto joint = model->getJoint(l.name);
    if (!joint) {
      throw InputError::about(
          "locked", fmt::format("joint '{}' is not a joint of the URDF{}", l.name, suggestion(l.name, joint_names)),
          file);
    }
    if (std::none_of(chain.begin(), chain.end(), [&](const auto& j) { return j->name == l.name; })) {
      throw InputError::about(
          "locked", fmt::format("joint '{}' is not on the chain {} -> {}", l.name, spec.root, spec.tip), file);
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (spec.locked[k].name == l.name) {
        const auto problem = fmt::format("joint '{}' is locked twice", l.name);
        throw InputError("locked", problem, fmt::format("{}: {}", file, problem));
      }
    }
    if (!std::isfinite(l.value)) {
      throw InputError::about("locked", fmt::format("joint '{}' needs a finite value, got {}", l.name, l.value),
                              file);
    }
    const int type = joint->type;
    if (type != urdf::Joint::REVOLUTE && type != urdf::Joint::CONTINUOUS &&
        type != urdf::Joint::PRISMATIC) {
      throw InputError::about("locked",
                              fmt::format("joint '{}' is {}: only revolute, continuous and prismatic joints "
                                          "can be locked",
                                          l.name, joint_type_name(type)),
                              file);
    }
    if (type != urdf::Joint::CONTINUOUS && joint->limits &&
        (l.value < joint->limits->lower || l.value > joint->limits->upper)) {
      throw InputError::about("locked",
                              fmt::format("joint '{}' value {} is outside its limits [{}, {}]", l.name, l.value,
                                          joint->limits->lower, joint->limits->upper),
                              file);
    }
  }
  auto locked_value = [&](const std::string& name) -> const LockedJoint* {
    for (const auto& l : spec.locked) {
      if (l.name == name) return &l;
    }
    return nullptr;
  };

  // 1..kMaxJoints actuated joints; count and name them before building.
  std::vector<std::string> actuated;
  for (const auto& j : chain) {
    if (j->type == urdf::Joint::FIXED || locked_value(j->name)) continue;
    if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::CONTINUOUS &&
        j->type != urdf::Joint::PRISMATIC) {
      throw usage_error("{}: joint '{}' on the chain {} -> {} is {}: only revolute, continuous, "
                        "prismatic and fixed joints are supported",
                        file, j->name, spec.root, spec.tip, joint_type_name(j->type));
    }
    actuated.push_back(j->name);
  }
  if (actuated.empty() || actuated.size() > static_cast<std::size_t>(kMaxJoints)) {
    const auto problem =
        actuated.empty()
            ? fmt::format("{} -> {} has no actuated joint (every joint on it is fixed or locked); at least 1 is "
                          "needed: choose another robot.root or robot.tip, or unlock a joint",
                          spec.root, spec.tip)
            : fmt::format("{} -> {} has {} actuated joints ({}); at most {} are supported: lock the others with "
                          "robot.locked",
                          spec.root, spec.tip, actuated.size(), fmt::join(actuated, ", "), kMaxJoints);
    throw InputError("chain", problem, fmt::format("{}: the chain {}", file, problem));
  }

  ChainDescription d;
  d.source = spec.urdf;
  d.root = spec.root;
  d.tip = spec.tip;
  Rigid pending;  // fixed and locked motion since the last actuated joint
  for (const auto& j : chain) {
    const auto& o = j->parent_to_joint_origin_transform;
    pending.then(to_matrix(o.rotation), Vec3(o.position.x, o.position.y, o.position.z));
    if (j->type == urdf::Joint::FIXED) continue;

    Vec3 axis(j->axis.x, j->axis.y, j->axis.z);
    if (!(axis.norm() > 0.0)) throw usage_error("{}: joint '{}' has a zero axis", file, j->name);
    axis.normalize();
    const bool prismatic = j->type == urdf::Joint::PRISMATIC;

    if (const LockedJoint* l = locked_value(j->name)) {
      if (prismatic) {
        pending.then(Mat3::Identity(), l->value * axis);
      } else {
        pending.then(Eigen::AngleAxisd(l->value, axis).toRotationMatrix(), Vec3::Zero());
      }
      continue;
    }

    ChainJoint& c = d.joints.emplace_back();
    c.name = j->name;
    c.type = prismatic ? JointType::prismatic
             : j->type == urdf::Joint::CONTINUOUS ? JointType::continuous
                                                  : JointType::revolute;
    c.origin_rotation = pending.r;
    c.origin_translation = pending.p;
    c.axis = axis;
    const bool continuous = c.type == JointType::continuous;
    c.lower = continuous || !j->limits ? -kInf : j->limits->lower;
    c.upper = continuous || !j->limits ? kInf : j->limits->upper;
    c.max_velocity = j->limits ? j->limits->velocity : kInf;
    pending = Rigid{};
  }
  d.tip_rotation = pending.r;
  d.tip_translation = pending.p;
  return d;
}

UrdfTree read_urdf_tree(const std::filesystem::path& urdf) {
  const urdf::ModelInterfaceSharedPtr model = parse_urdf_file(urdf);
  UrdfTree tree;
  for (const auto& [name, link] : model->links_) tree.links.push_back(name);
  for (const auto& [name, joint] : model->joints_) tree.parent.emplace(joint->child_link_name, joint->parent_link_name);
  if (const auto root = model->getRoot()) tree.root = root->name;
  // As in read_urdf: the links' hold on one another goes with the model.
  for (const auto& [name, link] : model->links_) link->child_links.clear();
  return tree;
}

}  // namespace uampc
