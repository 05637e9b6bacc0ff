// _uampc, the extension behind the Python package uampc (python/uampc/__init__.py): the
// pipeline of `uampc run` (load_experiment -> run_experiment -> the table's cells), the
// kinematics of `uampc kinematics` and one ua-DARE solve, on the library's own calls.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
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
#include "output/publish.hpp"
#include "output/report.hpp"
#include "robot/robot.hpp"
#include "uampc/version.hpp"
#include "world/data_dir.hpp"

namespace uampc::python {

Exceptions& exceptions() {
  static Exceptions e;
  return e;
}

namespace {

namespace fs = std::filesystem;

// An experiment as `uampc validate` checks it. run uses it as it is (a copy with `trials`
// set when trials=N is given): the file is not read again.
struct LoadedExperiment {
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
  std::vector<Override> list;
  for (const auto& [key, value] : overrides) {
    if (key.empty()) throw usage_error("an override needs a key: got '' = '{}'", value);
    list.push_back(Override{key, value});
  }
  return LoadedExperiment{load_checked(file, list)};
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
  vec("u", &StepRecord::u, t.steps.empty() ? 0 : static_cast<int>(t.steps.front().u.size()));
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

// Every run in progress (register_run) and whether the interpreter is exiting. Never
// destroyed: a run's thread may still wait on `cv` when the process exits.
struct Runs {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::shared_ptr<RunContext>> active;
  bool exiting = false;
};
Runs& runs() {
  static auto* r = new Runs();
  return *r;
}

}  // namespace

std::shared_ptr<RunContext> run_of(const ControllerSpec& spec) {
  Runs& r = runs();
  std::lock_guard lock(r.mutex);
  for (const auto& run : r.active)
    for (const auto& gp : run->experiment->grid) {
      const auto& specs = gp.settings.controllers;
      if (!specs.empty() && &spec >= specs.data() && &spec < specs.data() + specs.size()) return run;
    }
  return nullptr;
}

namespace {

// Interrupts the Python steps of `run` that are in progress (GIL held): a step that never
// returns (a hung controller) ends with KeyboardInterrupt, which the controller takes as
// the stop (controllers.cpp).
void interrupt_steps(RunContext& run) {
  for (const unsigned long ident : run.in_step) PyThreadState_SetAsyncExc(ident, PyExc_KeyboardInterrupt);
}

// atexit: the interpreter is exiting while runs are in progress (a daemon thread inside
// run): each is stopped and this waits, without the GIL, until their C++ threads have
// ended, so that none of them touches Python once the interpreter is finalised (a thread
// that takes the GIL then is ended by Python, which unwinds it through C++ frames and
// aborts the process). The threads that called run then wait forever (see run): the
// process exits around them.
void stop_runs_at_exit() {
  Runs& r = runs();
  {
    std::lock_guard lock(r.mutex);
    r.exiting = true;
    for (const auto& run : r.active) {
      run->stop = true;
      interrupt_steps(*run);
    }
  }
  py::gil_scoped_release release;
  std::unique_lock lock(r.mutex);
  r.cv.wait(lock, [&] {
    return std::all_of(r.active.begin(), r.active.end(), [](const auto& run) { return run->native_done; });
  });
}

// Checks what `uampc run` checks before computing, the size of the work and of what is kept
// (the per-step arrays and the trial rows, counted as the files they would be).
void check_limits(const Experiment& e) {
  try {
    check_output_limits(estimate_outputs(e, std::nullopt, false));
  } catch (const Error& err) {
    std::string text = err.what();
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"write", "keep"},
                                   {"pass --force", "pass force=True"}})
      if (const auto at = text.find(from); at != std::string::npos) text.replace(at, from.size(), to);
    throw usage_error("{}", text);
  }
}

