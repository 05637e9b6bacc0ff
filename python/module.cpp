// _uampc, the extension behind the Python package uampc (python/uampc/__init__.py): the
// pipeline of `uampc run` (load_experiment -> run_experiment -> the table's cells), the
// kinematics of `uampc kinematics` and one ua-DARE solve, on the library's own calls.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "config/config.hpp"
#include "experiment/runner.hpp"
#include "output/compare.hpp"
#include "output/names.hpp"
#include "output/report.hpp"
#include "robot/robot.hpp"
#include "solvers/ua_dare.hpp"
#include "uampc/version.hpp"
#include "world/data_dir.hpp"

namespace uampc::python {

Exceptions& exceptions() {
  static Exceptions e;
  return e;
}

namespace {

namespace fs = std::filesystem;

// An experiment as `uampc validate` checks it, with what it was loaded from, so that
// run(trials=N) reloads it with `trials` overridden as `uampc run --trials N` does.
struct LoadedExperiment {
  fs::path file;
  std::vector<Override> overrides;
  std::shared_ptr<const Experiment> experiment;
};

std::shared_ptr<const Experiment> load_checked(const fs::path& file, const std::vector<Override>& overrides) {
  auto e = std::make_shared<const Experiment>(load_experiment(file, overrides));
  // What `validate` and `run` check besides the output directory and the limits.
  if (e->output.reference) {
    check_comparable(make_table(*e));
    read_reference_table(*e->output.reference);
  }
  return e;
}

LoadedExperiment load(const fs::path& file, const std::vector<std::pair<std::string, std::string>>& overrides) {
  LoadedExperiment l{file, {}, nullptr};
  for (const auto& [key, value] : overrides) {
    if (key.empty()) throw usage_error("an override needs a key: got '' = '{}'", value);
    l.overrides.push_back(Override{key, value});
  }
  l.experiment = load_checked(file, l.overrides);
  return l;
}

// Cells of one file as columns: numbers as float64 (NaN for an undefined statistic, blank
// in the CSV), counts as int64, labels as lists of str.
py::dict columns(const std::vector<std::string>& header, const std::vector<std::vector<TableCell>>& rows) {
  py::dict out;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const bool text = !rows.empty() && std::holds_alternative<std::string>(rows.front()[c]);
    const bool count = !rows.empty() && std::holds_alternative<long long>(rows.front()[c]);
    const auto n = static_cast<py::ssize_t>(rows.size());
    if (text) {
      py::list l;
      for (const auto& r : rows) l.append(std::get<std::string>(r[c]));
      out[py::str(header[c])] = l;
    } else if (count) {
      py::array_t<long long> a(n);
      for (py::ssize_t i = 0; i < n; ++i) a.mutable_data()[i] = std::get<long long>(rows[static_cast<std::size_t>(i)][c]);
      out[py::str(header[c])] = a;
    } else {
      py::array_t<double> a(n);
      for (py::ssize_t i = 0; i < n; ++i) a.mutable_data()[i] = std::get<double>(rows[static_cast<std::size_t>(i)][c]);
      out[py::str(header[c])] = a;
    }
  }
  return out;
}

// Keeps what a run hands out besides the table: every trial's row (in job order, one call
// at a time) and, when asked, every trace (from the workers, concurrently).
class CollectingSink final : public RunSink {
 public:
  struct TrialTraces {
    int point = 0, trial = 0;
    HumanPath human;
    std::vector<std::pair<std::string, Trace>> controllers;
  };
  void trials(std::span<const TrialCosts> rows) override { rows_.insert(rows_.end(), rows.begin(), rows.end()); }
  void traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) override {
    TrialTraces t{point, trial, human, {}};
    for (const auto& c : traces) t.controllers.emplace_back(*c.name, *c.steps);
    std::lock_guard lock(mutex_);
    traces_.push_back(std::move(t));
  }
  std::vector<TrialCosts> rows_;
  std::vector<TrialTraces> traces_;

 private:
  std::mutex mutex_;
};

template <typename F>
py::array_t<double> per_step(const Trace& t, int width, F value) {
  const auto n = static_cast<py::ssize_t>(t.steps.size());
  py::array_t<double> a = width == 0 ? py::array_t<double>(n) : py::array_t<double>({n, static_cast<py::ssize_t>(width)});
  double* d = a.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) value(t.steps[static_cast<std::size_t>(i)], d + i * std::max(width, 1));
  return a;
}

