// The `mujoco` plant: the robot as a rigid-body model in MuJoCo (docs/physics.md). The
// controller's input is a set of velocity commands: each arm joint's rate goes to that
// joint's velocity servo, and the base's two inputs become a forward speed along the
// heading and a turn rate, each held by a servo on the planar base (x, y, heading), with a
// third servo holding the sideways speed at 0 (a differential drive does not slide). Every
// servo's force is kv (command - velocity) within its force limit.
//
// One control step holds the commands over tau in tau / timestep physics steps. Each
// physics step is semi-implicit Euler: the servos' and the joint damping's dependence on
// the velocity is taken at the end of the step, so that stiff servos stay stable at a
// coarse timestep, and a servo at its force limit has no such dependence (its force is the
// limit). MuJoCo 2.2.2's own implicit integrator keeps the dependence of a clamped servo,
// which makes a saturated servo push with less than its limit; hence the step here.
//
// With robot.mujoco.coupling: spring the human's hand (the loop's r + D h, given before
// each step through human_moves) pulls the tip through a spring-damper, and the force is
// reported per step (docs/physics.md, "The human coupled through the board").
#include "plants/mujoco.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "error.hpp"
#include "plants/plant.hpp"

namespace uampc {

namespace {

// The plant steps the Fetch's shape only for now: a two-input base (differential_drive,
// unicycle, heading_only) and a chain of 7 hinge joints; load_model refuses any other.
constexpr int kArm = 7;
constexpr int kTheta = 1 + kArm;
constexpr int kMaxDof = 16;  // the Fetch model has 10; a model with more is refused
constexpr int kBaseServos = 3;
constexpr int kServos = kBaseServos + kArm;
// The physics steps between two looks at the stop flag within a control step (a power of
// two less one: a mask).
constexpr std::int64_t kStopCheckMask = 1023;
using DofMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, kMaxDof, kMaxDof>;
using DofVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;

// MuJoCo reports numerical trouble in mjData::warning, which the plant checks after every
// step; its default handler would also print and write a log file.
void quiet_warning(const char*) {}

// MuJoCo's errors. MuJoCo 2.2.2 reports a fatal error (a stack overflow when a model's
// <size nstack> is too small for its constraints, memory it cannot allocate) through
// mju_error, which calls mju_user_error and must not continue after it: its default
// handler prints "Press Enter to exit", waits on stdin, writes MUJOCO_LOG.TXT and exits;
// a handler that returned would let MuJoCo go on with broken state (mj_stackAlloc hands
// out memory past the stack). So the handler jumps (longjmp) back to the guard around the
// plant's MuJoCo call that failed, which throws a run Error with MuJoCo's message; the
// mjData is in no state to continue and is reset (mj_resetData) before any further use.
// This is the way MuJoCo 2.2.2's own model compiler leaves its errors (its handler
// longjmps too), and it is defined in C++: the frames the jump skips are MuJoCo's (C) and
// the handler's, none holding an object with a destructor, and the guard's own frame holds
// nothing that the jump could leave stale. Every call of the plant's that can reach
// mju_error (mj_makeData, mj_resetData, mj_kinematics, mj_forward) runs in a guard; the
// guard is per thread, as each worker steps its own mjData.
struct ErrorGuard {
  std::jmp_buf jump;
  char message[512];
};
thread_local ErrorGuard* t_guard = nullptr;

void on_mujoco_error(const char* message) {
  if (ErrorGuard* g = t_guard) {
    std::snprintf(g->message, sizeof g->message, "%s", message ? message : "(no message)");
    std::longjmp(g->jump, 1);
  }
  // Outside every guard (no call of the plant's is): MuJoCo must not continue either, and
  // an exception is the one way left (Debian's libmujoco has unwind tables throughout).
  throw run_error("MuJoCo: {}", message ? message : "(no message)");
}

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = quiet_warning;
    mju_user_error = on_mujoco_error;
  });
}

// Runs call() (a MuJoCo call on plain pointers) so that a MuJoCo error throws a run Error
// naming `what` instead of ending the process. Not inlined: the frame that calls setjmp
// holds nothing but the guard.
template <typename Call>
[[gnu::noinline]] void guarded(const char* what, const Call& call) {
  ErrorGuard guard;
  ErrorGuard* const outer = t_guard;
  t_guard = &guard;
  if (setjmp(guard.jump) != 0) {
    t_guard = outer;
    throw run_error("MuJoCo failed in {}: {}", what, guard.message);
  }
  call();
  t_guard = outer;
}

// The names of MuJoCo 2.2.2's warnings (mjtWarning, mjdata.h).
const char* warning_name(int i) {
  static constexpr const char* kNames[] = {
      "a (near) singular inertia matrix", "too many contacts",      "too many constraints (the model's <size njmax>)",
      "too many visual geoms",            "a bad number in qpos",   "a bad number in qvel",
      "a bad number in qacc",             "a bad number in ctrl"};
  static_assert(std::size(kNames) == mjNWARNING);
  return i >= 0 && i < mjNWARNING ? kNames[i] : "an unknown warning";
}

