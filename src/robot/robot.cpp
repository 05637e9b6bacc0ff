// The kinematics: a ChainDescription (robot/description.hpp) turned into n joint segments,
// so that forward kinematics and the Jacobian are one pass over fixed-size data; and the
// plant step. URDF reading is robot/urdf.cpp.
#include "robot/robot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "error.hpp"
#include "robot/trig.hpp"
#include "robot/urdf.hpp"

namespace uampc {

namespace {

// Rot(axis, angle) from its cosine and sine (Rodrigues), for a unit axis.
Mat3 axis_rotation(const Vec3& a, double c, double s) {
  Mat3 k;
  k << 0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0;
  return c * Mat3::Identity() + s * k + (1.0 - c) * a * a.transpose();
}

// |(a, b)| for entries of a rotation: no overflow to guard against, so no std::hypot.
inline double norm2(double a, double b) { return std::sqrt(a * a + b * b); }

}  // namespace

const char* to_string(BaseModel m) {
  switch (m) {
    case BaseModel::differential_drive: return "differential_drive";
    case BaseModel::unicycle: return "unicycle";
    case BaseModel::heading_only: return "heading_only";
    case BaseModel::fixed: return "fixed";
    case BaseModel::holonomic: return "holonomic";
  }
  return "unknown";
}

BaseModel parse_base_model(const std::string& name) {
  for (BaseModel m : {BaseModel::differential_drive, BaseModel::unicycle, BaseModel::heading_only, BaseModel::fixed,
                      BaseModel::holonomic}) {
    if (name == to_string(m)) return m;
  }
  throw usage_error(
      "unknown base model '{}': expected differential_drive, unicycle, heading_only, fixed or holonomic", name);
}

int base_inputs(BaseModel m) {
  switch (m) {
    case BaseModel::fixed: return 0;
    case BaseModel::holonomic: return 3;
    default: return 2;
  }
}

namespace {

PlantLimits plant_limits(const RobotSpec& spec, const RobotDims& dims, const std::array<JointInfo, kMaxJoints>& joints) {
  PlantLimits l;
  constexpr double inf = std::numeric_limits<double>::infinity();
  l.max_input = VecU::Constant(dims.inputs(), inf);
  l.lower = VecJ::Constant(dims.joints, -inf);
  l.upper = VecJ::Constant(dims.joints, inf);
  const double v = spec.max_wheel_speed;
  const double turn = 2.0 * v / spec.track_width;
  switch (spec.base_model) {
    case BaseModel::fixed: break;
    case BaseModel::unicycle: l.max_input[0] = v, l.max_input[1] = turn; break;
    case BaseModel::holonomic: l.max_input[0] = v, l.max_input[1] = v, l.max_input[2] = turn; break;
    default: l.max_input[0] = v, l.max_input[1] = v; break;
  }
  const int b = dims.base;
  for (int j = 0; j < dims.joints; ++j) {
    const JointInfo& info = joints[static_cast<std::size_t>(j)];
    if (info.max_velocity > 0.0) l.max_input[b + j] = info.max_velocity;
    l.limited[static_cast<std::size_t>(j)] = !info.continuous && std::isfinite(info.lower) && std::isfinite(info.upper);
    l.lower[j] = info.lower;
    l.upper[j] = info.upper;
  }
  return l;
}

}  // namespace

Robot Robot::from_description(const ChainDescription& d, const RobotSpec& spec) {
  const std::string file = d.source.string();
  if (!(spec.track_width > 0.0) || !std::isfinite(spec.track_width)) {
    throw InputError::about("track_width", fmt::format("must be a finite number > 0 (metres), got {}", spec.track_width),
                            file);
  }
  if (d.joints.empty() || d.joints.size() > static_cast<std::size_t>(kMaxJoints)) {
    const std::string problem =
        d.joints.empty()
            ? fmt::format("{} -> {} has no actuated joint; at least 1 is needed (at most {})", d.root, d.tip, kMaxJoints)
            : fmt::format("{} -> {} has {} actuated joints; at most {} are supported", d.root, d.tip, d.joints.size(),
                          kMaxJoints);
    throw InputError("chain", problem, fmt::format("{}{}the chain {}", file, file.empty() ? "" : ": ", problem));
  }
  Robot robot;
  robot.spec_ = spec;
  robot.dims_ = RobotDims{base_inputs(spec.base_model), static_cast<int>(d.joints.size())};
  for (int n = 0; n < robot.dims_.joints; ++n) {
    const ChainJoint& j = d.joints[static_cast<std::size_t>(n)];
    if (!(std::abs(j.axis.norm() - 1.0) < 1e-12)) {
      throw usage_error("{}{}joint '{}' needs a unit axis, got ({}, {}, {})", file, file.empty() ? "" : ": ", j.name,
                        j.axis[0], j.axis[1], j.axis[2]);
    }
    Segment& s = robot.segments_[n];
    s.rotation = j.origin_rotation;
    s.translation = j.origin_translation;
    s.rotation_identity = j.origin_rotation == Mat3::Identity();
    s.axis = j.axis;
    s.prismatic = j.type == JointType::prismatic;
    s.axis_kind = Axis::general;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(j.axis[k]) == 1.0) {
        s.axis_kind = static_cast<Axis>(k);
        s.axis_sign = j.axis[k];
      }
    }
    JointInfo& info = robot.joints_[n];
    info.name = j.name;
    info.continuous = j.type == JointType::continuous;
    info.lower = j.lower;
    info.upper = j.upper;
    info.max_velocity = j.max_velocity;
  }
  robot.tip_rotation_ = d.tip_rotation;
  robot.tip_translation_ = d.tip_translation;
  robot.tip_rotation_identity_ = d.tip_rotation == Mat3::Identity();
  robot.limits_ = plant_limits(spec, robot.dims_, robot.joints_);
  return robot;
}