py::dict trace_arrays(const Trace& t) {
  py::dict out;
  const auto n = static_cast<py::ssize_t>(t.steps.size());
  py::array_t<long long> steps(n);
  for (py::ssize_t i = 0; i < n; ++i) steps.mutable_data()[i] = t.steps[static_cast<std::size_t>(i)].t;
  out["t"] = steps;
  auto vec = [&](const char* name, auto member, int width) {
    out[name] = per_step(t, width, [member, width](const StepRecord& r, double* d) {
      for (int j = 0; j < width; ++j) d[j] = (r.*member)(j);
    });
  };
  vec("pose", &StepRecord::pose, kPose);
  vec("nominal", &StepRecord::nominal, kPose);
  vec("reference", &StepRecord::reference, kPose);
  vec("error", &StepRecord::error, kPose);
  vec("u", &StepRecord::u, kInput);
  auto scalar = [&](const char* name, double StepRecord::*member) {
    out[name] = per_step(t, 0, [member](const StepRecord& r, double* d) { *d = r.*member; });
  };
  scalar("stage_cost", &StepRecord::stage_cost);
  scalar("cumulative_cost", &StepRecord::cumulative_cost);
  scalar("stage_tracking", &StepRecord::stage_tracking);
  scalar("stage_effort", &StepRecord::stage_effort);
  py::dict diagnostics;
  for (std::size_t j = 0; j < t.columns.size(); ++j) {
    py::array_t<double> a(n);
    for (py::ssize_t i = 0; i < n; ++i) a.mutable_data()[i] = t.row(static_cast<std::size_t>(i))[j];
    diagnostics[py::str(t.columns[j].name)] = a;
  }
  out["diagnostics"] = diagnostics;
  return out;
}

// run_experiment on another thread while this one, the caller's, waits without the GIL and
// looks for a pending signal (Ctrl-C) every 50 ms: KeyboardInterrupt sets the stop flag,
// the workers finish their jobs and the interrupt is raised once they have.
py::dict run(const LoadedExperiment& loaded, std::optional<long long> trials, std::optional<int> threads,
             bool per_step_traces) {
  std::shared_ptr<const Experiment> e = loaded.experiment;
  if (trials) {
    if (*trials < 1) throw usage_error("trials must be an integer >= 1, got {}", *trials);
    std::vector<Override> overrides = loaded.overrides;
    overrides.push_back(Override{"trials", std::to_string(*trials)});
    e = load_checked(loaded.file, overrides);
  }
  if (threads && *threads < 0) throw usage_error("threads must be >= 1 (or 0 for all cores), got {}", *threads);

  CollectingSink sink;
  std::atomic<bool> stop{false};
  RunOptions opts;
  opts.threads = threads.value_or(0);
  opts.trials = true;
  opts.traces = per_step_traces;
  opts.stop = &stop;

  forget_controller_failures();
  Results results;
  std::exception_ptr failure;
  bool interrupted = false;
  PyObject *type = nullptr, *value = nullptr, *traceback = nullptr;
  {
    py::gil_scoped_release release;
    std::mutex mutex;
    std::condition_variable cv;
    bool done = false;
    std::thread runner([&] {
      try {
        results = run_experiment(*e, opts, &sink);
      } catch (...) {
        failure = std::current_exception();
      }
      std::lock_guard lock(mutex);
      done = true;
      cv.notify_all();
    });
    for (;;) {
      {
        std::unique_lock lock(mutex);
        if (cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) break;
      }
      if (interrupted) continue;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        stop = true;
        PyErr_Fetch(&type, &value, &traceback);
      }
    }
    runner.join();
  }
  if (interrupted) {
    forget_controller_failures();
    PyErr_Restore(type, value, traceback);
    throw py::error_already_set();
  }
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const Error& err) {
      if (err.kind() == Error::Kind::run) raise_run_error(err);
      forget_controller_failures();
      throw;
    }
  }
  forget_controller_failures();

  py::dict out;
  const TableCells table = table_cells(results.table);
  out["header"] = table.header;
  out["table"] = columns(table.header, table.rows);
  const std::vector<std::string> trial_header = columns_of(output_names(results.table), NameSpace::trials_csv);
  std::vector<std::vector<TableCell>> trial_rows;
  trial_rows.reserve(sink.rows_.size());
  for (const auto& r : sink.rows_) trial_rows.push_back(trial_cells(results.table, r));
  out["trial_header"] = trial_header;
  out["trials"] = columns(trial_header, trial_rows);
  out["threads"] = results.threads;
  out["controllers"] = results.table.controllers;
  out["baseline"] = results.table.controllers.at(results.table.baseline);
  py::dict steps;
  std::sort(sink.traces_.begin(), sink.traces_.end(),
            [](const auto& a, const auto& b) { return std::tie(a.point, a.trial) < std::tie(b.point, b.trial); });
  for (const auto& t : sink.traces_) {
    py::dict trial;
    const auto n = static_cast<py::ssize_t>(t.human.h.size());
    py::array_t<double> h({n, static_cast<py::ssize_t>(kHuman)});
    for (py::ssize_t i = 0; i < n; ++i)
      for (int j = 0; j < kHuman; ++j) h.mutable_data()[i * kHuman + j] = t.human.h[static_cast<std::size_t>(i)](j);
    trial["human"] = h;
    for (const auto& [name, trace] : t.controllers) trial[py::str(name)] = trace_arrays(trace);
    steps[py::make_tuple(t.point, t.trial)] = trial;
  }
  out["steps"] = steps;
  return out;
}

