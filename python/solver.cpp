// uampc.UaDareSolver: the library's ua-DARE solver prepared once for a pair of weights and a
// horizon, so that a controller written in Python pays per step only for its inputs and
// the solve: the weights are checked and factored once, the belief is checked once per
// value, and nothing is built twice. uampc.ua_dare (one solve) is made on it.
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "bindings.hpp"
#include "observation.hpp"
#include "solvers/ua_dare.hpp"

namespace uampc::python {

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Q or R as a number (times I), a diagonal or a matrix.
template <int N>
Eigen::Matrix<double, N, N> weight(py::handle w, const char* what) {
  Array a = Array::ensure(w);
  if (a && a.ndim() == 0) return Eigen::Matrix<double, N, N>::Identity() * *a.data();
  if (a && a.ndim() == 1 && a.shape(0) == N) {
    Eigen::Matrix<double, N, N> m = Eigen::Matrix<double, N, N>::Zero();
    for (int i = 0; i < N; ++i) m(i, i) = a.data()[i];
    return m;
  }
  return to_fixed<N, N>(w, what);
}

// R for m inputs: a number (times I), m numbers (a diagonal) or m x m.
MatU input_weight(py::handle w, int m, const char* what) {
  Array a = Array::ensure(w);
  if (a && a.ndim() == 0) return MatU::Identity(m, m) * *a.data();
  if (a && a.ndim() == 1 && a.shape(0) == m) return to_matrix<VecU>(w, what, m, 1).asDiagonal();
  return to_matrix<MatU>(w, what, m, m);
}
// The input count a solver takes: R's size when R is an array, else `m` (None: the Fetch's 9).
int input_count(py::handle R, const py::object& m) {
  Array a = Array::ensure(R);
  const int n = a && a.ndim() >= 1 ? static_cast<int>(a.shape(0)) : m.is_none() ? 9 : py::cast<int>(m);
  if (n < 1 || n > kMaxInput)
    throw usage_error("UaDareSolver: the input count m (R's size, or m=) must be in 1..{}, got {}", kMaxInput, n);
  if (!m.is_none() && py::cast<int>(m) != n)
    throw usage_error("UaDareSolver: m = {} but R is {} x {}", py::cast<int>(m), n, n);
  return n;
}

// The doubles of an argument: read in place when it is an aligned, C-ordered float64 numpy
// array (what a controller passes: numpy's own arrays), else from its conversion, kept in
// `keep`. Null data when numpy cannot convert it.
struct Doubles {
  const double* data = nullptr;
  int ndim = 0;
  const py::ssize_t* shape = nullptr;
};
Doubles doubles(py::handle object, py::object& keep) {
  using api = py::detail::npy_api;
  if (api::get().PyArray_Check_(object.ptr())) {
    const auto* a = py::detail::array_proxy(object.ptr());
    const auto* d = py::detail::array_descriptor_proxy(a->descr);
    constexpr int ready = api::NPY_ARRAY_C_CONTIGUOUS_ | api::NPY_ARRAY_ALIGNED_;
    if (d->type_num == api::NPY_DOUBLE_ && d->byteorder != '>' && (a->flags & ready) == ready)
      return {reinterpret_cast<const double*>(a->data), a->nd, a->dimensions};
  }
  Array a = Array::ensure(object);
  if (!a) {
    PyErr_Clear();
    return {};
  }
  keep = a;
  return {a.data(), static_cast<int>(a.ndim()), a.shape()};
}

// Exactly rows x cols doubles (cols 0: a vector of rows) from `object`, else a ConfigError
// naming `what` and the shape accepted (`shape` null: the window of a solver's H).
const double* exactly(py::handle object, py::object& keep, py::ssize_t rows, py::ssize_t cols, const char* what,
                      const char* shape) {
  const Doubles a = doubles(object, keep);
  const bool ok = a.data && (cols == 0 ? a.ndim == 1 && a.shape[0] == rows
                                       : a.ndim == 2 && a.shape[0] == rows && a.shape[1] == cols);
  if (!ok) {
    if (!a.data)
      throw usage_error("{} must be an array of numbers, got {}", what, std::string(py::str(py::type::of(object))));
    std::string got;
    for (int i = 0; i < a.ndim; ++i) got += (i ? ", " : "") + std::to_string(a.shape[i]);
    if (a.ndim == 1) got += ",";
    throw usage_error("{} must have shape {}, got ({})", what,
                      shape ? std::string(shape) : fmt::format("({}, 6) for H = {}", rows, rows - 1), got);
  }
  return a.data;
}

// One solve's result: the plan's first H inputs and the recursion's P0, p0, c0. The
// arrays are made when read.
struct Solution {
  int H = 0;
  std::vector<VecU> u;  // m each
  double cost = 0, c0 = 0;
  Mat6 P0;
  Vec6 p0;
};

class PreparedSolver {
 public:
  PreparedSolver(const py::object& Q, const py::object& R, int H, const py::object& m)
      : m_(input_count(R, m)), solver_(checked(Q, R, m_)), H_(H) {
    if (H < 1 || H > kMaxHorizon) throw usage_error("UaDareSolver: H must be an integer in 1..{}, got {}", kMaxHorizon, H);
    h_.H = H;
    h_.B = Mat6U::Zero(kPose, m_);
  }
  int m() const { return m_; }
  int H() const { return H_; }
  const Weights& weights() const { return solver_.weights(); }

