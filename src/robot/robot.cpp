// The robot model: a URDF chain folded into seven joint segments at load time, so
// that forward kinematics and the Jacobian are one pass over fixed-size data.
#include "robot/robot.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <sstream>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "error.hpp"
#include "robot/trig.hpp"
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

// Rot(axis, angle) from its cosine and sine (Rodrigues), for a unit axis.
Mat3 axis_rotation(const Vec3& a, double c, double s) {
  Mat3 k;
  k << 0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0;
  return c * Mat3::Identity() + s * k + (1.0 - c) * a * a.transpose();
}

// |(a, b)| for entries of a rotation: no overflow to guard against, so no std::hypot.
inline double norm2(double a, double b) { return std::sqrt(a * a + b * b); }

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

}  // namespace

const char* to_string(BaseModel m) {
  switch (m) {
    case BaseModel::differential_drive: return "differential_drive";
    case BaseModel::unicycle: return "unicycle";
    case BaseModel::heading_only: return "heading_only";
  }
  return "unknown";
}

BaseModel parse_base_model(const std::string& name) {
  for (BaseModel m : {BaseModel::differential_drive, BaseModel::unicycle, BaseModel::heading_only}) {
    if (name == to_string(m)) return m;
  }
  throw usage_error("unknown base model '{}': expected differential_drive, unicycle or heading_only",
                    name);
}

namespace {

PlantLimits plant_limits(const RobotSpec& spec, const std::array<JointInfo, kArm>& joints) {
  PlantLimits l;
  const double v = spec.max_wheel_speed;
  l.max_input[0] = v;
  l.max_input[1] = spec.base_model == BaseModel::unicycle ? 2.0 * v / spec.track_width : v;
  for (int j = 0; j < kArm; ++j) {
    const JointInfo& info = joints[static_cast<std::size_t>(j)];
    if (info.max_velocity > 0.0) l.max_input[2 + j] = info.max_velocity;
    l.limited[static_cast<std::size_t>(j)] = !info.continuous && std::isfinite(info.lower) && std::isfinite(info.upper);
    l.lower[j] = info.lower;
    l.upper[j] = info.upper;
  }
  return l;
}

}  // namespace

Robot Robot::load(const RobotSpec& spec) {
  const std::string file = spec.urdf.string();
  std::error_code ec;
  if (!std::filesystem::exists(spec.urdf, ec)) {
    throw usage_error("{}: robot URDF file does not exist", file);
  }
  if (!std::filesystem::is_regular_file(spec.urdf, ec)) {
    throw usage_error("{}: robot URDF is not a regular file", file);
  }
  std::ifstream in(spec.urdf, std::ios::binary);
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

  if (!(spec.track_width > 0.0) || !std::isfinite(spec.track_width)) {
    throw InputError::about("track_width", fmt::format("must be a finite number > 0 (metres), got {}", spec.track_width),
                            file);
  }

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

  // Actuated joints must be exactly kArm; count and name them before building.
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
  if (actuated.size() != static_cast<std::size_t>(kArm)) {
    const auto problem =
        fmt::format("{} -> {} has {} actuated joints ({}); exactly {} are needed", spec.root, spec.tip,
                    actuated.size(),
                    actuated.empty() ? std::string("none") : fmt::format("{}", fmt::join(actuated, ", ")), kArm);
    throw InputError("chain", problem, fmt::format("{}: the chain {} (lock the others)", file, problem));
  }

  Robot robot;
  robot.spec_ = spec;
  Rigid pending;  // fixed and locked motion since the last actuated joint
  int n = 0;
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

    Segment& s = robot.segments_[n];
    s.rotation = pending.r;
    s.translation = pending.p;
    s.rotation_identity = pending.r == Mat3::Identity();
    s.axis = axis;
    s.prismatic = prismatic;
    s.axis_kind = Axis::general;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(axis[k]) == 1.0) {
        s.axis_kind = static_cast<Axis>(k);
        s.axis_sign = axis[k];
      }
    }
    JointInfo& info = robot.joints_[n];
    info.name = j->name;
    info.continuous = j->type == urdf::Joint::CONTINUOUS;
    info.lower = info.continuous || !j->limits ? -kInf : j->limits->lower;
    info.upper = info.continuous || !j->limits ? kInf : j->limits->upper;
    info.max_velocity = j->limits ? j->limits->velocity : kInf;
    pending = Rigid{};
    ++n;
  }
  robot.tip_rotation_ = pending.r;
  robot.tip_translation_ = pending.p;
  robot.tip_rotation_identity_ = pending.r == Mat3::Identity();
  robot.limits_ = plant_limits(spec, robot.joints_);
  return robot;
}