std::string model_error(const std::filesystem::path& file, const std::string& problem) {
  return fmt::format("robot.mujoco.model: {}: {}", file.string(), problem);
}

}  // namespace

class MujocoModel {
 public:
  struct Deleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  std::unique_ptr<mjModel, Deleter> model;
  std::filesystem::path file;
  BaseModel base_model = BaseModel::differential_drive;
  double track_width = 0.0;
  // qpos and dof addresses of x, y, heading, then the arm joints in the kinematics' order.
  std::array<int, kArm + 3> qpos{}, dof{};
  // The servos: forward, lateral, turn, then one per arm joint in the kinematics' order.
  std::array<int, kServos> servo{};
  std::array<double, kServos> kv{}, limit{};
  int site = -1;
};

namespace {

std::string object_name(const mjModel* m, mjtObj type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name && *name ? std::string(name) : fmt::format("#{} (unnamed)", id);
}

const char* joint_type(int type) {
  switch (type) {
    case mjJNT_FREE: return "free";
    case mjJNT_BALL: return "ball";
    case mjJNT_SLIDE: return "slide";
    default: return "hinge";
  }
}

// The joints between the world and the end-effector site are exactly the description's
// chain: base_x, base_y, base_yaw, then the arm's joints in the chain's order. Another
// joint there (a hinge, a slide, ...) would move the tip without the kinematics knowing,
// and the cost would be scored on a pose that is not MuJoCo's tip. Joints off that path (a
// finger beyond the tip's body, a head) do not move the tip and are allowed.
void check_chain(const MujocoModel& mm, const Robot& kinematics, const RobotSpec& spec,
                 const std::array<int, kArm>& arm_joints) {
  const mjModel* m = mm.model.get();
  std::vector<int> bodies;  // from the site's body up to the world's child
  for (int b = m->site_bodyid[mm.site]; b > 0; b = m->body_parentid[b]) bodies.push_back(b);
  std::reverse(bodies.begin(), bodies.end());
  std::vector<int> path;  // the joints on them, world first, each body's in file order
  for (const int b : bodies)
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) path.push_back(j);
  std::vector<int> expected = {mj_name2id(m, mjOBJ_JOINT, "base_x"), mj_name2id(m, mjOBJ_JOINT, "base_y"),
                               mj_name2id(m, mjOBJ_JOINT, "base_yaw")};
  expected.insert(expected.end(), arm_joints.begin(), arm_joints.end());
  const auto& file = mm.file;
  for (const int j : path) {
    if (std::find(expected.begin(), expected.end(), j) != expected.end()) continue;
    throw usage_error("{}", model_error(file, fmt::format("the {} joint '{}' (body '{}') lies between the root and the "
                                                           "site 'end_effector' but is not a joint of the chain {} -> {} "
                                                           "of {}: the model must describe the same chain (base_x, "
                                                           "base_y, base_yaw, then the arm's joints)",
                                                           joint_type(m->jnt_type[j]), object_name(m, mjOBJ_JOINT, j),
                                                           object_name(m, mjOBJ_BODY, m->jnt_bodyid[j]), spec.root,
                                                           spec.tip, spec.urdf.string())));
  }
  for (const int j : expected) {
    if (std::find(path.begin(), path.end(), j) != path.end()) continue;
    throw usage_error("{}", model_error(file, fmt::format("the joint '{}' does not lie between the root and the site "
                                                           "'end_effector': the model must describe the same chain",
                                                           object_name(m, mjOBJ_JOINT, j))));
  }
  if (path != expected) {
    std::vector<std::string> names;
    for (const int j : path) names.push_back(object_name(m, mjOBJ_JOINT, j));
    std::vector<std::string> wanted = {"base_x", "base_y", "base_yaw"};
    for (const auto& info : kinematics.joints()) wanted.push_back(info.name);
    throw usage_error("{}", model_error(file, fmt::format("the joints from the root to the site 'end_effector' are {}, "
                                                           "not the chain's order {}",
                                                           fmt::join(names, ", "), fmt::join(wanted, ", "))));
  }
}

void set_state(const MujocoModel& mm, mjData* d, const RobotState& x);

struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

std::unique_ptr<mjData, DataDeleter> make_data(const MujocoModel& mm) {
  mjData* d = nullptr;
  guarded("mj_makeData", [&] { d = mj_makeData(mm.model.get()); });
  if (!d) throw run_error("MuJoCo could not allocate the data of {}", mm.file.string());
  return std::unique_ptr<mjData, DataDeleter>(d);
}