  // The solve of model.md's horizon problem with B (6, m), the window ref = r(0..H)
  // (H + 1, 6), e0 (6,) and the belief mu (3,), sigma (3, 3) (None: zero, N-BHU).
  Solution solve(const py::object& B, const py::object& ref, const py::object& e0, const py::object& mu,
                 const py::object& sigma) {
    py::object b, r, e;  // conversions, when an argument needs one (a default array_t would be a new array)
    const std::string shape = fmt::format("(6, {})", m_);
    const double* bd = exactly(B, b, kPose, m_, "B", shape.c_str());
    const double* rd = exactly(ref, r, H_ + 1, kPose, "ref (the window r(0..H))", nullptr);
    const double* ed = exactly(e0, e, kPose, 0, "e0", "(6,)");
    for (int i = 0; i < kPose; ++i)
      for (int j = 0; j < m_; ++j) h_.B(i, j) = bd[i * m_ + j];
    for (int k = 0; k <= H_; ++k) std::memcpy(h_.ref[static_cast<std::size_t>(k)].data(), rd + k * kPose, sizeof(double) * kPose);
    std::memcpy(h_.e0.data(), ed, sizeof(double) * kPose);
    return run(mu, sigma);
  }

  // The step of the ua_dare kind: B = obs.tau * obs.jacobian, ref = obs.window(H) (the
  // nominal's last row held past its end), e0 = obs.error.
  Solution plan(const py::object& obs, const py::object& mu, const py::object& sigma) {
    if (py::isinstance<PyObservation>(obs)) {
      // The values themselves, without the arrays.
      const auto& o = obs.cast<const PyObservation&>();
      if (o.jacobian.cols() != m_)
        throw usage_error("obs.jacobian must have shape (6, {}), got (6, {})", m_, o.jacobian.cols());
      h_.B = o.tau * o.jacobian;
      const double* r = o.nominal.data();
      const long long last = o.nominal.shape(0) - 1;
      for (int k = 0; k <= H_; ++k)
        std::memcpy(h_.ref[static_cast<std::size_t>(k)].data(), r + std::min<long long>(o.t + k, last) * kPose,
                    sizeof(double) * kPose);
      h_.e0 = o.error;
      return run(mu, sigma);
    }
    const double tau = py::cast<double>(obs.attr("tau"));
    const long long t = py::cast<long long>(obs.attr("t"));
    py::object jac = obs.attr("jacobian"), nominal = obs.attr("nominal"), error = obs.attr("error");
    py::object j, n, e;
    const std::string shape = fmt::format("(6, {})", m_);
    const double* jd = exactly(jac, j, kPose, m_, "obs.jacobian", shape.c_str());
    const Doubles nd = doubles(nominal, n);
    if (!nd.data || nd.ndim != 2 || nd.shape[1] != kPose || nd.shape[0] <= t || t < 0)
      throw usage_error("obs.nominal must be r(0..T) of shape (T + 1, 6) with T >= obs.t = {}", t);
    const double* ed = exactly(error, e, kPose, 0, "obs.error", "(6,)");
    for (int i = 0; i < kPose; ++i)
      for (int c = 0; c < m_; ++c) h_.B(i, c) = tau * jd[i * m_ + c];
    const long long last = nd.shape[0] - 1;
    for (int k = 0; k <= H_; ++k)
      std::memcpy(h_.ref[static_cast<std::size_t>(k)].data(), nd.data + std::min<long long>(t + k, last) * kPose,
                  sizeof(double) * kPose);
    std::memcpy(h_.e0.data(), ed, sizeof(double) * kPose);
    return run(mu, sigma);
  }