int Robot::joint_index(const std::string& name) const {
  for (int i = 0; i < kArm; ++i) {
    if (joints_[i].name == name) return i;
  }
  return -1;
}

Mat3 Robot::Frames::tip_rotation() const {
  Mat3 r;
  r << tip_x.head<3>(), tip_y.head<3>(), tip_z.head<3>();
  return r;
}

// World frame: base_link at (x_b, y_b, 0), turned by psi about z; then the chain.
// The running frame is four padded columns (rotation x, y, z and the origin) that
// stay in registers; a joint about a frame axis changes two of them.
void Robot::forward(const RobotState& x, Frames& f) const {
  // All the trigonometry first, as one branch-free batch (a prismatic joint's pair is
  // computed and not used).
  std::array<double, kTheta> c, s;
  sincos_batch<kTheta>(x.theta.data(), s.data(), c.data());
  f.heading_cos = c[0];
  f.heading_sin = s[0];

  Col ex(c[0], s[0], 0.0, 0.0), ey(-s[0], c[0], 0.0, 0.0), ez(0.0, 0.0, 1.0, 0.0);
  Col p(x.base[0], x.base[1], 0.0, 0.0);
  // (ex ey ez) * m: the frame turned by a fixed rotation m.
  auto turn = [&](const Mat3& m) __attribute__((always_inline)) {
    const Col nx = m(0, 0) * ex + m(1, 0) * ey + m(2, 0) * ez;
    const Col ny = m(0, 1) * ex + m(1, 1) * ey + m(2, 1) * ez;
    const Col nz = m(0, 2) * ex + m(1, 2) * ey + m(2, 2) * ez;
    ex = nx, ey = ny, ez = nz;
  };
  // Rotation by (c, s) about frame axis a -> b (z: x -> y, x: y -> z, y: z -> x).
  auto spin = [](Col& a, Col& b, double ci, double si) __attribute__((always_inline)) {
    const Col na = ci * a + si * b;
    b = ci * b - si * a;
    a = na;
  };
  for (int i = 0; i < kArm; ++i) {
    const Segment& g = segments_[i];
    const Vec3& t = g.translation;
    p += t[0] * ex + t[1] * ey + t[2] * ez;
    if (!g.rotation_identity) turn(g.rotation);

    const double sign = g.axis_sign;
    Col& axis = f.joint_axis[i];
    switch (g.axis_kind) {
      case Axis::x: axis = sign * ex; break;
      case Axis::y: axis = sign * ey; break;
      case Axis::z: axis = sign * ez; break;
      case Axis::general: axis = g.axis[0] * ex + g.axis[1] * ey + g.axis[2] * ez; break;
    }
    if (g.prismatic) p += x.theta[i + 1] * axis;
    f.joint_position[i] = p;
    if (g.prismatic) continue;
    const double ci = c[i + 1];
    const double si = sign * s[i + 1];
    switch (g.axis_kind) {
      case Axis::x: spin(ey, ez, ci, si); break;
      case Axis::y: spin(ez, ex, ci, si); break;
      case Axis::z: spin(ex, ey, ci, si); break;
      case Axis::general: turn(axis_rotation(g.axis, ci, s[i + 1])); break;
    }
  }
  const Vec3& t = tip_translation_;
  p += t[0] * ex + t[1] * ey + t[2] * ez;
  if (!tip_rotation_identity_) turn(tip_rotation_);
  f.tip_x = ex;
  f.tip_y = ey;
  f.tip_z = ez;
  f.tip_position = p;
}