RobotState Robot::rest_state() const {
  RobotState x;
  x.theta = VecQ::Zero(dims_.theta());
  return x;
}

void Robot::check_state(const RobotState& x) const {
  if (x.theta.size() != dims_.theta()) {
    throw usage_error("the robot state holds {} values of theta, the robot {} (the heading and {} joints)",
                      x.theta.size(), dims_.theta(), dims_.joints);
  }
}

Robot Robot::load(const RobotSpec& spec) { return from_description(read_urdf(spec), spec); }

int Robot::joint_index(const std::string& name) const {
  for (int i = 0; i < dims_.joints; ++i) {
    if (joints_[static_cast<std::size_t>(i)].name == name) return i;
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
template <int N>
void Robot::forward_n(const RobotState& x, Frames& f) const {
  // All the trigonometry first, as one branch-free batch (a prismatic joint's pair is
  // computed and not used). Pairs: an odd count gets a zero beside it.
  constexpr int kPairs = N == Eigen::Dynamic ? kMaxTheta + 1 : (N + 2) / 2 * 2;
  const int n = N == Eigen::Dynamic ? dims_.joints : N;
  std::array<double, kPairs> c, s;
  if constexpr (N != Eigen::Dynamic && (N + 1) % 2 == 0) {
    sincos_batch<kPairs>(x.theta.data(), s.data(), c.data());
  } else {
    std::array<double, kPairs> th{};
    std::copy_n(x.theta.data(), n + 1, th.data());
    if constexpr (N == Eigen::Dynamic) {
      for (int i = 0; i <= n; i += 2) sincos_batch<2>(th.data() + i, s.data() + i, c.data() + i);
    } else {
      sincos_batch<kPairs>(th.data(), s.data(), c.data());
    }
  }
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
  for (int i = 0; i < n; ++i) {
    const Segment& g = segments_[static_cast<std::size_t>(i)];
    const Vec3& t = g.translation;
    p += t[0] * ex + t[1] * ey + t[2] * ez;
    if (!g.rotation_identity) turn(g.rotation);

    const double sign = g.axis_sign;
    Col& axis = f.joint_axis[static_cast<std::size_t>(i)];
    switch (g.axis_kind) {
      case Axis::x: axis = sign * ex; break;
      case Axis::y: axis = sign * ey; break;
      case Axis::z: axis = sign * ez; break;
      case Axis::general: axis = g.axis[0] * ex + g.axis[1] * ey + g.axis[2] * ez; break;
    }
    if (g.prismatic) p += x.theta[i + 1] * axis;
    f.joint_position[static_cast<std::size_t>(i)] = p;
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

// The chains with a pass of their own (the Fetch's 7, the common arms' 6 and 8); any other
// length runs the bounded loop.
void Robot::forward(const RobotState& x, Frames& f) const {
  switch (dims_.joints) {
    case 7: return forward_n<7>(x, f);
    case 6: return forward_n<6>(x, f);
    case 8: return forward_n<8>(x, f);
    default: return forward_n<Eigen::Dynamic>(x, f);
  }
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

void Robot::pose_and_jacobian(const RobotState& x, Vec6& s, Mat6U& jac) const {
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

  jac.resize(6, dims_.inputs());
  const int b = dims_.base;
  for (int i = 0; i < dims_.joints; ++i) {
    const auto I = static_cast<std::size_t>(i);
    const Col& z = f.joint_axis[I];
    if (segments_[I].prismatic) {
      set_column(i + b, z.head<3>(), 0.0, 0.0, 0.0);
    } else {
      const Col d = p - f.joint_position[I];  // z x d, written out for the padded vectors
      const Vec3 lin(z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]);
      set_column(i + b, lin, z[0], z[1], z[2]);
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
    case BaseModel::holonomic: {  // u = [v_x, v_y, dpsi], the velocity in the base frame
      const Vec3 left(-f.heading_sin, f.heading_cos, 0.0);
      set_column(0, drive, 0.0, 0.0, 0.0);
      set_column(1, left, 0.0, 0.0, 0.0);
      set_column(2, turn, 0.0, 0.0, 1.0);
      break;
    }
    case BaseModel::fixed: break;  // no base columns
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
// A holonomic base's velocity (v_x, v_y) is held in the base frame while it turns at w, so
// it runs along the same arc turned by the velocity's own angle: the displacement is
// tau sinc(tau w / 2) R(psi + tau w / 2) (v_x, v_y).
RobotState Robot::step(const RobotState& x, const VecU& u, double tau) const {
  double v = 0.0, w = 0.0, v_left = 0.0;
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
    case BaseModel::holonomic:
      v = u[0];
      v_left = u[1];
      w = u[2];
      break;
    case BaseModel::fixed: {  // the joints only: the base has nothing to move
      RobotState next = x;
      next.theta.tail(dims_.joints) += tau * u.tail(dims_.joints);
      return next;
    }
  }
  RobotState next = x;
  const double half = 0.5 * tau * w;
  const double mid = x.theta[0] + half;
  if (spec_.base_model == BaseModel::holonomic) {
    const double arc = tau * sinc(half);
    const double c = std::cos(mid), s = std::sin(mid);
    next.base[0] += arc * (v * c - v_left * s);
    next.base[1] += arc * (v * s + v_left * c);
  } else {
    const double distance = v * tau * sinc(half);
    next.base[0] += distance * std::cos(mid);
    next.base[1] += distance * std::sin(mid);
  }
  next.theta[0] += tau * w;
  next.theta.tail(dims_.joints) += tau * u.tail(dims_.joints);
  return next;
}

RobotState Robot::step_within_limits(const RobotState& x, const VecU& u, double tau, VecU& applied) const {
  applied = u.cwiseMax(-limits_.max_input).cwiseMin(limits_.max_input);
  const int b = dims_.base;
  for (int j = 0; j < dims_.joints; ++j) {
    if (!limits_.limited[static_cast<std::size_t>(j)]) continue;
    // A joint that reaches its limit within the step stops there: its mean rate over the
    // step is what moved it to the limit.
    const double q = x.theta[1 + j];
    const double next = q + tau * applied[b + j];
    if (next > limits_.upper[j]) applied[b + j] = (limits_.upper[j] - q) / tau;
    else if (next < limits_.lower[j]) applied[b + j] = (limits_.lower[j] - q) / tau;
    else continue;
  }
  RobotState next = step(x, applied, tau);
  // q + tau (limit - q) / tau may round past the limit: the clamp keeps every joint within
  // its range, never past it (a joint stopped short of its limit by rounding stays there).
  for (int j = 0; j < dims_.joints; ++j) {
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