 private:
  static Weights checked(py::handle Q, py::handle R, int m) {
    Weights w{weight<kPose>(Q, "Q"), input_weight(R, m, "R")};
    validate_weights(w);
    return w;
  }

  Solution run(py::handle mu, py::handle sigma) {
    set_belief(mu, sigma);
    // What validate_horizon checks, without making its messages unless one is needed.
    bool finite = h_.B.allFinite() && h_.e0.allFinite();
    for (int k = 0; k <= H_; ++k) finite = finite && h_.ref[static_cast<std::size_t>(k)].allFinite();
    if (!finite) validate_horizon(h_, "UaDareSolver.solve");
    solver_.solve(h_, plan_);
    // Finite inputs can still overflow the solve (B = 1e200): a solution with a non-finite
    // entry is an error, not a NaN input for the caller to act on.
    const Plan& p = plan_;
    finite = std::isfinite(p.cost) && std::isfinite(p.c0) && p.P0.allFinite() && p.p0.allFinite();
    for (int k = 0; k < H_; ++k) finite = finite && p.u[static_cast<std::size_t>(k)].allFinite();
    if (!finite)
      throw run_error("ua_dare: the solve overflowed (u = {}, cost = {}): B, ref, e0, Q, R or the belief are too "
                      "large for double precision",
                      p.u[0](0), p.cost);
    Solution s;
    s.H = H_;
    s.u.assign(p.u.begin(), p.u.begin() + H_);
    s.cost = p.cost;
    s.c0 = p.c0;
    s.P0 = p.P0;
    s.p0 = p.p0;
    return s;
  }

  // The belief, checked when it differs from the last one checked (a controller passes the
  // same mu and Sigma every step).
  void set_belief(py::handle mu, py::handle sigma) {
    HumanBelief b;
    if (!mu.is_none()) {
      py::object a;
      const double* d = exactly(mu, a, kHuman, 0, "mu", "(3,)");
      std::memcpy(b.mu.data(), d, sizeof(double) * kHuman);
    }
    if (!sigma.is_none()) {
      py::object a;
      const double* d = exactly(sigma, a, kHuman, kHuman, "sigma", "(3, 3)");
      for (int i = 0; i < kHuman; ++i)
        for (int j = 0; j < kHuman; ++j) b.sigma(i, j) = d[i * kHuman + j];
    }
    const bool same = checked_belief_ && std::memcmp(b.mu.data(), h_.human.mu.data(), sizeof(double) * kHuman) == 0 &&
                      std::memcmp(b.sigma.data(), h_.human.sigma.data(), sizeof(double) * kHuman * kHuman) == 0;
    if (same) return;
    checked_belief_ = false;
    validate_belief(b);
    h_.human = b;
    checked_belief_ = true;
  }

  int m_;
  UaDareSolver solver_;
  int H_;
  Horizon h_;  // the scratch horizon and plan (GIL held throughout a call: one call at a time)
  Plan plan_;
  bool checked_belief_ = false;
};

}  // namespace