// The same robot as the kinematics: the site where the kinematics put the tip, at the zero
// configuration and at random ones (a fixed sequence) with every joint of the model moved,
// those off the chain included: a joint that moves the tip and that the kinematics do not
// have shows as a gap.
void check_identity(const MujocoModel& mm, const Robot& kinematics, const RobotSpec& spec) {
  const mjModel* m = mm.model.get();
  const auto d = make_data(mm);
  std::uint64_t state = 0x6d756a6f636f2121ULL;
  auto uniform = [&](double lo, double hi) {  // splitmix64, to 53 bits
    state += 0x9e3779b97f4a7c15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
  };
  constexpr int kConfigurations = 32;
  for (int k = 0; k < kConfigurations; ++k) {
    guarded("mj_resetData", [&] { mj_resetData(m, d.get()); });
    RobotState x;
    if (k > 0) {
      for (int j = 0; j < m->njnt; ++j) {  // every joint, then the chain's set from x
        double* q = d->qpos + m->jnt_qposadr[j];
        const bool limited = m->jnt_limited[j] != 0;
        const double lo = limited ? m->jnt_range[2 * j] : -3.0, hi = limited ? m->jnt_range[2 * j + 1] : 3.0;
        switch (m->jnt_type[j]) {
          case mjJNT_FREE:
            for (int i = 0; i < 3; ++i) q[i] = uniform(-1.0, 1.0);
            q += 3;
            [[fallthrough]];
          case mjJNT_BALL: {
            double n = 0.0;
            for (int i = 0; i < 4; ++i) {
              q[i] = uniform(-1.0, 1.0);
              n += q[i] * q[i];
            }
            for (int i = 0; i < 4; ++i) q[i] /= std::sqrt(std::max(n, 1e-12));
            break;
          }
          default: q[0] = uniform(lo, hi);
        }
      }
      x.theta[0] = uniform(-3.0, 3.0);
      x.base << uniform(-2.0, 2.0), uniform(-2.0, 2.0);
      for (int i = 0; i < kArm; ++i) {
        const auto& info = kinematics.joints()[static_cast<std::size_t>(i)];
        x.theta[1 + i] = info.continuous ? uniform(-3.0, 3.0) : uniform(info.lower, info.upper);
      }
    }
    set_state(mm, d.get(), x);
    guarded("mj_kinematics", [&] { mj_kinematics(m, d.get()); });
    const double* p = d->site_xpos + 3 * mm.site;
    const Eigen::Matrix3d r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * mm.site);
    const Eigen::Isometry3d b = kinematics.tip_transform(x);
    const double gap = std::max((Eigen::Vector3d(p[0], p[1], p[2]) - b.translation()).norm(), (r - b.linear()).norm());
    if (!(gap < 1e-9)) {
      throw usage_error("{}", model_error(mm.file, fmt::format("its end-effector site is {:.3g} away from the tip of {} "
                                                                "(heading, arm joints [{}], base [{}]): the model must "
                                                                "describe the same chain, with the same locked joints",
                                                                gap, spec.urdf.string(), fmt::join(x.theta, ", "),
                                                                fmt::join(x.base, ", "))));
    }
  }
}

