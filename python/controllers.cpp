// Controller kinds defined in Python: uampc.register_controller(kind, factory, ...) adds a
// kind to the library's registry whose controllers call a Python object for each step's
// decision. The factory is called with the controller's context before every trial (so a
// trial starts from a fresh object: state never leaks from one trial into the next); the
// object's plan(observation) (or the object itself, when it is a plain callable) returns
// u*(0), optionally with a predicted cost and the declared diagnostics.
//
// Each call into Python holds the GIL for the step: the closed loops of the C++ kinds on
// other threads keep running, and a run with several Python controllers (or several
// threads) runs their steps one at a time. The C++ kinds never touch Python.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "observation.hpp"
#include "controllers/registry.hpp"
#include "plants/plant.hpp"

namespace uampc::python {

void RunContext::remember(const std::string& message, py::handle cause) {
  std::lock_guard lock(mutex);
  failures.push_back(Failure{message, py::reinterpret_borrow<py::object>(cause)});
}

void RunContext::raise(const Error& err) {
  const std::string what = err.what();
  py::object cause;
  bool found = false;
  {
    std::lock_guard lock(mutex);
    for (auto& f : failures)
      if (what.find(f.message) != std::string::npos) {
        cause = std::move(f.cause);
        found = true;
        break;
      }
    failures.clear();
  }
  if (!found) {
    PyErr_SetString(exceptions().run_error.ptr(), what.c_str());
    throw py::error_already_set();
  }
  py::object exc = py::reinterpret_borrow<py::object>(exceptions().controller_error)(what);
  if (cause) PyException_SetCause(exc.ptr(), cause.release().ptr());  // steals the reference
  PyErr_SetObject(exceptions().controller_error.ptr(), exc.ptr());
  throw py::error_already_set();
}

// What a Python kind is: its declarations and its factory, as one registration made them
// (registering again makes a new one). Shared by the registered C++ kind, the runs that
// started with it and their controllers; read only with the GIL held.
struct PythonKind {
  std::string kind;
  py::object factory;
  std::vector<ParamSpec> params;
  DiagnosticList diagnostics;
  int declaration = 0;  // the same number while the kind is registered again with the same declarations
};

namespace {

std::map<std::string, std::shared_ptr<PythonKind>>& python_kinds() {
  static auto* kinds = new std::map<std::string, std::shared_ptr<PythonKind>>();  // holds Python objects
  return *kinds;
}

// The registration a controller of `spec` is built from: its run's (as registered when the
// run started), or the current one outside a run. GIL held.
std::shared_ptr<PythonKind> kind_of(const ControllerSpec& spec, const std::shared_ptr<RunContext>& run) {
  if (run)
    if (auto it = run->kinds.find(spec.kind); it != run->kinds.end()) return it->second;
  return python_kinds().at(spec.kind);
}

// What a factory receives: the controller's name and parameters and the settings of the
// grid point it runs at (ControllerContext).
struct PyContext {
  std::string name, kind;
  py::dict params;
  py::array_t<double> Q, R;
  int horizon = 0;
  double tau = 0;
  py::array_t<double> mu, sigma;
  std::string process;
  py::array_t<double> max_input, lower, upper;
};

std::string describe_exception(const py::error_already_set& e) {
  std::string type = "exception";
  try {
    type = py::str(e.type().attr("__name__"));
  } catch (...) {
  }
  const std::string text = py::str(e.value());
  return text.empty() ? type : type + ": " + text;
}

class PythonController final : public Controller {
 public:
  // With the GIL held.
  PythonController(const ControllerSpec& spec, std::shared_ptr<PythonKind> kind, std::shared_ptr<RunContext> run,
                   const ControllerContext& c)
      : name_(spec.name), kind_(std::move(kind)), diagnostics_(kind_->diagnostics), params_(spec.params),
        run_(std::move(run)) {
    state_ = std::make_unique<State>();
    PyContext& ctx = state_->context;
    ctx.name = spec.name;
    ctx.kind = spec.kind;
    ctx.Q = to_numpy(c.weights.Q);
    ctx.R = to_numpy(c.weights.R);
    ctx.horizon = c.horizon;
    ctx.tau = c.tau;
    ctx.mu = to_numpy(c.model.mu);
    ctx.sigma = to_numpy(c.model.sigma);
    ctx.process = to_string(c.process);
    ctx.max_input = to_numpy(c.limits.max_input);
    ctx.lower = to_numpy(c.limits.lower);
    ctx.upper = to_numpy(c.limits.upper);
    for (auto* a : {&ctx.Q, &ctx.R, &ctx.mu, &ctx.sigma, &ctx.max_input, &ctx.lower, &ctx.upper})
      a->attr("setflags")(py::arg("write") = false);
    build("while building it");  // a factory that fails, fails before the run starts
  }
  ~PythonController() override {
    py::gil_scoped_acquire gil;
    state_.reset();
    // The kind registered again since this controller was built may die here (its factory
    // is a Python object): with the GIL held.
    kind_.reset();
    run_.reset();  // the last reference to a run is its own (run), never this one: no Python object dies here
    if (thread_ == std::this_thread::get_id()) gil.dec_ref();  // the reference keep_thread_state took
  }
  // Keeps this thread's Python thread state (made by the acquire that built the controller)
  // alive until the controller is destroyed: without it every step would create and
  // destroy one, which costs more than the rest of the step's call into Python. A job
  // builds, runs and destroys its controllers on one thread.
  void keep_thread_state(py::gil_scoped_acquire& gil) {
    gil.inc_ref();
    thread_ = std::this_thread::get_id();
  }
  const std::string& name() const override { return name_; }
  const DiagnosticList& diagnostics() const override { return diagnostics_; }