py::dict describe(const LoadedExperiment& l) {
  const Experiment& e = *l.experiment;
  py::dict d;
  d["config_file"] = e.config_file.string();
  d["seed"] = e.seed;
  d["trials"] = e.trials;
  d["controllers"] = e.controller_names;
  d["baseline"] = e.controller_names.at(e.baseline);
  d["per_step"] = e.output.per_step;
  d["output_directory"] = e.output.directory.string();
  py::list grid;
  for (const auto& gp : e.grid) {
    py::dict coords;
    for (const auto& c : gp.coordinates) coords[py::str(c.key)] = c.value;
    grid.append(coords);
  }
  d["grid"] = grid;
  py::list kinds;
  for (const auto& spec : e.grid.front().settings.controllers) kinds.append(spec.kind);
  d["kinds"] = kinds;
  d["resolved"] = e.resolved;
  return d;
}

Robot make_robot(std::optional<fs::path> urdf, const std::string& base_model, const std::string& root,
                 const std::string& tip, std::optional<std::vector<std::pair<std::string, double>>> locked,
                 double track_width) {
  RobotSpec spec;
  spec.urdf = urdf ? *urdf : data_file("fetch.urdf");
  spec.root = root;
  spec.tip = tip;
  spec.base_model = parse_base_model(base_model);
  if (!std::isfinite(track_width)) throw usage_error("track_width is {}; values must be finite", track_width);
  spec.track_width = track_width;
  if (locked) {
    spec.locked.clear();
    for (const auto& [name, value] : *locked) {
      if (!std::isfinite(value)) throw usage_error("locked joint {} is {}; values must be finite", name, value);
      spec.locked.push_back(LockedJoint{name, value});
    }
  }
  return Robot::load(spec);
}

RobotState robot_state(py::handle joints, py::handle base) {
  RobotState x;
  x.theta = to_fixed<kTheta, 1>(joints, "joints (psi, q1, ..., q7)");
  x.base = to_fixed<2, 1>(base, "base (x, y)");
  if (!x.theta.allFinite() || !x.base.allFinite()) throw usage_error("joints and base must be finite");
  return x;
}

py::dict ua_dare(py::handle B, py::handle ref, py::handle e0, py::handle Q, py::handle R, py::handle mu,
                 py::handle sigma) {
  Horizon h;
  h.B = to_fixed<kPose, kInput>(B, "B");
  auto window = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(ref);
  if (!window || window.ndim() != 2 || window.shape(1) != kPose || window.shape(0) < 2 ||
      window.shape(0) > kMaxHorizon + 1)
    throw usage_error("ref must be the window r(0..H) as an array of shape (H + 1, 6) with 1 <= H <= {}", kMaxHorizon);
  h.H = static_cast<int>(window.shape(0)) - 1;
  for (int k = 0; k <= h.H; ++k)
    for (int j = 0; j < kPose; ++j) h.ref[static_cast<std::size_t>(k)](j) = window.at(k, j);
  h.e0 = to_fixed<kPose, 1>(e0, "e0");
  Weights w{to_fixed<kPose, kPose>(Q, "Q"), to_fixed<kInput, kInput>(R, "R")};
  h.human.mu = to_fixed<kHuman, 1>(mu, "mu");
  h.human.sigma = to_fixed<kHuman, kHuman>(sigma, "sigma");
  validate_weights(w);
  validate_belief(h.human);
  validate_horizon(h, "ua_dare");
  const UaDareSolver solver(w);
  Plan plan;
  solver.solve(h, plan);
  py::array_t<double> u({static_cast<py::ssize_t>(h.H), static_cast<py::ssize_t>(kInput)});
  for (int k = 0; k < h.H; ++k)
    for (int j = 0; j < kInput; ++j) u.mutable_data()[k * kInput + j] = plan.u[static_cast<std::size_t>(k)](j);
  py::dict out;
  out["u0"] = to_numpy(plan.u[0]);
  out["plan"] = u;
  out["cost"] = plan.cost;
  out["P0"] = to_numpy(plan.P0);
  out["p0"] = to_numpy(plan.p0);
  out["c0"] = plan.c0;
  return out;
}