std::shared_ptr<MujocoModel> load_model(const Robot& kinematics, const RobotSpec& spec) {
  if (kinematics.dims() != RobotDims{2, kArm} || spec.base_model == BaseModel::holonomic) {
    throw usage_error(
        "robot.plant: mujoco steps a robot with a two-input base (robot.base_model differential_drive, unicycle or "
        "heading_only) and {} joints only; this robot has base model {} and {} joints: use robot.plant: kinematic",
        kArm, to_string(spec.base_model), kinematics.dims().joints);
  }
  install_handlers();
  const MujocoSpec& ms = spec.mujoco;
  const auto& file = ms.model;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw usage_error("{}", model_error(file, "file not found"));
  std::array<char, 1024> error{};
  mjModel* raw = mj_loadXML(file.c_str(), nullptr, error.data(), static_cast<int>(error.size()));
  if (!raw) throw usage_error("{}", model_error(file, fmt::format("MuJoCo: {}", error.data())));
  auto out = std::make_shared<MujocoModel>();
  out->model.reset(raw);
  out->file = file;
  out->base_model = spec.base_model;
  out->track_width = spec.track_width;
  mjModel* m = raw;
  if (m->nv > kMaxDof) {
    throw usage_error("{}", model_error(file, fmt::format("{} degrees of freedom, at most {}", m->nv, kMaxDof)));
  }

  auto joint = [&](const std::string& name, int type, int slot) {
    const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (j < 0 || m->jnt_type[j] != type) {
      throw usage_error("{}", model_error(file, fmt::format("no {} joint '{}' (the mujoco plant needs base_x, base_y "
                                                             "(slide), base_yaw (hinge) and the arm's joints)",
                                                             type == mjJNT_SLIDE ? "slide" : "hinge", name)));
    }
    out->qpos[static_cast<std::size_t>(slot)] = m->jnt_qposadr[j];
    out->dof[static_cast<std::size_t>(slot)] = m->jnt_dofadr[j];
    return j;
  };
  joint("base_x", mjJNT_SLIDE, 0);
  joint("base_y", mjJNT_SLIDE, 1);
  const int yaw = joint("base_yaw", mjJNT_HINGE, 2);
  std::array<int, kArm> arm_joints{};
  for (int i = 0; i < kArm; ++i) {
    const auto& info = kinematics.joints()[static_cast<std::size_t>(i)];
    arm_joints[static_cast<std::size_t>(i)] = joint(info.name, mjJNT_HINGE, 3 + i);
  }
  out->site = mj_name2id(m, mjOBJ_SITE, "end_effector");
  if (out->site < 0) throw usage_error("{}", model_error(file, "no site 'end_effector' (the tip frame)"));
  check_chain(*out, kinematics, spec, arm_joints);

  // A velocity servo: gain kv on ctrl, bias -kv on the transmission's velocity, a force range.
  auto servo = [&](int a, const std::string& what) {
    const double kv = m->actuator_gainprm[a * mjNGAIN];
    const double* bias = m->actuator_biasprm + a * mjNBIAS;
    const bool velocity = m->actuator_gaintype[a] == mjGAIN_FIXED && m->actuator_biastype[a] == mjBIAS_AFFINE &&
                          m->actuator_dyntype[a] == mjDYN_NONE && bias[0] == 0.0 && bias[1] == 0.0 &&
                          bias[2] == -kv && kv > 0.0;
    if (!velocity || !m->actuator_forcelimited[a]) {
      throw usage_error("{}", model_error(file, fmt::format("the actuator of {} must be a <velocity> servo with kv > 0 "
                                                             "and a forcerange",
                                                             what)));
    }
    const double lo = m->actuator_forcerange[2 * a], hi = m->actuator_forcerange[2 * a + 1];
    if (!(hi > 0.0) || lo != -hi) {
      throw usage_error("{}", model_error(file, fmt::format("the servo of {} needs a symmetric forcerange, got [{}, {}]",
                                                             what, lo, hi)));
    }
    // The whole model is this plant's: scaling every servo's gain scales the model's kv.
    m->actuator_gainprm[a * mjNGAIN] = kv * ms.servo_gain;
    m->actuator_biasprm[a * mjNBIAS + 2] = -kv * ms.servo_gain;
    return std::pair{kv * ms.servo_gain, hi};
  };
  auto named = [&](const char* name, int slot) {
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, name);
    if (a < 0) throw usage_error("{}", model_error(file, fmt::format("no actuator '{}' (the base's servos are "
                                                                      "base_forward, base_lateral, base_turn)",
                                                                      name)));
    std::tie(out->kv[static_cast<std::size_t>(slot)], out->limit[static_cast<std::size_t>(slot)]) = servo(a, name);
    out->servo[static_cast<std::size_t>(slot)] = a;
  };
  named("base_forward", 0);
  named("base_lateral", 1);
  named("base_turn", 2);
  if (m->actuator_trntype[out->servo[2]] != mjTRN_JOINT || m->actuator_trnid[2 * out->servo[2]] != yaw) {
    throw usage_error("{}", model_error(file, "base_turn must drive the joint base_yaw"));
  }
  // Each arm joint has exactly one actuator, its servo: a second one would act beside it
  // (which one the plant took would depend on their order in the file).
  for (int i = 0; i < kArm; ++i) {
    std::vector<int> found;
    for (int a = 0; a < m->nu; ++a) {
      if (m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == arm_joints[static_cast<std::size_t>(i)])
        found.push_back(a);
    }
    const auto& name = kinematics.joints()[static_cast<std::size_t>(i)].name;
    if (found.empty()) throw usage_error("{}", model_error(file, fmt::format("no actuator drives the joint '{}'", name)));
    if (found.size() > 1) {
      std::vector<std::string> names;
      for (const int a : found) names.push_back(fmt::format("'{}'", object_name(m, mjOBJ_ACTUATOR, a)));
      throw usage_error("{}", model_error(file, fmt::format("the joint '{}' is driven by {} actuators ({}): the plant "
                                                             "drives each arm joint with exactly one velocity servo",
                                                             name, found.size(), fmt::join(names, ", "))));
    }
    const auto slot = static_cast<std::size_t>(kBaseServos + i);
    std::tie(out->kv[slot], out->limit[slot]) = servo(found.front(), "joint '" + name + "'");
    out->servo[slot] = found.front();
  }
  // Nothing acts but the plant's servos: an actuator it does not command would push with
  // a control of 0, outside the step's treatment of the servos.
  for (int a = 0; a < m->nu; ++a) {
    if (std::find(out->servo.begin(), out->servo.end(), a) != out->servo.end()) continue;
    throw usage_error("{}", model_error(file, fmt::format("the actuator '{}' is not one of the plant's servos "
                                                           "(base_forward, base_lateral, base_turn and one per arm "
                                                           "joint), which are all it may have",
                                                           object_name(m, mjOBJ_ACTUATOR, a))));
  }

  m->opt.timestep = ms.timestep;
  if (!ms.gravity) m->opt.gravity[0] = m->opt.gravity[1] = m->opt.gravity[2] = 0.0;

  check_identity(*out, kinematics, spec);
  return out;
}

void set_state(const MujocoModel& mm, mjData* d, const RobotState& x) {
  d->qpos[mm.qpos[0]] = x.base[0];
  d->qpos[mm.qpos[1]] = x.base[1];
  for (int i = 0; i < kTheta; ++i) d->qpos[mm.qpos[static_cast<std::size_t>(2 + i)]] = x.theta[i];
}