  // The object built last is used by the next trial if no step has used it yet: the
  // factory is called once per trial (and once per grid point at the start of a run, by
  // the check that builds every controller), not once more per job.
  void reset() override {
    if (fresh_) return;
    py::gil_scoped_acquire gil;
    build("before a trial");
  }

  void plan(const Observation& o, Plan& out, std::span<double> diagnostics) override {
    py::gil_scoped_acquire gil;
    State& s = *state_;
    fresh_ = false;
    if (run_) throw_if_stopped(&run_->stop);
    if (s.nominal_source != &o.nominal) {
      const auto n = static_cast<py::ssize_t>(o.nominal.poses.size());
      s.nominal = py::array_t<double>({n, static_cast<py::ssize_t>(kPose)});
      for (py::ssize_t i = 0; i < n; ++i)
        for (int j = 0; j < kPose; ++j) s.nominal.mutable_data()[i * kPose + j] = o.nominal.poses[static_cast<std::size_t>(i)](j);
      s.nominal.attr("setflags")(py::arg("write") = false);
      s.nominal_source = &o.nominal;
    }
    PyObservation obs;
    obs.t = o.t;
    obs.tau = o.tau;
    obs.theta = o.state.theta;
    obs.base = o.state.base;
    obs.pose = o.pose;
    obs.jacobian = o.jacobian;
    obs.h = o.h;
    obs.history.assign(o.history.begin(), o.history.end());
    obs.error = o.error;
    obs.nominal = s.nominal;
    py::object result;
    try {
      InStep in_step(run_.get());
      result = s.plan(py::cast(std::move(obs)));
    } catch (py::error_already_set& e) {
      fail(o.t, describe_exception(e), e.value());
    }
    read_decision(o.t, static_cast<int>(o.jacobian.cols()), result, out, diagnostics);
  }

 private:
  struct State {
    PyContext context;  // what every factory call's context is made from (new_context)
    py::object object, plan;
    py::array_t<double> nominal;
    const Trajectory* nominal_source = nullptr;
  };

  // Marks this thread as inside a Python step of its run (GIL held throughout), so that a
  // Ctrl-C can interrupt a step that never returns (module.cpp); on leaving, a
  // KeyboardInterrupt sent to the step but not yet raised is withdrawn.
  class InStep {
   public:
    explicit InStep(RunContext* run) : run_(run), ident_(PyThread_get_thread_ident()) {
      if (run_) run_->in_step.push_back(ident_);
    }
    ~InStep() {
      if (!run_) return;
      auto& v = run_->in_step;
      v.erase(std::find(v.begin(), v.end(), ident_));
      if (run_->stop.load()) PyThreadState_SetAsyncExc(ident_, nullptr);
    }
    InStep(const InStep&) = delete;
    InStep& operator=(const InStep&) = delete;

   private:
    RunContext* run_;
    unsigned long ident_;
  };

  // A failure once the run was asked to stop (Ctrl-C interrupts the step with
  // KeyboardInterrupt) is the stop, not a failure of the controller.
  [[noreturn]] void fail(int step, const std::string& what, py::handle cause) {
    if (run_ && run_->stop.load()) throw StopRequested{};
    const std::string message = step >= 0 ? fmt::format("controller '{}' at step {}: {}", name_, step, what)
                                          : fmt::format("controller '{}': {}", name_, what);
    if (run_) run_->remember(message, cause);
    throw run_error("{}", message);
  }