void add_solver(py::module_& m) {
  py::class_<Solution>(m, "Solution",
                       "One ua-DARE solve (UaDareSolver.solve, uampc.ua_dare): u0, plan, cost, P0, p0, c0. The "
                       "arrays are made when read.")
      .def_property_readonly(
          "u0", [](const Solution& s) { return to_numpy(s.u[0]); },
          "u*(0) (m,): the input to apply now (base inputs in m/s or rad/s per the base model, then the arm joint "
          "rates in rad/s)")
      .def_property_readonly(
          "plan",
          [](const Solution& s) {
            const auto m = static_cast<py::ssize_t>(s.u[0].size());
            py::array_t<double> u({static_cast<py::ssize_t>(s.H), m});
            for (int k = 0; k < s.H; ++k)
              std::memcpy(u.mutable_data() + k * m, s.u[static_cast<std::size_t>(k)].data(),
                          sizeof(double) * static_cast<std::size_t>(m));
            return u;
          },
          "u*(0..H-1) (H, m) along the mean error trajectory")
      .def_property_readonly(
          "cost", [](const Solution& s) { return s.cost; },
          "J*(e0) = e0' P0 e0 + 2 e0' p0 + c0, the predicted cost of the horizon (units of the weights)")
      .def_property_readonly(
          "P0", [](const Solution& s) { return to_numpy(s.P0); }, "P(0) (6, 6) of the Riccati recursion")
      .def_property_readonly(
          "p0", [](const Solution& s) { return to_numpy(s.p0); }, "p(0) (6,) of the Riccati recursion")
      .def_property_readonly(
          "c0", [](const Solution& s) { return s.c0; }, "c(0) of the Riccati recursion")
      .def_property_readonly("H", [](const Solution& s) { return s.H; }, "the horizon H")
      .def("__repr__", [](const Solution& s) { return fmt::format("<uampc.Solution H = {}, cost = {}>", s.H, s.cost); });

  py::class_<PreparedSolver>(m, "UaDareSolver",
                             "The ua-DARE solver of the ua_dare kind, prepared for the weights Q (6, 6) and R (m, m) "
                             "and the horizon H: construct it once (in a controller's factory), solve every step.")
      .def(py::init<const py::object&, const py::object&, int, const py::object&>(), py::arg("Q"), py::arg("R"),
           py::arg("H"), py::arg("m") = py::none(),
           "Q, R: a number (times I), a diagonal or a matrix (Q symmetric positive semidefinite, R symmetric "
           "positive definite); H: the horizon, 1..64 steps; m: the robot's input count, R's size when R is an "
           "array, else m (None: the Fetch's 9). A bad weight raises ConfigError.")
      .def("solve", &PreparedSolver::solve, py::arg("B"), py::arg("ref"), py::arg("e0"), py::arg("mu") = py::none(),
           py::arg("sigma") = py::none(),
           "solve(B, ref, e0, mu=None, sigma=None) -> Solution\n\n"
           "One solve: B = tau J(theta) (6, m); ref = the window r(0..H) (H + 1, 6: m and rad); e0 = e(0) (6,); mu "
           "(3,, m per step) and sigma (3, 3, m^2) the belief about the human's step (None: zero, N-BHU). The same "
           "bits as the ua_dare kind. A bad shape or a non-finite value raises ConfigError, a solve that overflows "
           "RunError.")
      .def("plan", &PreparedSolver::plan, py::arg("obs"), py::arg("mu") = py::none(), py::arg("sigma") = py::none(),
           "plan(obs, mu=None, sigma=None) -> Solution\n\n"
           "The ua_dare kind's step from an Observation: solve(obs.tau * obs.jacobian, obs.window(H), obs.error, "
           "mu, sigma), without making those arrays.")
      .def_property_readonly("H", &PreparedSolver::H, "the horizon H")
      .def_property_readonly("m", &PreparedSolver::m, "the input count m (the robot's: base inputs + joints)")
      .def_property_readonly(
          "Q", [](const PreparedSolver& s) { return to_numpy(s.weights().Q); }, "Q (6, 6)")
      .def_property_readonly(
          "R", [](const PreparedSolver& s) { return to_numpy(s.weights().R); }, "R (m, m)")
      .def("__repr__", [](const PreparedSolver& s) { return fmt::format("<uampc.UaDareSolver H = {}>", s.H()); });
}

}  // namespace uampc::python