double sinc(double x) { return std::abs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }

// The per-trial measures (Plant::measures), in the order trial_measures fills them.
DiagnosticList mujoco_measures(const RobotSpec& settings) {
  DiagnosticList m = {
      {"torque_rms", "N m", "RMS over the trial's physics steps of the norm of the seven arm servos' torques"},
      {"actuator_work", "J", "the work every servo (base and arm) does over the trial, each physics step's |force x "
                             "velocity| x timestep summed: energy spent driving or braking"},
  };
  if (settings.mujoco.coupling == "spring") {
    m.push_back({"interaction_rms", "N", "RMS over the trial's physics steps of the norm of the human's force on the tip"});
    m.push_back({"interaction_peak", "N", "the largest norm of the human's force on the tip at any physics step"});
    m.push_back({"human_work", "J", "the positive work the human's hand does on the board over the trial (force . hand "
                                    "velocity, where positive, x timestep, summed)"});
  }
  return m;
}

// Physics steps per control step, for the work estimate (0 when the timestep does not
// divide tau, which the config refuses).
double mujoco_physics_steps(const RobotSpec& settings, double tau) {
  return static_cast<double>(physics_steps_per_control_step(tau, settings.mujoco.timestep));
}

// How many per-step diagnostics the plant declares (its constructor lists them; make_plant
// checks the two agree).
std::size_t mujoco_step_columns(const RobotSpec& settings) {
  return 3 + (settings.mujoco.coupling == "spring" ? 4 : 0) + static_cast<std::size_t>(kArm);
}

class MujocoPlant final : public Plant {
 public:
  MujocoPlant(std::shared_ptr<const MujocoModel> model, const Robot& kinematics, const PlantLimits& limits,
              const RobotSpec& settings)
      : mm_(std::move(model)), m_(mm_->model.get()), d_(make_data(*mm_)), limits_(limits),
        enforce_limits_(settings.enforce_limits), spring_(settings.mujoco.coupling == "spring"),
        stiffness_(settings.mujoco.stiffness), damping_(settings.mujoco.damping) {
    diagnostics_ = {
        {"servo_torque", "N m", "RMS over the step's physics steps of the norm of the seven arm servos' torques"},
        {"servo_error", "rad/s", "RMS over the step's physics steps of the norm of the arm's velocity error (command - joint velocity)"},
        {"force_ratio", "1", "largest |force| / force limit of any servo (base included) over the step's physics steps"},
    };
    if (spring_) {
      diagnostics_.push_back({"interaction_x", "N", "the human's force on the tip along x, mean over the step"});
      diagnostics_.push_back({"interaction_y", "N", "the same along y"});
      diagnostics_.push_back({"interaction_z", "N", "the same along z"});
      diagnostics_.push_back({"interaction_force", "N", "RMS over the step's physics steps of the norm of the human's force on the tip"});
    }
    // Then each arm joint's servo torque, after the others so that their places stay.
    joint_torques_at_ = diagnostics_.size();
    for (int i = 0; i < kArm; ++i)
      diagnostics_.push_back({"torque_" + kinematics.joints()[static_cast<std::size_t>(i)].name, "N m",
                              "the servo torque of that arm joint, mean over the step's physics steps"});
    measures_ = mujoco_measures(settings);
  }

  void human_moves(const Vec6& now, const Vec6& next) override {
    hand_now_ = now.head<3>();
    hand_next_ = next.head<3>();
  }

  void reset(const RobotState& initial) override {
    mjData* d = d_.get();
    guarded("mj_resetData", [&] { mj_resetData(m_, d); });
    set_state(*mm_, d, initial);
    state_ = initial;
    // Until the loop says otherwise the hand is where the tip is: no force.
    guarded("mj_kinematics", [&] { mj_kinematics(m_, d); });
    hand_now_ = hand_next_ = Vec3(d_->site_xpos[3 * mm_->site], d_->site_xpos[3 * mm_->site + 1],
                                  d_->site_xpos[3 * mm_->site + 2]);
    trial_ = TrialSums{};
  }

