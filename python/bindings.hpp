// What the two files of the extension _uampc share: the exception types, the conversions
// between numpy arrays and the library's fixed-size matrices, and the Python errors that
// controllers raised during a run.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "controllers/registry.hpp"
#include "error.hpp"
#include "experiment/experiment.hpp"
#include "types.hpp"

namespace uampc::python {

namespace py = pybind11;

// uampc.Error and its subclasses, created at import (module.cpp).
struct Exceptions {
  py::handle error;             // uampc.Error (Exception)
  py::handle config_error;      // uampc.ConfigError (Error, ValueError): Error::Kind::usage
  py::handle run_error;         // uampc.RunError (Error, RuntimeError): Error::Kind::run
  py::handle controller_error;  // uampc.ControllerError (RunError): a Python controller failed
};
Exceptions& exceptions();

// A numpy array (or anything numpy converts) of exactly R x C numbers, or R numbers when
// C == 1; otherwise a ConfigError naming `what` and the shape it got.
template <typename Plain>
Plain to_matrix(py::handle object, const std::string& what, int R, int C) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
  if (!a) throw usage_error("{} must be an array of numbers, got {}", what, std::string(py::str(py::type::of(object))));
  const bool vector_ok = C == 1 && a.ndim() == 1 && a.shape(0) == R;
  const bool matrix_ok = a.ndim() == 2 && a.shape(0) == R && a.shape(1) == C;
  if (!vector_ok && !matrix_ok) {
    std::string shape;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    if (a.ndim() == 1) shape += ",";
    throw usage_error("{} must have shape {}, got ({})", what,
                      C == 1 ? "(" + std::to_string(R) + ",)" : "(" + std::to_string(R) + ", " + std::to_string(C) + ")",
                      shape);
  }
  Plain m(R, C);
  const double* d = a.data();
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) m(r, c) = d[r * C + c];
  return m;
}
template <int R, int C>
Eigen::Matrix<double, R, C> to_fixed(py::handle object, const std::string& what) {
  return to_matrix<Eigen::Matrix<double, R, C>>(object, what, R, C);
}
// The leading dimension of an array (0 when it is none), for sizes the caller takes from it.
inline int leading_size(py::handle object) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
  return a && a.ndim() >= 1 ? static_cast<int>(a.shape(0)) : 0;
}

// A fixed-size matrix as a new numpy array: shape (R,) for a vector, (R, C) otherwise.
template <typename Derived>
py::array_t<double> to_numpy(const Eigen::MatrixBase<Derived>& m) {
  const auto rows = static_cast<py::ssize_t>(m.rows()), cols = static_cast<py::ssize_t>(m.cols());
  py::array_t<double> a = cols == 1 ? py::array_t<double>(rows) : py::array_t<double>({rows, cols});
  double* d = a.mutable_data();
  for (py::ssize_t r = 0; r < rows; ++r)
    for (py::ssize_t c = 0; c < cols; ++c) d[r * cols + c] = m(r, c);
  return a;
}

struct PythonKind;  // controllers.cpp

// What one call of run owns (module.cpp makes it, registers it for the run's length and
// destroys it with the GIL held): the run's own copy of the experiment, whose controller
// specs the Python controllers are built from (so that a controller finds its run, see
// run_of), the stop flag, the Python failures of its controllers, and the Python threads
// that are inside a Python step (those a Ctrl-C interrupts). Nothing here is shared with
// another run, so concurrent runs keep their own failures.
struct RunContext {
  struct Failure {
    std::string message;  // the run Error the controller threw
    py::object cause;     // the Python exception behind it, or null
  };
  std::shared_ptr<const Experiment> experiment;
  // The Python kinds as registered when the run started (python_kinds_now): its
  // controllers are built from these, whatever is registered during the run.
  std::map<std::string, std::shared_ptr<PythonKind>> kinds;
  std::atomic<bool> stop{false};
  std::mutex mutex;                        // guards failures
  std::vector<Failure> failures;           // Python objects: added and dropped with the GIL held
  std::vector<unsigned long> in_step;      // Python thread idents; read and written with the GIL held
  bool native_done = false;                // the run's C++ threads have ended (under the runs' mutex)

  void remember(const std::string& message, py::handle cause);
  // Raises (as a Python exception, GIL held) the run Error `err`: a ControllerError from
  // the remembered Python exception when one of this run's controllers caused it, else a
  // RunError.
  [[noreturn]] void raise(const Error& err);
};

// The run in progress whose experiment holds `spec` (a controller is built from its run's
// own copy of the experiment), or null (a controller made outside a run). GIL held.
std::shared_ptr<RunContext> run_of(const ControllerSpec& spec);

// The Python kinds registered now, by kind (GIL held).
std::map<std::string, std::shared_ptr<PythonKind>> python_kinds_now();

void add_controllers(py::module_& m);  // controllers.cpp
void add_solver(py::module_& m);       // solver.cpp

}  // namespace uampc::python
