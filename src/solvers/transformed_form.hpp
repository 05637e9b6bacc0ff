// The two ends of a transformed-form solve (UaDareSolver's and LeqgSolver's, FastForm with
// transformed = true), shared so that both solvers turn S(0), pt(0) and the stages' Z_k,
// pt(k) into a plan by the same arithmetic.
#pragma once

#include <array>
#include <type_traits>

#include "solvers/horizon.hpp"
#include "solvers/kernels6.hpp"
#include "solvers/ua_dare.hpp"
#include "types.hpp"

namespace uampc::transformed_form {

// P0 = F^-T S(0) F^-1 and p0 = F^-T pt(0) (or the trace's copies of them when the trace
// was filled, P0_trace and p0_trace, so that plan and trace hold the same numbers), c0 and
// J* = e0'P0 e0 + 2 e0'p0 + c0.
template <class Form>
inline void finish(const Form& f, const Mat6& S0, const Vec6& pt0, double c0, const Vec6& e0,
                   const Mat6* P0_trace, const Vec6* p0_trace, Plan& out) {
  if (P0_trace) {
    out.P0 = *P0_trace;
    out.p0 = *p0_trace;
  } else {
    kernels6::congruence_lower(f.Finv, S0, out.P0);
    out.p0.noalias() = f.Finv.transpose() * pt0;
  }
  out.c0 = c0;
  out.cost = e0.dot(out.P0 * e0) + 2.0 * e0.dot(out.p0) + c0;
}

// The forward pass along the mean trajectory in coordinates et = F^-1 e: with
// s = Z_k et + pt(k) (Z_k = S(k) - Qt, pt(k) = F'p(k)), u*(k) = -N s and
// et(k+1) = et + dt_k - s. No solve with W. `e` (when given) receives e(0..H).
template <class Form>
inline void forward(const Form& f, int H, const Vec6& e0, const std::array<Mat6, kMaxHorizon>& Z,
                    const std::array<Vec6, kMaxHorizon>& pt, const std::array<Vec6, kMaxHorizon>& dt, Plan& out,
                    std::array<Vec6, kMaxHorizon + 1>* e) {
  Vec6 et;
  et.noalias() = f.Finv.lazyProduct(e0);
  if (e) (*e)[0] = e0;
  for (int k = 0; k < H; ++k) {
    const auto i = static_cast<std::size_t>(k);
    Vec6 v = pt[i];
    v.noalias() += Z[i].lazyProduct(et);
    store_input(k, f.N, v, out.u[i]);
    et += dt[i] - v;
    if (e) (*e)[i + 1].noalias() = f.F.lazyProduct(et);
  }
}

}  // namespace uampc::transformed_form