// run_experiment on another thread while this one, the caller's, waits without the GIL
// and, on the main thread, looks for a pending signal (Ctrl-C) every 20 ms:
// KeyboardInterrupt sets the stop flag and interrupts the Python steps in progress, the
// workers end their jobs within a step and the interrupt is raised once they have. A
// thread other than the main one never takes the GIL while it waits (Python ends a thread
// that takes it during the interpreter's exit).
py::dict run(const LoadedExperiment& loaded, std::optional<long long> trials, std::optional<int> threads,
             bool per_step_traces, bool trial_rows, bool force) {
  auto copy = std::make_shared<Experiment>(*loaded.experiment);
  if (trials) {
    if (*trials < 1 || *trials > std::numeric_limits<int>::max())
      throw usage_error("trials must be an integer >= 1 (and at most {}), got {}", std::numeric_limits<int>::max(),
                        *trials);
    copy->trials = static_cast<int>(*trials);
  }
  if (threads && *threads < 0) throw usage_error("threads must be >= 1 (or 0 for all cores), got {}", *threads);
  copy->output.per_step = per_step_traces;
  copy->output.trials = trial_rows;
  if (!force) check_limits(*copy);

  auto context = std::make_shared<RunContext>();
  context->experiment = copy;
  context->kinds = python_kinds_now();
  const Experiment& e = *copy;
  CollectingSink sink;
  RunOptions opts;
  opts.threads = threads.value_or(0);
  opts.trials = trial_rows;
  opts.traces = per_step_traces;
  opts.stop = &context->stop;

  const bool main_thread =
      py::module_::import("threading").attr("current_thread")().is(py::module_::import("threading").attr("main_thread")());
  Runs& all = runs();
  {
    std::lock_guard lock(all.mutex);
    if (all.exiting) throw run_error("the interpreter is exiting: no run starts");
    all.active.push_back(context);
  }
  // Leaves the registry (GIL held) however run returns.
  struct Unregister {
    RunContext* run;
    ~Unregister() {
      Runs& r = runs();
      std::lock_guard lock(r.mutex);
      std::erase_if(r.active, [&](const auto& a) { return a.get() == run; });
      r.cv.notify_all();
    }
  } unregister{context.get()};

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
        results = run_experiment(e, opts, &sink);
      } catch (...) {
        failure = std::current_exception();
      }
      std::lock_guard lock(mutex);
      done = true;
      cv.notify_all();
    });
    // Nothing below throws before the join; should it, the runner is stopped and joined
    // rather than left joinable (std::terminate).
    struct Join {
      std::thread& t;
      std::atomic<bool>& stop;
      ~Join() {
        if (t.joinable()) {
          stop = true;
          t.join();
        }
      }
    } join{runner, context->stop};
    for (;;) {
      {
        std::unique_lock lock(mutex);
        if (cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) break;
      }
      if (interrupted || !main_thread) continue;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        context->stop = true;
        interrupt_steps(*context);
        PyErr_Fetch(&type, &value, &traceback);
      }
    }
    runner.join();
    std::unique_lock lock(all.mutex);
    context->native_done = true;
    all.cv.notify_all();
    // The interpreter is exiting (stop_runs_at_exit): taking the GIL would end this thread
    // inside C++; it waits until the process is gone.
    if (all.exiting) all.cv.wait(lock, [] { return false; });
  }
  if (interrupted) {
    PyErr_Restore(type, value, traceback);
    throw py::error_already_set();
  }
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const Error& err) {
      if (err.kind() == Error::Kind::run) context->raise(err);
      throw;
    }
  }

  py::dict out;
  const TableCells table = table_cells(results.table);
  out["header"] = table.header;
  out["table"] = columns(table.header, table.rows);
  const std::vector<std::string> trial_header = columns_of(output_names(results.table), NameSpace::trials_csv);
  std::vector<std::vector<TableCell>> trial_rows_cells;
  trial_rows_cells.reserve(sink.rows_.size());
  for (const auto& r : sink.rows_) trial_rows_cells.push_back(trial_cells(results.table, r));
  out["trial_header"] = trial_header;
  if (trial_rows) out["trials"] = columns(trial_header, trial_rows_cells);
  else out["trials"] = py::none();
  out["threads"] = results.threads;
  out["controllers"] = results.table.controllers;
  out["measures"] = results.table.measures;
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
  d["trial_rows"] = e.output.trials;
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

RobotState robot_state(const Robot& robot, py::handle joints, py::handle base) {
  RobotState x;
  const int n = robot.dims().joints;
  x.theta = to_matrix<VecQ>(joints, fmt::format("joints (psi, q1, ..., q{})", n), n + 1, 1);
  x.base = to_fixed<2, 1>(base, "base (x, y)");
  if (!x.theta.allFinite() || !x.base.allFinite()) throw usage_error("joints and base must be finite");
  return x;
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
  m.def("_run", &run, py::arg("experiment"), py::arg("trials"), py::arg("threads"), py::arg("per_step"),
        py::arg("trial_rows"), py::arg("force"));
  m.def("_stop_runs_at_exit", &stop_runs_at_exit);

  py::class_<Robot>(m, "_Robot")
      .def(py::init(&make_robot), py::arg("urdf"), py::arg("base_model"), py::arg("root"), py::arg("tip"),
           py::arg("locked"), py::arg("track_width"))
      .def("pose_and_jacobian",
           [](const Robot& r, py::handle joints, py::handle base) {
             Vec6 s;
             Mat6U jac;
             r.pose_and_jacobian(robot_state(r, joints, base), s, jac);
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
  m.attr("_max_horizon") = kMaxHorizon;
  add_controllers(m);
  add_solver(m);
}