  bool step(const VecU& command_in, double tau, VecU& executed, std::span<double> diagnostics) override {
    // robot.limits: enforce clips each command to its velocity limit before the servos.
    const VecU u = enforce_limits_ ? VecU(command_in.cwiseMax(-limits_.max_input).cwiseMin(limits_.max_input))
                                   : command_in;
    executed.resize(u.size());
    const std::int64_t n = physics_steps_per_control_step(tau, m_->opt.timestep);
    if (n == 0 || n > kMaxPhysicsStepsPerControlStep) {
      throw run_error("robot.mujoco.timestep {} does not divide the step tau = {} into 1 to {} physics steps",
                      m_->opt.timestep, tau, kMaxPhysicsStepsPerControlStep);
    }
    const double steps = static_cast<double>(n);
    double v = 0.0, w = 0.0;
    const double W = mm_->track_width;
    switch (mm_->base_model) {
      case BaseModel::differential_drive: v = 0.5 * (u[0] + u[1]), w = (u[1] - u[0]) / W; break;
      case BaseModel::unicycle: v = u[0], w = u[1]; break;
      case BaseModel::heading_only: w = (u[1] - u[0]) / W; break;
      case BaseModel::fixed:
      case BaseModel::holonomic: break;  // refused by load_model
    }
    mjData* d = d_.get();
    std::array<double, kServos> command{};
    command[0] = v, command[1] = 0.0, command[2] = w;
    for (int i = 0; i < kArm; ++i) command[static_cast<std::size_t>(kBaseServos + i)] = u[2 + i];
    for (std::size_t s = 0; s < kServos; ++s) d->ctrl[mm_->servo[s]] = command[s];

    const RobotState before = state_;
    torque_sq_ = error_sq_ = ratio_ = interaction_sq_ = 0.0;
    interaction_sum_.setZero();
    joint_torque_sum_.fill(0.0);
    limited_ = u != command_in;
    hand_velocity_ = (hand_next_ - hand_now_) / tau;
    try {
      for (std::int64_t k = 0; k < n; ++k) {
        // A stop request ends even a control step of many physics steps (a tiny timestep).
        if ((k & kStopCheckMask) == kStopCheckMask) throw_if_stopped(stop_);
        hand_ = hand_now_ + (static_cast<double>(k) / steps) * (hand_next_ - hand_now_);
        physics_step(command);
      }
    } catch (const Error& ex) {  // a MuJoCo error (guarded): where it happened
      throw run_error("the MuJoCo plant ({}) at t = {} s: {}", mm_->file.string(), d->time, ex.what());
    }
    for (int i = 0; i < mjNWARNING; ++i) {
      if (d->warning[i].number > 0) {
        throw run_error("the MuJoCo plant became unstable at t = {} s: MuJoCo warned of {} (warning {}, "
                        "information {}); a smaller robot.mujoco.timestep may help",
                        d->time, warning_name(i), i, d->warning[i].lastinfo);
      }
    }

    // The measured state, and the mean rates that took the robot there.
    state_.base << d->qpos[mm_->qpos[0]], d->qpos[mm_->qpos[1]];
    for (int i = 0; i < kTheta; ++i) state_.theta[i] = d->qpos[mm_->qpos[static_cast<std::size_t>(2 + i)]];
    executed.tail<kArm>() = (state_.theta.tail<kArm>() - before.theta.tail<kArm>()) / tau;
    // The forward speed and turn rate whose arc (Robot::step) ends where the base did,
    // along the chord: sideways slip, if any, is not an input.
    const double turn = (state_.theta[0] - before.theta[0]) / tau;
    const double mid = before.theta[0] + 0.5 * tau * turn;
    const Vec2 moved = state_.base - before.base;
    const double forward = (moved[0] * std::cos(mid) + moved[1] * std::sin(mid)) / (tau * sinc(0.5 * tau * turn));
    switch (mm_->base_model) {
      case BaseModel::differential_drive:
      case BaseModel::heading_only:
        executed[0] = forward - 0.5 * W * turn;
        executed[1] = forward + 0.5 * W * turn;
        break;
      case BaseModel::unicycle: executed[0] = forward, executed[1] = turn; break;
      case BaseModel::fixed:
      case BaseModel::holonomic: break;  // refused by load_model
    }
    if (diagnostics.size() >= 3) {
      diagnostics[0] = std::sqrt(torque_sq_ / steps);
      diagnostics[1] = std::sqrt(error_sq_ / steps);
      diagnostics[2] = ratio_;
    }
    if (spring_ && diagnostics.size() >= 7) {
      for (int i = 0; i < 3; ++i) diagnostics[static_cast<std::size_t>(3 + i)] = interaction_sum_[i] / steps;
      diagnostics[6] = std::sqrt(interaction_sq_ / steps);
    }
    constexpr auto kJoints = static_cast<std::size_t>(kArm);
    if (diagnostics.size() >= joint_torques_at_ + kJoints)
      for (std::size_t i = 0; i < kJoints; ++i) diagnostics[joint_torques_at_ + i] = joint_torque_sum_[i] / steps;
    return limited_;
  }

  const RobotState& state() const override { return state_; }
  const DiagnosticList& diagnostics() const override { return diagnostics_; }
  const DiagnosticList& measures() const override { return measures_; }
  void watch_stop(const std::atomic<bool>* stop) override { stop_ = stop; }

  void trial_measures(std::span<double> out) const override {
    const double steps = std::max<double>(1.0, static_cast<double>(trial_.steps));
    const double values[] = {std::sqrt(trial_.torque_sq / steps), trial_.actuator_work,
                             std::sqrt(trial_.force_sq / steps), trial_.force_peak, trial_.human_work};
    for (std::size_t k = 0; k < out.size() && k < std::size(values); ++k) out[k] = values[k];
  }