py::handle new_exception(const char* name, const char* doc, py::handle bases) {
  PyObject* type = PyErr_NewExceptionWithDoc(name, doc, bases.ptr(), nullptr);
  if (!type) throw py::error_already_set();
  return py::handle(type);  // kept for the life of the interpreter
}

}  // namespace

}  // namespace uampc::python

PYBIND11_MODULE(_uampc, m) {
  using namespace uampc;
  using namespace uampc::python;
  m.doc() = "The C++ core of the uampc package (import uampc, not this)";
  Exceptions& ex = exceptions();
  ex.error = new_exception("uampc.Error", "A failure uampc reports: the base of its exceptions.", PyExc_Exception);
  ex.config_error = new_exception(
      "uampc.ConfigError",
      "A bad experiment file, override or input: the message names the file, line and column or the key, "
      "and what is accepted (as `uampc validate` says it).",
      py::make_tuple(ex.error, py::handle(PyExc_ValueError)));
  ex.run_error = new_exception("uampc.RunError", "A run that started and failed (a diverged controller, ...).",
                               py::make_tuple(ex.error, py::handle(PyExc_RuntimeError)));
  ex.controller_error = new_exception(
      "uampc.ControllerError",
      "A Python controller failed during a run: the message names the grid point, the trial and the step; "
      "__cause__ is the exception it raised, if any.",
      py::make_tuple(ex.run_error));
  m.attr("Error") = ex.error;
  m.attr("ConfigError") = ex.config_error;
  m.attr("RunError") = ex.run_error;
  m.attr("ControllerError") = ex.controller_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString((e.kind() == Error::Kind::usage ? exceptions().config_error : exceptions().run_error).ptr(),
                      e.what());
    }
  });

  m.attr("__version__") = std::string(kVersion);
  m.def("_set_data_dirs", &set_data_dir_candidates, py::arg("dirs"));
  m.def("_data_dir", [] { return data_dir(); });

  py::class_<LoadedExperiment, std::shared_ptr<LoadedExperiment>>(m, "_Experiment")
      .def("describe", &describe)
      .def("validate_text", [](const LoadedExperiment& l) { return describe_experiment(*l.experiment); });
  m.def("_load", &load, py::arg("path"), py::arg("overrides"));
  m.def("_run", &run, py::arg("experiment"), py::arg("trials"), py::arg("threads"), py::arg("per_step"));

  py::class_<Robot>(m, "_Robot")
      .def(py::init(&make_robot), py::arg("urdf"), py::arg("base_model"), py::arg("root"), py::arg("tip"),
           py::arg("locked"), py::arg("track_width"))
      .def("pose_and_jacobian",
           [](const Robot& r, py::handle joints, py::handle base) {
             Vec6 s;
             Mat69 jac;
             r.pose_and_jacobian(robot_state(joints, base), s, jac);
             return py::make_tuple(to_numpy(s), to_numpy(jac));
           })
      .def("joint_names",
           [](const Robot& r) {
             std::vector<std::string> names;
             for (const auto& j : r.joints()) names.push_back(j.name);
             return names;
           })
      .def("urdf", [](const Robot& r) { return r.spec().urdf; })
      .def("base_model", [](const Robot& r) { return std::string(to_string(r.spec().base_model)); });
  m.def("_ua_dare", &ua_dare, py::arg("B"), py::arg("ref"), py::arg("e0"), py::arg("Q"), py::arg("R"), py::arg("mu"),
        py::arg("sigma"));
  m.attr("_max_horizon") = kMaxHorizon;
  add_controllers(m);
}