  // The factory's context: a new object with a new params dict for every call, so that a
  // controller that changes its context (ctx.params["gain"] *= 2) changes only its own.
  py::object new_context() const {
    PyContext ctx = state_->context;
    ctx.params = py::dict();
    for (const auto& [key, value] : params_) {
      if (const auto* d = std::get_if<double>(&value)) ctx.params[py::str(key)] = *d;
      else if (const auto* i = std::get_if<long long>(&value)) ctx.params[py::str(key)] = *i;
      else if (const auto* b = std::get_if<bool>(&value)) ctx.params[py::str(key)] = *b;
      else if (const auto* s = std::get_if<std::string>(&value)) ctx.params[py::str(key)] = *s;
    }
    return py::cast(std::move(ctx));
  }

  void build(const char* when) {
    State& s = *state_;
    try {
      InStep in_step(run_.get());
      s.object = kind_->factory(new_context());
    } catch (py::error_already_set& e) {
      fail(-1, fmt::format("the factory of kind '{}' raised {}: {}", kind_->kind, when, describe_exception(e)),
           e.value());
    }
    if (py::hasattr(s.object, "plan")) {
      s.plan = s.object.attr("plan");
    } else if (PyCallable_Check(s.object.ptr())) {
      s.plan = s.object;
    } else {
      fail(-1, fmt::format("the factory of kind '{}' returned {}, which has no plan(observation) and is not callable",
                           kind_->kind, std::string(py::str(py::type::of(s.object)))),
           py::handle());
    }
    fresh_ = true;
  }

