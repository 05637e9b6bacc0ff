// uampc.Observation: one step's observation as a Python controller receives it. The values
// are copied out of the closed loop's Observation when the step starts (they stay valid
// after it), and each becomes a numpy array the first time it is read, so a controller pays
// only for what it reads; the ua-DARE solver reads them without any (solver.cpp).
#pragma once

#include <vector>

#include "bindings.hpp"

namespace uampc::python {

struct PyObservation {
  int t = 0;
  double tau = 0;
  VecQ theta;  // [psi, q1..qn]
  Eigen::Matrix<double, 2, 1> base;
  Vec6 pose, error;
  Mat6U jacobian;  // 6 x m
  Vec3 h;
  std::vector<Vec3> history;     // h(0..t)
  py::array_t<double> nominal;   // r(0..T), read-only, shared by the steps of a run
  // The arrays handed out, made when first read (then the same object at every read).
  py::object theta_array, base_array, pose_array, jacobian_array, h_array, history_array, error_array;

  // r(t..t+H) (H + 1, 6), the last row held past the end.
  py::array_t<double> window(int H) const {
    if (H < 0) throw usage_error("window(H) needs H >= 0, got {}", H);
    const py::ssize_t T = nominal.shape(0) - 1;
    py::array_t<double> w({static_cast<py::ssize_t>(H) + 1, static_cast<py::ssize_t>(kPose)});
    const double* r = nominal.data();
    double* d = w.mutable_data();
    for (py::ssize_t k = 0; k <= H; ++k) {
      const py::ssize_t row = std::min<py::ssize_t>(t + k, T);
      for (int j = 0; j < kPose; ++j) d[k * kPose + j] = r[row * kPose + j];
    }
    return w;
  }
};

}  // namespace uampc::python