namespace {
// URDF RPY of the rotation with columns ex, ey, ez (their fourth entries unused), given
// cos(pitch) = |(ex[0], ex[1])|, which the Jacobian needs too.
template <class Column>
[[gnu::always_inline]] inline Vec3 rpy_of_columns(const Column& ex, const Column& ey,
                                                  const Column& ez, double cos_pitch) {
  constexpr double pi = std::numbers::pi;
  const double y[4] = {ey[2], -ex[2], ex[1], 0.0};
  const double x[4] = {ez[2], cos_pitch, ex[0], 1.0};
  double a[4];
  atan2_batch<4>(y, x, a);
  Vec3 rpy(a[0], a[1], a[2]);
  if (rpy[0] == -pi) rpy[0] = pi;
  if (rpy[2] == -pi) rpy[2] = pi;
  return rpy + Vec3::Zero();  // -0 + 0 = +0: no "-0" in printed poses
}
}  // namespace

Vec3 rotation_to_rpy(const Mat3& r) {
  const Vec3 ex = r.col(0), ey = r.col(1), ez = r.col(2);
  return rpy_of_columns(ex, ey, ez, norm2(ex[0], ex[1]));
}

Vec6 Robot::pose(const RobotState& x) const {
  Frames f;
  forward(x, f);
  const Col& p = f.tip_position;
  const Vec3 rpy = rpy_of_columns(f.tip_x, f.tip_y, f.tip_z, norm2(f.tip_x[0], f.tip_x[1]));
  Vec6 s;
  s << p[0], p[1], p[2], rpy[0], rpy[1], rpy[2];
  return s;
}

Eigen::Isometry3d Robot::tip_transform(const RobotState& x) const {
  Frames f;
  forward(x, f);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = f.tip_rotation();
  t.translation() = f.tip_position.head<3>();
  return t;
}

void Robot::pose_and_jacobian(const RobotState& x, Vec6& s, Mat69& jac) const {
  Frames f;
  forward(x, f);
  const Col& ex = f.tip_x;  // first column of the tip rotation r
  const Col& p = f.tip_position;
  // cos(pitch) = |(r00, r10)|, for the pitch angle and for E^-1 below.
  const double cp2 = ex[0] * ex[0] + ex[1] * ex[1];
  const double cp = std::sqrt(cp2);
  const Vec3 rpy = rpy_of_columns(ex, f.tip_y, f.tip_z, cp);
  s << p[0], p[1], p[2], rpy[0], rpy[1], rpy[2];

  // omega = E(rpy) d(rpy)/dt (ZYX); E^-1 from the rotation itself, no extra trig:
  // cos(yaw), sin(yaw) = (r00, r10) / cos(pitch), sin(pitch) = -r20.
  // ky = cos(yaw) / cos(pitch) = r00 / cos^2(pitch), kx likewise: no square root on
  // their way, so they are not one sqrt and two divisions deep.
  const double inv_cp2 = 1.0 / cp2, inv_cp = 1.0 / cp;
  const double cy = ex[0] * inv_cp, sy = ex[1] * inv_cp, sp = -ex[2];
  const double ky = ex[0] * inv_cp2, kx = ex[1] * inv_cp2;
  // Angular-velocity column (wx, wy, wz) -> RPY-rate column.
  auto set_column = [&](int col, const Vec3& lin, double wx, double wy, double wz) {
    jac(0, col) = lin[0];
    jac(1, col) = lin[1];
    jac(2, col) = lin[2];
    const double droll = ky * wx + kx * wy;
    jac(3, col) = droll;
    jac(4, col) = -sy * wx + cy * wy;
    jac(5, col) = wz + sp * droll;
  };

  for (int i = 0; i < kArm; ++i) {
    const Col& z = f.joint_axis[i];
    if (segments_[i].prismatic) {
      set_column(i + 2, z.head<3>(), 0.0, 0.0, 0.0);
    } else {
      const Col d = p - f.joint_position[i];  // z x d, written out for the padded vectors
      const Vec3 lin(z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]);
      set_column(i + 2, lin, z[0], z[1], z[2]);
    }
  }

  // Base: the heading turns the whole robot about the vertical through (x_b, y_b);
  // the forward speed moves it along the heading.
  const Vec3 turn(-(p[1] - x.base[1]), p[0] - x.base[0], 0.0);
  const Vec3 drive(f.heading_cos, f.heading_sin, 0.0);
  const double w_inv = 1.0 / spec_.track_width;
  switch (spec_.base_model) {
    case BaseModel::differential_drive:  // v = (v_a + v_b)/2, dpsi = (v_b - v_a)/W
      set_column(0, 0.5 * drive - w_inv * turn, 0.0, 0.0, -w_inv);
      set_column(1, 0.5 * drive + w_inv * turn, 0.0, 0.0, w_inv);
      break;
    case BaseModel::unicycle:  // u = [v, dpsi]
      set_column(0, drive, 0.0, 0.0, 0.0);
      set_column(1, turn, 0.0, 0.0, 1.0);
      break;
    case BaseModel::heading_only:  // dpsi = (v_b - v_a)/W, no translation
      set_column(0, -w_inv * turn, 0.0, 0.0, -w_inv);
      set_column(1, w_inv * turn, 0.0, 0.0, w_inv);
      break;
  }
}