  void read_decision(int t, int m, const py::object& result, Plan& out, std::span<double> diagnostics) {
    py::object u_object = result, cost = py::none(), diag = py::none();
    if (py::isinstance<py::tuple>(result)) {
      const auto parts = result.cast<py::tuple>();
      if (parts.size() < 1 || parts.size() > 3)
        fail(t, fmt::format("plan returned a tuple of {} items; a tuple is read as (u, cost) or (u, cost, "
                            "diagnostics): return u itself as a list or a numpy array, not a tuple",
                            parts.size()),
             py::handle());
      u_object = parts[0];
      if (parts.size() > 1) cost = parts[1];
      if (parts.size() > 2) diag = parts[2];
    }
    const std::string layout = fmt::format("{} numbers (u = [the base's inputs, dq1..dqn], the Jacobian's columns)", m);
    if (u_object.is_none()) fail(t, fmt::format("plan returned None for the input; it must be {}", layout), py::handle());
    if (!real_numbers(u_object))
      fail(t, fmt::format("plan returned {} for the input; it must be {}", what_it_is(u_object), layout), py::handle());
    auto u = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(u_object);
    if (u.ndim() != 1 || u.shape(0) != m) {
      std::string shape;
      for (py::ssize_t i = 0; i < u.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(u.shape(i));
      if (u.ndim() == 1) shape += ",";
      fail(t, fmt::format("plan returned an input of shape ({}); it must have shape ({},): {}", shape, m, layout),
           py::handle());
    }
    out.u[0].resize(m);
    for (int j = 0; j < m; ++j) {
      const double v = u.at(j);
      if (!std::isfinite(v)) fail(t, fmt::format("plan returned u[{}] = {}; every input must be finite", j, v), py::handle());
      out.u[0](j) = v;
    }
    out.cost = std::numeric_limits<double>::quiet_NaN();
    if (!cost.is_none()) {
      if (!real_number(cost))
        fail(t, fmt::format("plan returned a predicted cost that is not a number: {}; it must be a real number (or None)",
                            what_it_is(cost)),
             py::handle());
      const double c = py::float_(cost);
      if (!std::isfinite(c)) fail(t, fmt::format("plan returned a predicted cost of {}; it must be finite (or None)", c), py::handle());
      out.cost = c;
    }
    if (diag.is_none()) return;
    if (diagnostics_.empty())
      fail(t, fmt::format("plan returned diagnostics, but kind '{}' declares none (register_controller(..., diagnostics=[...]))",
                          kind_->kind),
           py::handle());
    if (py::isinstance<py::dict>(diag)) {
      for (const auto& [key, value] : diag.cast<py::dict>()) {
        const std::string k = py::str(key);
        std::size_t j = 0;
        while (j < diagnostics_.size() && diagnostics_[j].name != k) ++j;
        if (j == diagnostics_.size())
          fail(t, fmt::format("plan returned a diagnostic '{}' that kind '{}' does not declare", k, kind_->kind), py::handle());
        diagnostics[j] = number(t, value, k);
      }
      return;
    }
    const auto values = real_numbers(diag) ? py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(diag)
                                           : py::array_t<double, py::array::c_style | py::array::forcecast>();
    if (!values || values.ndim() != 1 || static_cast<std::size_t>(values.shape(0)) != diagnostics_.size())
      fail(t, fmt::format("plan returned diagnostics that are not {} numbers (one per declared diagnostic) or a dict",
                          diagnostics_.size()),
           py::handle());
    for (std::size_t j = 0; j < diagnostics_.size(); ++j) diagnostics[j] = values.at(static_cast<py::ssize_t>(j));
  }

  double number(int t, py::handle value, const std::string& what) {
    if (!real_number(value))
      fail(t, fmt::format("diagnostic '{}' is not a number: {}", what, what_it_is(value)), py::handle());
    return py::float_(py::reinterpret_borrow<py::object>(value));
  }

  // Real numbers as plan returns them: bools, ints and floats (Python's or numpy's) or
  // arrays of them. Strings ("1.5"), complex numbers and objects are refused, though
  // float() and numpy's casts would take some of them.
  static bool real_numbers(py::handle object) {
    if (py::isinstance<py::array>(object)) return real_kind(py::reinterpret_borrow<py::array>(object).dtype().kind());
    if (py::isinstance<py::str>(object) || py::isinstance<py::bytes>(object)) return false;
    py::array a;
    try {
      a = py::array::ensure(object);
    } catch (py::error_already_set&) {
      return false;
    }
    if (!a) {
      PyErr_Clear();
      return false;
    }
    return real_kind(a.dtype().kind());
  }
  static bool real_kind(char kind) { return kind == 'b' || kind == 'i' || kind == 'u' || kind == 'f'; }
  static bool real_number(py::handle object) {
    if (PyFloat_Check(object.ptr()) || PyLong_Check(object.ptr())) return true;
    return py::hasattr(object, "dtype") && real_numbers(object) && py::array::ensure(object).ndim() == 0;
  }
  static std::string what_it_is(py::handle object) {
    std::string type = py::str(py::type::of(object));
    if (py::hasattr(object, "dtype")) type += " of dtype " + std::string(py::str(object.attr("dtype")));
    return type;
  }

  std::string name_;
  std::shared_ptr<PythonKind> kind_;
  DiagnosticList diagnostics_;
  ParamList params_;
  std::shared_ptr<RunContext> run_;
  std::unique_ptr<State> state_;
  std::thread::id thread_;
  bool fresh_ = false;  // the object was built and no step has used it
};

ParamSpec param_spec(const std::string& kind, const std::string& name, py::handle fallback) {
  ParamSpec p;
  p.name = name;
  p.doc = "a parameter of the Python kind " + kind;
  if (py::isinstance<py::bool_>(fallback)) {
    p.type = ParamType::boolean;
    p.fallback = fallback.cast<bool>();
  } else if (py::isinstance<py::int_>(fallback)) {
    p.type = ParamType::integer;
    p.fallback = fallback.cast<long long>();
    p.min = -9.0e15;  // integers a double holds exactly
    p.max = 9.0e15;
  } else if (py::isinstance<py::float_>(fallback)) {
    const double v = fallback.cast<double>();
    if (!std::isfinite(v)) throw usage_error("parameter {} of kind {}: the default {} is not finite", name, kind, v);
    p.type = ParamType::real;
    p.fallback = v;
  } else {
    throw usage_error("parameter {} of kind {}: the default must be a bool, an int or a float, got {}", name, kind,
                      std::string(py::str(py::type::of(fallback))));
  }
  return p;
}

void register_kind(const std::string& kind, py::object factory, const std::vector<std::pair<std::string, py::object>>& params,
                   const std::vector<std::tuple<std::string, std::string, std::string>>& diagnostics,
                   const std::string& summary) {
  if (!PyCallable_Check(factory.ptr())) throw usage_error("register_controller: the factory of kind {} is not callable", kind);
  auto state = std::make_shared<PythonKind>();
  state->kind = kind;
  state->factory = factory;
  // A parameter is set as controllers.NAME.<param> and a diagnostic is a column of the
  // per-step files: each needs a name of its own that a file can spell.
  auto check_name = [&](const std::string& name, const char* what) {
    bool ok = !name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_');
    for (const char ch : name) ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
    if (!ok)
      throw usage_error("register_controller: kind {}: the {} name '{}' is not a name of letters, digits and _ "
                        "(not starting with a digit)",
                        kind, what, name);
  };
  for (const auto& [name, fallback] : params) {
    check_name(name, "parameter");
    if (name == "kind")
      throw usage_error("register_controller: kind {}: a parameter cannot be named 'kind' (controllers.NAME.kind "
                        "names the controller's kind)",
                        kind);
    state->params.push_back(param_spec(kind, name, fallback));
  }
  for (const auto& [name, unit, doc] : diagnostics) {
    check_name(name, "diagnostic");
    for (const auto& d : state->diagnostics)
      if (d.name == name)
        throw usage_error("register_controller: kind {} declares the diagnostic '{}' twice (each is a column of the "
                          "per-step files)",
                          kind, name);
    state->diagnostics.push_back(DiagnosticSpec{name, unit, doc});
  }
  if (state->diagnostics.size() > kMaxDiagnostics)
    throw usage_error("kind {} declares {} diagnostics, more than the {} a run records", kind, state->diagnostics.size(),
                      kMaxDiagnostics);
  auto& kinds = python_kinds();
  static int declarations = 0;
  const std::string text = summary.empty() ? "a controller defined in Python" : summary;
  if (auto it = kinds.find(kind); it != kinds.end()) {
    // Registered again (a notebook cell run again, perhaps edited): this registration
    // replaces the kind for the experiments loaded and the runs started from now on. A
    // run in progress keeps the registration it started with; an experiment loaded under
    // other declarations is refused by run (uampc/__init__.py).
    const PythonKind& old = *it->second;
    bool same = old.params.size() == state->params.size() && old.diagnostics.size() == state->diagnostics.size();
    for (std::size_t i = 0; same && i < old.params.size(); ++i)
      same = old.params[i].name == state->params[i].name && old.params[i].type == state->params[i].type &&
             old.params[i].fallback == state->params[i].fallback;
    for (std::size_t i = 0; same && i < old.diagnostics.size(); ++i)
      same = old.diagnostics[i].name == state->diagnostics[i].name && old.diagnostics[i].unit == state->diagnostics[i].unit;
    state->declaration = same ? old.declaration : ++declarations;
    redeclare_controller_kind(kind, text, state->params);
    it->second = state;
    return;
  }
  state->declaration = ++declarations;
  ControllerKind k;
  k.kind = kind;
  k.summary = text;
  k.params = state->params;
  k.make = [](const ControllerSpec& spec, const ControllerContext& c) -> std::unique_ptr<Controller> {
    py::gil_scoped_acquire gil;
    auto run = run_of(spec);
    auto controller = std::make_unique<PythonController>(spec, kind_of(spec, run), run, c);
    controller->keep_thread_state(gil);
    return controller;
  };
  k.reread = [](const ControllerSpec& spec) { return spec.params; };
  register_controller_kind(std::move(k));
  kinds.emplace(kind, state);
}

// An Observation made in Python, to try a controller without a run: every array is
// copied and checked for its shape; `history` defaults to h held for steps 0..t and
// `nominal` to t + 1 rows of zeros.
PyObservation new_observation(int t, double tau, const py::object& theta, const py::object& base, const py::object& pose,
                              const py::object& jacobian, const py::object& h, const py::object& history, const py::object& error,
                              const py::object& nominal) {
  if (t < 0) throw usage_error("Observation: t must be >= 0, got {}", t);
  if (!(tau > 0) || !std::isfinite(tau)) throw usage_error("Observation: tau must be a finite number > 0 (s), got {}", tau);
  PyObservation o;
  o.t = t;
  o.tau = tau;
  // An array left out (None) is zeros.
  auto fixed = [](py::handle a, auto zero, const char* what) {
    using M = decltype(zero);
    return a.is_none() ? M(M::Zero()) : to_fixed<M::RowsAtCompileTime, M::ColsAtCompileTime>(a, what);
  };
  // theta and the Jacobian take the robot's sizes: 1 + n and 6 x m (the Fetch's 8 and
  // 6 x 9 when left out).
  const int theta_size = theta.is_none() ? 8 : leading_size(theta);
  if (theta_size < 2 || theta_size > kMaxTheta)
    throw usage_error("Observation: theta (psi, q1..qn) must have 1 + n entries, 1 <= n <= {}, got {}", kMaxJoints,
                      theta_size);
  o.theta = theta.is_none() ? VecQ(VecQ::Zero(8)) : to_matrix<VecQ>(theta, "Observation: theta (psi, q1..qn)", theta_size, 1);
  o.base = fixed(base, Eigen::Matrix<double, 2, 1>{}, "Observation: base (x, y)");
  o.pose = fixed(pose, Vec6{}, "Observation: pose");
  int m = 9;
  if (!jacobian.is_none()) {
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(jacobian);
    m = a && a.ndim() == 2 && a.shape(0) == kPose ? static_cast<int>(a.shape(1)) : 0;
    if (m < 1 || m > kMaxInput) {
      std::string got;
      for (py::ssize_t i = 0; a && i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
      throw usage_error("Observation: jacobian must have shape (6, m), 1 <= m <= {} the robot's inputs, got ({})",
                        kMaxInput, got);
    }
  }
  o.jacobian = jacobian.is_none() ? Mat6U(Mat6U::Zero(kPose, m)) : to_matrix<Mat6U>(jacobian, "Observation: jacobian", kPose, m);
  o.h = fixed(h, Vec3{}, "Observation: h");
  o.error = fixed(error, Vec6{}, "Observation: error");
  bool finite = o.theta.allFinite() && o.base.allFinite() && o.pose.allFinite() && o.jacobian.allFinite() &&
                o.h.allFinite() && o.error.allFinite();
  auto rows = [](py::handle a, int width, const char* what) {
    auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!arr || arr.ndim() != 2 || arr.shape(1) != width)
      throw usage_error("Observation: {} must be an array of shape (n, {})", what, width);
    py::array_t<double> copy({arr.shape(0), static_cast<py::ssize_t>(width)});
    std::copy(arr.data(), arr.data() + arr.size(), copy.mutable_data());
    return copy;
  };
  const auto n = static_cast<py::ssize_t>(t) + 1;
  if (history.is_none()) {
    o.history.assign(static_cast<std::size_t>(n), o.h);
  } else {
    const auto given = rows(history, kHuman, "history h(0..t)");
    if (given.shape(0) != n)
      throw usage_error("Observation: history h(0..t) must have t + 1 = {} rows, got {}", n, given.shape(0));
    o.history.resize(static_cast<std::size_t>(n));
    std::memcpy(o.history.data()->data(), given.data(), sizeof(double) * static_cast<std::size_t>(n) * kHuman);
    for (const auto& row : o.history) finite = finite && row.allFinite();
  }
  if (nominal.is_none()) {
    o.nominal = py::array_t<double>({n, static_cast<py::ssize_t>(kPose)});
    std::fill(o.nominal.mutable_data(), o.nominal.mutable_data() + o.nominal.size(), 0.0);
  } else {
    o.nominal = rows(nominal, kPose, "nominal r(0..T)");
    if (o.nominal.shape(0) < n)
      throw usage_error("Observation: nominal r(0..T) must have at least t + 1 = {} rows, got {}", n, o.nominal.shape(0));
  }
  if (!finite) throw usage_error("Observation: every value must be finite");
  o.nominal.attr("setflags")(py::arg("write") = false);
  return o;
}

// A ControllerContext made in Python, to build a controller without a run: weights as a
// number (times I), a diagonal or a matrix.
PyContext new_context(const std::string& name, const std::string& kind, const py::object& params, const py::object& Q,
                      const py::object& R, int horizon, double tau, const py::object& mu, const py::object& sigma,
                      const std::string& process, const py::object& max_input, const py::object& lower, const py::object& upper) {
  auto weight = [](py::handle w, auto zero, const char* what) {
    using M = decltype(zero);
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(w);
    if (a && a.ndim() == 0) return M(M::Identity() * *a.data());
    if (a && a.ndim() == 1 && a.shape(0) == M::RowsAtCompileTime) {
      M m = M::Zero();
      for (int i = 0; i < M::RowsAtCompileTime; ++i) m(i, i) = a.at(i);
      return m;
    }
    return to_fixed<M::RowsAtCompileTime, M::ColsAtCompileTime>(w, what);
  };
  if (horizon < 1) throw usage_error("ControllerContext: horizon must be >= 1, got {}", horizon);
  if (!(tau > 0) || !std::isfinite(tau)) throw usage_error("ControllerContext: tau must be a finite number > 0 (s), got {}", tau);
  PyContext c;
  c.name = name;
  c.kind = kind;
  c.params = params.is_none() ? py::dict() : py::dict(py::reinterpret_borrow<py::object>(params));
  c.Q = to_numpy(weight(Q, Mat6{}, "ControllerContext: Q"));
  // The input count m: R's when it is an array, else max_input's length, else the Fetch's 9.
  int m = 9;
  {
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(R);
    if (a && a.ndim() >= 1) m = static_cast<int>(a.shape(0));
    else if (!max_input.is_none()) m = leading_size(max_input);
    if (m < 1 || m > kMaxInput)
      throw usage_error("ControllerContext: R must be a number, m numbers or m x m with 1 <= m <= {}, got m = {}",
                        kMaxInput, m);
    if (a && a.ndim() == 0) c.R = to_numpy(MatU(MatU::Identity(m, m) * *a.data()));
    else if (a && a.ndim() == 1) c.R = to_numpy(MatU(a.size() == m ? MatU(to_matrix<VecU>(R, "ControllerContext: R", m, 1).asDiagonal()) : MatU()));
    else c.R = to_numpy(to_matrix<MatU>(R, "ControllerContext: R", m, m));
  }
  c.horizon = horizon;
  c.tau = tau;
  c.mu = to_numpy(mu.is_none() ? Vec3(Vec3::Zero()) : to_fixed<kHuman, 1>(mu, "ControllerContext: mu"));
  c.sigma = to_numpy(sigma.is_none() ? Mat3(Mat3::Zero()) : to_fixed<kHuman, kHuman>(sigma, "ControllerContext: sigma"));
  c.process = process;
  // No limits unless given: m inputs, and the joints as many as lower/upper give (or m - 2,
  // the Fetch's kind of base, when neither does).
  constexpr double inf = std::numeric_limits<double>::infinity();
  const int n = !lower.is_none() ? leading_size(lower) : !upper.is_none() ? leading_size(upper) : std::max(1, m - 2);
  if (n < 1 || n > kMaxJoints)
    throw usage_error("ControllerContext: lower and upper must hold n joint limits, 1 <= n <= {}, got {}", kMaxJoints, n);
  c.max_input = to_numpy(max_input.is_none() ? VecU(VecU::Constant(m, inf))
                                             : to_matrix<VecU>(max_input, "ControllerContext: max_input", m, 1));
  c.lower = to_numpy(lower.is_none() ? VecJ(VecJ::Constant(n, -inf)) : to_matrix<VecJ>(lower, "ControllerContext: lower", n, 1));
  c.upper = to_numpy(upper.is_none() ? VecJ(VecJ::Constant(n, inf)) : to_matrix<VecJ>(upper, "ControllerContext: upper", n, 1));
  for (auto* a : {&c.Q, &c.R, &c.mu, &c.sigma, &c.max_input, &c.lower, &c.upper})
    a->attr("setflags")(py::arg("write") = false);
  return c;
}

}  // namespace

std::map<std::string, std::shared_ptr<PythonKind>> python_kinds_now() { return python_kinds(); }

namespace {
// The getter of an Observation's array: made from the value when first read, then kept.
template <typename M>
auto array_of(M PyObservation::*value, py::object PyObservation::*array) {
  return [value, array](PyObservation& o) {
    if (!(o.*array)) o.*array = to_numpy(o.*value);
    return o.*array;
  };
}
}  // namespace

void add_controllers(py::module_& m) {
  py::class_<PyContext>(m, "ControllerContext",
                        "What a Python controller's factory receives: the controller's name, kind and parameters, and "
                        "the settings of the grid point it runs at.")
      .def(py::init(&new_context), py::kw_only(), py::arg("name") = "controller", py::arg("kind") = "",
           py::arg("params") = py::none(), py::arg("Q") = 1.0, py::arg("R") = 1.0, py::arg("horizon") = 5,
           py::arg("tau") = 0.1, py::arg("mu") = py::none(), py::arg("sigma") = py::none(),
           py::arg("process") = "random_walk", py::arg("max_input") = py::none(), py::arg("lower") = py::none(),
           py::arg("upper") = py::none(),
           "A context made by hand, to build a controller without a run (a run makes its own): Q (6, 6) and R "
           "(9, 9) as a number (times I), a diagonal or a matrix; mu (3,) and sigma (3, 3) default to zero; the "
           "limits to none (+-inf).")
      .def_readonly("name", &PyContext::name, "the controller's name (its key under controllers:)")
      .def_readonly("kind", &PyContext::kind, "the controller's kind")
      .def_readonly("params", &PyContext::params, "the kind's parameters as the experiment sets them (a new dict for every factory call)")
      .def_readonly("Q", &PyContext::Q, "controller.Q (6, 6), the weight of the pose error in e' Q e")
      .def_readonly("R", &PyContext::R, "controller.R (9, 9), the weight of the input in u' R u")
      .def_readonly("horizon", &PyContext::horizon, "controller.horizon, H (steps)")
      .def_readonly("tau", &PyContext::tau, "simulation.tau, the control period (s)")
      .def_readonly("mu", &PyContext::mu, "the human model's mean step mu (3,) (m per step), as BHU believes it")
      .def_readonly("sigma", &PyContext::sigma, "the human model's step covariance q Sigma (3, 3) (m^2), as BHU believes it")
      .def_readonly("process", &PyContext::process, "human.process: the process the human's offsets follow (random_walk, ...)")
      .def_readonly("max_input", &PyContext::max_input, "the largest |u_i| of the plant (9,) (m/s or rad/s per the base model, then rad/s; inf: none)")
      .def_readonly("lower", &PyContext::lower, "the arm joints' lower position limits (7,) (rad; -inf: none)")
      .def_readonly("upper", &PyContext::upper, "the arm joints' upper position limits (7,) (rad; inf: none)")
      .def("__repr__", [](const PyContext& c) {
        return fmt::format("<ControllerContext {} (kind {}), H = {}, tau = {}>", c.name, c.kind, c.horizon, c.tau);
      });
  py::class_<PyObservation>(m, "Observation",
                            "The world at step t, as a C++ controller sees it (controllers/controller.hpp), as numpy "
                            "arrays.")
      .def(py::init(&new_observation), py::kw_only(), py::arg("t") = 0, py::arg("tau") = 0.1,
           py::arg("theta") = py::none(), py::arg("base") = py::none(),
           py::arg("pose") = py::none(), py::arg("jacobian") = py::none(),
           py::arg("h") = py::none(), py::arg("history") = py::none(),
           py::arg("error") = py::none(), py::arg("nominal") = py::none(),
           "An observation made by hand, to call a controller's plan without a run. Every array is copied and "
           "checked for its shape; an array left out is zeros, history defaults to h held over steps 0..t and nominal to t + 1 rows of zeros.")
      .def_readonly("t", &PyObservation::t, "the step t = 0..T-1 whose input u(t) plan decides (int). The per-step arrays' row t holds its "
                    "outcome, numbered t + 1 there: u(t) and s(t + 1)")
      .def_readonly("tau", &PyObservation::tau, "the control period tau (s)")
      .def_property_readonly("theta", array_of(&PyObservation::theta, &PyObservation::theta_array),
                             "theta(t) = [psi, q1..qn] (1 + n,): the base heading and the chain's joints (rad, m for a prismatic joint)")
      .def_property_readonly("base", array_of(&PyObservation::base, &PyObservation::base_array),
                             "the base position [x, y] (2,) (m)")
      .def_property_readonly("pose", array_of(&PyObservation::pose, &PyObservation::pose_array),
                             "s(t) = [x, y, z, roll, pitch, yaw] (6,): the gripper pose (m, rad)")
      .def_property_readonly("jacobian", array_of(&PyObservation::jacobian, &PyObservation::jacobian_array),
                             "J(theta(t)) = ds/du (6, m), m the robot's inputs: s(t + 1) ~ s(t) + tau J u(t)")
      .def_property_readonly("h", array_of(&PyObservation::h, &PyObservation::h_array), "the human's offset h(t) (3,) (m)")
      .def_property_readonly(
          "history",
          [](PyObservation& o) {
            if (!o.history_array) {
              const auto n = static_cast<py::ssize_t>(o.history.size());
              py::array_t<double> a({n, static_cast<py::ssize_t>(kHuman)});
              if (n > 0) std::memcpy(a.mutable_data(), o.history.data()->data(), sizeof(double) * static_cast<std::size_t>(n) * kHuman);
              o.history_array = std::move(a);
            }
            return o.history_array;
          },
          "h(0..t) (t + 1, 3) (m): row k is h(k)")
      .def_property_readonly("error", array_of(&PyObservation::error, &PyObservation::error_array),
                             "e(t) = s(t) - (r(t) + D h(t)) (6,), orientation wrapped to (-pi, pi] (m, rad)")
      .def_readonly("nominal", &PyObservation::nominal, "the nominal trajectory r(0..T) (T + 1, 6) (m, rad), read-only: row k is r(k), so the per-step "
                    "arrays' nominal r(1..T) is nominal[1:]")
      .def("window", &PyObservation::window, py::arg("H"),
           "window(H) -> r(t..t+H) (H + 1, 6) (m, rad), the last row held beyond the end: the ua_dare kind's "
           "reference window")
      .def("__repr__", [](const PyObservation& o) { return fmt::format("<Observation t = {}>", o.t); });
  m.def("_register_controller", &register_kind, py::arg("kind"), py::arg("factory"), py::arg("params"),
        py::arg("diagnostics"), py::arg("summary"));
  m.def("_kind_declarations", [] {
    std::map<std::string, int> out;
    for (const auto& [kind, state] : python_kinds()) out[kind] = state->declaration;
    return out;
  });
  m.def("_controller_kinds", [] {
    std::vector<std::string> out;
    for (const auto& k : controller_kinds()) out.push_back(k.kind);
    return out;
  });
}

}  // namespace uampc::python