 private:
  // One semi-implicit Euler step (see the top of the file). For each servo below its limit
  // the step adds dt kv g g' (g its transmission) to the mass matrix, as for the joint
  // damping, so that its force is kv (command - velocity after the step). A servo whose
  // force so taken would pass its limit is held at the limit instead, and the step is
  // solved again (the furthest past its limit first, one servo per round).
  void physics_step(const std::array<double, kServos>& command) {
    mjData* d = d_.get();
    guarded("mj_forward", [&] { mj_forward(m_, d); });
    const int nv = m_->nv;
    const double dt = m_->opt.timestep;
    mass_.resize(nv, nv);
    mj_fullM(m_, mass_.data(), d->qM);
    for (int i = 0; i < nv; ++i) mass_(i, i) += dt * m_->dof_damping[i];
    rhs_.resize(nv);
    for (int i = 0; i < nv; ++i) rhs_[i] = d->qfrc_smooth[i] + d->qfrc_constraint[i];
    limited_ = limited_ || d->nefc > 0;  // a joint at its position limit

    // The human's hand pulls the tip through a spring-damper, F = K (hand - tip) +
    // B (hand velocity - tip velocity), applied at the tip as J' F. Its damping is taken at
    // the velocity after the step, as the servos' are (dt B J'J in the matrix).
    Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> jac(site_jacobian_.data(), 3, nv);
    Vec3 pull = Vec3::Zero();
    if (spring_) {
      mj_jacSite(m_, d, site_jacobian_.data(), nullptr, mm_->site);
      const Vec3 tip(d->site_xpos[3 * mm_->site], d->site_xpos[3 * mm_->site + 1], d->site_xpos[3 * mm_->site + 2]);
      const Eigen::Map<const Eigen::VectorXd> qvel(d->qvel, nv);
      pull = stiffness_ * (hand_ - tip) + damping_ * (hand_velocity_ - jac * qvel);
      for (int i = 0; i < nv; ++i) {
        rhs_[i] += jac.col(i).dot(pull);
        for (int j = 0; j < nv; ++j) mass_(i, j) += dt * damping_ * jac.col(i).dot(jac.col(j));
      }
    }

    // Each servo's force before its limit, kv (command - velocity): the step decides which
    // servos end at their limit, from the forces they would reach at the step's end.
    std::array<double, kServos> force{};
    std::array<bool, kServos> held{};
    for (std::size_t s = 0; s < kServos; ++s) {
      const int a = mm_->servo[s];
      force[s] = mm_->kv[s] * (command[s] - d->actuator_velocity[a]);
    }
    auto moment = [&](std::size_t s) {
      return Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>>(d->actuator_moment + mm_->servo[s] * nv, nv);
    };
    for (int round = 0; round <= kServos; ++round) {
      system_ = mass_;
      force_rhs_ = rhs_;
      for (std::size_t s = 0; s < kServos; ++s) {
        const auto g = moment(s);
        const double extra = force[s] - d->actuator_force[mm_->servo[s]];
        if (extra != 0.0) force_rhs_ += extra * g.transpose();
        if (!held[s]) system_.noalias() += (dt * mm_->kv[s]) * (g.transpose() * g);
      }
      llt_.compute(system_);
      acc_ = llt_.solve(force_rhs_);
      // The servo furthest past its limit is held there, one per round: holding one
      // changes what the others need, so the others are judged again.
      std::size_t worst = kServos;
      double worst_ratio = 1.0, worst_force = 0.0;
      for (std::size_t s = 0; s < kServos; ++s) {
        if (held[s]) continue;
        const double f = force[s] - mm_->kv[s] * dt * moment(s).dot(acc_);
        if (std::abs(f) / mm_->limit[s] > worst_ratio) {
          worst = s;
          worst_ratio = std::abs(f) / mm_->limit[s];
          worst_force = f;
        }
      }
      if (worst == kServos) break;
      held[worst] = true;
      force[worst] = std::copysign(mm_->limit[worst], worst_force);
    }
    // The forces over the step, for the diagnostics and the trial's measures.
    double torque_sq = 0.0, error_sq = 0.0;
    for (std::size_t s = 0; s < kServos; ++s) {
      const double da = moment(s).dot(acc_);  // the servo's acceleration over the step
      const double f = held[s] ? force[s] : force[s] - mm_->kv[s] * dt * da;
      trial_.actuator_work += std::abs(f * (d->actuator_velocity[mm_->servo[s]] + dt * da)) * dt;  // at the step's end
      ratio_ = std::max(ratio_, std::abs(f) / mm_->limit[s]);
      limited_ = limited_ || held[s];
      if (s >= kBaseServos) {
        torque_sq += f * f;
        joint_torque_sum_[s - kBaseServos] += f;
        const int dof = mm_->dof[s];  // arm joint s - 3 sits in slot s, after x, y and the heading
        const double e = command[s] - (d->qvel[dof] + dt * acc_[dof]);
        error_sq += e * e;
      }
    }
    torque_sq_ += torque_sq;
    error_sq_ += error_sq;
    trial_.torque_sq += torque_sq;
    ++trial_.steps;
    if (spring_) {
      const Vec3 felt = pull - dt * damping_ * (jac * acc_);  // the damper at the step's end velocity
      interaction_sum_ += felt;
      interaction_sq_ += felt.squaredNorm();
      trial_.force_sq += felt.squaredNorm();
      trial_.force_peak = std::max(trial_.force_peak, felt.norm());
      trial_.human_work += std::max(0.0, felt.dot(hand_velocity_)) * dt;
    }
    for (int i = 0; i < nv; ++i) d->qvel[i] += dt * acc_[i];
    mj_integratePos(m_, d->qpos, d->qvel, dt);
    d->time += dt;
  }