namespace {
// sin(x)/x, accurate near 0.
double sinc(double x) {
  if (std::abs(x) < 1e-4) return 1.0 - x * x / 6.0;
  return std::sin(x) / x;
}
}  // namespace

// model.md step 3: the input is held over tau; joint rates integrate exactly, and the
// base runs along its arc. The arc is written with half-angle products,
//   sin(psi + tau w) - sin psi =  2 cos(psi + tau w/2) sin(tau w/2),
//   cos(psi + tau w) - cos psi = -2 sin(psi + tau w/2) sin(tau w/2),
// which equals model.md's v/w form and stays accurate as w -> 0 (straight line).
RobotState Robot::step(const RobotState& x, const Vec9& u, double tau) const {
  double v = 0.0, w = 0.0;
  switch (spec_.base_model) {
    case BaseModel::differential_drive:
      v = 0.5 * (u[0] + u[1]);
      w = (u[1] - u[0]) / spec_.track_width;
      break;
    case BaseModel::unicycle:
      v = u[0];
      w = u[1];
      break;
    case BaseModel::heading_only:
      w = (u[1] - u[0]) / spec_.track_width;
      break;
  }
  RobotState next = x;
  const double half = 0.5 * tau * w;
  const double mid = x.theta[0] + half;
  const double distance = v * tau * sinc(half);
  next.base[0] += distance * std::cos(mid);
  next.base[1] += distance * std::sin(mid);
  next.theta[0] += tau * w;
  next.theta.tail<kArm>() += tau * u.tail<kArm>();
  return next;
}

RobotState Robot::step_within_limits(const RobotState& x, const Vec9& u, double tau, Vec9& applied) const {
  applied = u.cwiseMax(-limits_.max_input).cwiseMin(limits_.max_input);
  for (int j = 0; j < kArm; ++j) {
    if (!limits_.limited[static_cast<std::size_t>(j)]) continue;
    // A joint that reaches its limit within the step stops there: its mean rate over the
    // step is what moved it to the limit.
    const double q = x.theta[1 + j];
    const double next = q + tau * applied[2 + j];
    if (next > limits_.upper[j]) applied[2 + j] = (limits_.upper[j] - q) / tau;
    else if (next < limits_.lower[j]) applied[2 + j] = (limits_.lower[j] - q) / tau;
    else continue;
  }
  RobotState next = step(x, applied, tau);
  // q + tau (limit - q) / tau may round past the limit: the limit is exact.
  for (int j = 0; j < kArm; ++j) {
    if (!limits_.limited[static_cast<std::size_t>(j)]) continue;
    next.theta[1 + j] = std::clamp(next.theta[1 + j], limits_.lower[j], limits_.upper[j]);
  }
  return next;
}

Vec6 pose_difference(const Vec6& a, const Vec6& b) {
  Vec6 d = a - b;
  for (int i = 3; i < 6; ++i) d[i] = wrap_angle(d[i]);
  return d;
}

}  // namespace uampc