  std::shared_ptr<const MujocoModel> mm_;
  const mjModel* m_;
  std::unique_ptr<mjData, DataDeleter> d_;
  PlantLimits limits_;
  const std::atomic<bool>* stop_ = nullptr;  // the run's stop flag (watch_stop)
  bool enforce_limits_;
  bool spring_;
  double stiffness_, damping_;
  Vec3 hand_now_ = Vec3::Zero(), hand_next_ = Vec3::Zero(), hand_ = Vec3::Zero(), hand_velocity_ = Vec3::Zero();
  std::array<double, 3 * kMaxDof> site_jacobian_{};
  Vec3 interaction_sum_ = Vec3::Zero();
  std::array<double, kArm> joint_torque_sum_{};
  std::size_t joint_torques_at_ = 0;  // the index of the first joint torque among the diagnostics
  double interaction_sq_ = 0.0;
  RobotState state_;
  DiagnosticList diagnostics_, measures_;
  // The trial's sums since reset(), over its physics steps.
  struct TrialSums {
    long steps = 0;
    double torque_sq = 0.0, actuator_work = 0.0, force_sq = 0.0, force_peak = 0.0, human_work = 0.0;
  } trial_;
  // The step's work space, sized once (fixed capacity: no allocation).
  DofMatrix mass_, system_;
  DofVector rhs_, force_rhs_, acc_;
  Eigen::LLT<DofMatrix> llt_{kMaxDof};
  double torque_sq_ = 0.0, error_sq_ = 0.0, ratio_ = 0.0;
  bool limited_ = false;
};

// One model per distinct settings, for the life of the process: every grid point and
// every job with the same model settings share it.
std::shared_ptr<const MujocoModel> cached_model(const Robot& kinematics, const RobotSpec& spec) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const MujocoModel>> models;
  const MujocoSpec& ms = spec.mujoco;
  // What the model depends on (the coupling and its spring are the plant's, not the model's).
  std::string key = fmt::format("{}\n{:a}\n{:a}\n{}\n{}\n{:a}", ms.model.string(), ms.timestep, ms.servo_gain,
                                ms.gravity, to_string(spec.base_model), spec.track_width);
  key += fmt::format("\n{}\n{}\n{}", spec.urdf.string(), spec.root, spec.tip);
  for (const auto& l : spec.locked) key += fmt::format("\n{}={:a}", l.name, l.value);
  const std::lock_guard lock(mutex);
  auto& slot = models[key];
  if (!slot) slot = load_model(kinematics, spec);
  return slot;
}

std::unique_ptr<Plant> make_mujoco(const Robot& kinematics, const RobotSpec& settings) {
  if (settings.mujoco.coupling != "none" && settings.mujoco.coupling != "spring") {
    throw usage_error("robot.mujoco.coupling: unknown coupling '{}': expected none or spring",
                      settings.mujoco.coupling);
  }
  return std::make_unique<MujocoPlant>(cached_model(kinematics, settings), kinematics, kinematics.limits(), settings);
}

}  // namespace

std::shared_ptr<const MujocoModel> load_mujoco_model(const Robot& kinematics, const RobotSpec& settings) {
  return cached_model(kinematics, settings);
}

Eigen::Isometry3d mujoco_site_transform(const MujocoModel& mm, const RobotState& x) {
  const auto d = make_data(mm);
  set_state(mm, d.get(), x);
  guarded("mj_kinematics", [&] { mj_kinematics(mm.model.get(), d.get()); });
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double* p = d->site_xpos + 3 * mm.site;
  const double* r = d->site_xmat + 9 * mm.site;
  t.translation() << p[0], p[1], p[2];
  t.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r);
  return t;
}

std::int64_t physics_steps_per_control_step(double tau, double timestep) {
  if (!(timestep > 0.0) || !(tau > 0.0)) return 0;
  const double ratio = tau / timestep;
  const double n = std::round(ratio);
  if (!(n >= 1.0) || !(n <= 0x1.0p53) || std::abs(ratio - n) > 1e-9 * n) return 0;
  return static_cast<std::int64_t>(n);
}

PlantKind mujoco_plant_kind() {
  return {"mujoco",
          "the robot's dynamics in MuJoCo: velocity servos within effort limits, gravity, held over each step "
          "(docs/physics.md)",
          make_mujoco, mujoco_measures, mujoco_step_columns, mujoco_physics_steps};
}

}  // namespace uampc
