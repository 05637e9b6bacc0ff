// Speed of one ua-DARE solve: the 6x6 fast form at H = 1, 5, 10, 20 (the cost should
// grow linearly in H), and beside it at H = 5 the textbook 9x9 recursion, the dense
// stacked least-squares solve of the same horizon, the risk-sensitive (LEQG) solve at half
// its breakdown value and the breakdown search itself. Then the constrained solver (box_qp) at
// H = 5 with every limit present: none, 1, 2 or 3 of them active at the optimum. A table
// of ratios closes the run.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "world/random.hpp"
#include "solvers/box_qp.hpp"
#include "solvers/leqg.hpp"
#include "solvers/ua_dare.hpp"

namespace {

using namespace uampc;

// Paper-like weights (Q = 1e4 I, R = I) and sizes: B = tau J with tau = 0.1, a reference
// moving a few millimetres per step, the paper's mu and Sigma (standard deviations).
constexpr int kInstances = 8;

Weights paper_weights() {
  Weights w;
  w.Q = 1e4 * Mat6::Identity();
  w.R = Mat9::Identity();
  return w;
}

std::vector<Horizon> make_instances(int H) {
  NormalSampler n(derive_seed(20240611, static_cast<std::uint64_t>(H)));
  std::vector<Horizon> out(kInstances);
  for (auto& h : out) {
    h.H = H;
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 6; ++i) h.B(i, j) = 0.1 * n();
    h.ref[0] = Vec6::Zero();
    for (int k = 1; k <= H; ++k) {
      for (int i = 0; i < 6; ++i) h.ref[k](i) = h.ref[k - 1](i) + 0.005 * n();
    }
    h.human.mu = Vec3(0.0052, 0.0047, 0.0021);
    h.human.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.010 * 0.010).asDiagonal();
    for (int i = 0; i < 6; ++i) h.e0(i) = 0.01 * n();
  }
  return out;
}

// The dense truth: the quadratic in the stacked U = [u(0); ..; u(H-1)] along the mean
// trajectory e(k) = a(k) + sum_{j<k} B u(j), a(k) = e0 + sum_{j<k} d_j, factored by LLT.
struct DenseStacked {
  Eigen::MatrixXd hess;
  Eigen::VectorXd grad, U;
  Eigen::LLT<Eigen::MatrixXd> llt;

  void solve(const Weights& w, const Horizon& h) {
    const int H = h.H;
    const int n = 9 * H;
    hess.resize(n, n);
    grad.resize(n);
    const Mat9 BQB = h.B.transpose() * w.Q * h.B;
    for (int i = 0; i < H; ++i) {
      for (int j = 0; j < H; ++j) {
        // sum over k = max(i, j) + 1 .. H of B'QB
        hess.block<9, 9>(9 * i, 9 * j) = static_cast<double>(H - std::max(i, j)) * BQB;
      }
      hess.block<9, 9>(9 * i, 9 * i) += w.R;
    }
    // a(k), then grad_j = B' Q sum_{k>j} a(k)
    Vec6 a = h.e0;
    Vec6 tail = Vec6::Zero();
    std::array<Vec6, kMaxHorizon + 1> as;
    as[0] = a;
    for (int k = 0; k < H; ++k) {
      Vec6 d = reference_step(h, k);
      d.head<3>() -= h.human.mu;
      a += d;
      as[static_cast<std::size_t>(k + 1)] = a;
    }
    for (int j = H - 1; j >= 0; --j) {
      tail += as[static_cast<std::size_t>(j + 1)];
      grad.segment<9>(9 * j) = h.B.transpose() * (w.Q * tail);
    }
    llt.compute(hess);
    U = -llt.solve(grad);
  }
};

void BM_UaDare(benchmark::State& state) {
  const int H = static_cast<int>(state.range(0));
  const UaDareSolver solver(paper_weights());
  const auto inst = make_instances(H);
  Plan plan;
  std::size_t i = 0;
  for (auto _ : state) {
    solver.solve(inst[i], plan);
    benchmark::DoNotOptimize(plan.u[0].data());
    benchmark::ClobberMemory();
    i = (i + 1) % inst.size();
  }
  state.counters["per_stage"] = benchmark::Counter(
      H, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_UaDare)->Arg(1)->Arg(5)->Arg(10)->Arg(20);

void BM_Textbook(benchmark::State& state) {
  const int H = static_cast<int>(state.range(0));
  const Weights w = paper_weights();
  const auto inst = make_instances(H);
  Plan plan;
  std::size_t i = 0;
  for (auto _ : state) {
    solve_textbook(w, inst[i], plan);
    benchmark::DoNotOptimize(plan.u[0].data());
    benchmark::ClobberMemory();
    i = (i + 1) % inst.size();
  }
}
BENCHMARK(BM_Textbook)->Arg(5);

// The LEQG solve at theta = theta* / 2 of each instance (the paper's Sigma and Q: the risk
// step is active at every stage).
void BM_Leqg(benchmark::State& state) {
  const int H = static_cast<int>(state.range(0));
  const LeqgSolver solver(paper_weights());
  const auto inst = make_instances(H);
  std::vector<double> theta;
  for (const auto& h : inst) theta.push_back(0.5 * solver.breakdown(h));
  Plan plan;
  std::size_t i = 0;
  for (auto _ : state) {
    const bool ok = solver.solve(inst[i], theta[i], plan);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(plan.u[0].data());
    benchmark::ClobberMemory();
    i = (i + 1) % inst.size();
  }
}
BENCHMARK(BM_Leqg)->Arg(5);

// What auto_fraction adds to every plan: the breakdown value of the horizon.
void BM_LeqgBreakdown(benchmark::State& state) {
  const int H = static_cast<int>(state.range(0));
  const LeqgSolver solver(paper_weights());
  const auto inst = make_instances(H);
  std::size_t i = 0;
  for (auto _ : state) {
    double b = solver.breakdown(inst[i]);
    benchmark::DoNotOptimize(b);
    i = (i + 1) % inst.size();
  }
}
BENCHMARK(BM_LeqgBreakdown)->Arg(5);

void BM_DenseStacked(benchmark::State& state) {
  const int H = static_cast<int>(state.range(0));
  const Weights w = paper_weights();
  const auto inst = make_instances(H);
  DenseStacked dense;
  std::size_t i = 0;
  for (auto _ : state) {
    dense.solve(w, inst[i]);
    benchmark::DoNotOptimize(dense.U.data());
    benchmark::ClobberMemory();
    i = (i + 1) % inst.size();
  }
}
BENCHMARK(BM_DenseStacked)->Arg(5);

// Limits on every input of a horizon, loose around its unconstrained plan: velocity bounds
// and position limits at twice the plan's extremes.
struct Limits {
  Horizon h;
  InputLimits in;
  PositionLimits pos;
};
Limits loose_limits(const Horizon& h, const Plan& plan) {
  Limits l{h, {}, {}};
  for (int i = 0; i < 9; ++i) {
    double umax = 0.0, s = 0.0, smax = 0.0;
    for (int k = 0; k < h.H; ++k) {
      umax = std::max(umax, std::abs(plan.u[k](i)));
      s += l.pos.tau * plan.u[k](i);
      smax = std::max(smax, std::abs(s));
    }
    l.in.lower(i) = -2.0 * umax - 1e-3;
    l.in.upper(i) = 2.0 * umax + 1e-3;
    l.pos.limited[static_cast<std::size_t>(i)] = true;
    l.pos.upper(i) = 2.0 * smax + 1e-3;
    l.pos.lower(i) = -2.0 * smax - 1e-3;
  }
  return l;
}

// Instances whose optimum has exactly `active` active constraints: from loose limits, the
// velocity bound of `active` inputs moved between the largest and the second largest
// |u_i(k)| of the plan (so each cuts one entry); combinations of inputs are tried in order
// until the solver confirms the count. Mixed kinds: the third constraint, when there is
// one, is a position limit placed inside the plan's largest excursion of its input.
std::vector<Limits> constrained_instances(int active) {
  const Weights w = paper_weights();
  const UaDareSolver dare(w);
  BoxQpSolver qp(w);
  std::vector<Limits> out;
  for (const Horizon& h : make_instances(5)) {
    Plan plan;
    dare.solve(h, plan);
    bool found = false;
    for (int first = 0; first < 9 && !found; ++first) {
      for (int step = 1; step < 9 && !found; ++step) {
        Limits l = loose_limits(h, plan);
        for (int j = 0; j < active; ++j) {
          const int i = (first + j * step) % 9;
          if (j == 2) {
            double s = 0.0, smax = 0.0;
            for (int k = 0; k < h.H; ++k) {
              s += l.pos.tau * plan.u[k](i);
              if (std::abs(s) > std::abs(smax)) smax = s;
            }
            if (smax > 0) l.pos.upper(i) = 0.9 * smax;
            else l.pos.lower(i) = 0.9 * smax;
            continue;
          }
          double top = 0.0, second = 0.0;
          int sign = 1;
          for (int k = 0; k < h.H; ++k) {
            const double a = std::abs(plan.u[k](i));
            if (a > top) {
              second = top;
              top = a;
              sign = plan.u[k](i) > 0 ? 1 : -1;
            } else if (a > second) {
              second = a;
            }
          }
          const double bound = 0.5 * (top + second);
          if (sign > 0) l.in.upper(i) = bound;
          else l.in.lower(i) = -bound;
        }
        Plan p;
        if (qp.solve(l.h, l.in, l.pos, p).active == active) {
          out.push_back(l);
          found = true;
        }
      }
    }
  }
  if (out.empty()) std::fprintf(stderr, "bench: no instance with %d active constraints\n", active);
  return out;
}

// The constrained solver with every limit present; `active` of them bind at the optimum
// (0: the ua-DARE's plan is feasible, the cost of checking it and of the open-loop cost).
void BM_BoxQp(benchmark::State& state) {
  const int active = static_cast<int>(state.range(0));
  std::vector<Limits> inst;
  if (active == 0) {
    const UaDareSolver dare(paper_weights());
    for (const Horizon& h : make_instances(5)) {
      Plan plan;
      dare.solve(h, plan);
      inst.push_back(loose_limits(h, plan));
    }
  } else {
    inst = constrained_instances(active);
  }
  if (inst.empty()) {
    state.SkipWithError("no instance with that many active constraints");
    return;
  }
  BoxQpSolver qp(paper_weights());
  Plan plan;
  std::size_t i = 0;
  int iterations = 0;
  for (auto _ : state) {
    const QpStats s = qp.solve(inst[i].h, inst[i].in, inst[i].pos, plan);
    iterations += s.iterations;
    benchmark::DoNotOptimize(plan.u[0].data());
    benchmark::ClobberMemory();
    i = (i + 1) % inst.size();
  }
  state.counters["instances"] = static_cast<double>(inst.size());
  state.counters["steps"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_BoxQp)->Arg(0)->Arg(1)->Arg(2)->Arg(3);

// Keeps the median (or the single run) of each benchmark for the closing table.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration && r.repetitions <= 1;
      if (median || single) ns_[r.run_name.function_name + "/" + r.run_name.args] = r.GetAdjustedCPUTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    auto get = [&](const std::string& k) { return ns_.count(k) ? ns_[k] : std::nan(""); };
    const double fast5 = get("BM_UaDare/5");
    std::printf("\nMedian CPU time (ns) of the ua-DARE fast form, per solve and per stage:\n");
    for (int H : {1, 5, 10, 20}) {
      const double t = get("BM_UaDare/" + std::to_string(H));
      std::printf("  H = %2d: %8.1f ns   %6.1f ns/stage\n", H, t, t / H);
    }
    std::printf("At H = 5: textbook 9x9 %.1f ns (%.2fx the fast form), dense stacked %.1f ns (%.2fx)\n",
                get("BM_Textbook/5"), get("BM_Textbook/5") / fast5, get("BM_DenseStacked/5"),
                get("BM_DenseStacked/5") / fast5);
    std::printf("At H = 5: LEQG solve %.1f ns (%.2fx the ua-DARE), its breakdown search %.1f ns (%.2fx)\n",
                get("BM_Leqg/5"), get("BM_Leqg/5") / fast5, get("BM_LeqgBreakdown/5"),
                get("BM_LeqgBreakdown/5") / fast5);
    std::printf("Constrained (box_qp, H = 5, every limit present), by active constraints at the optimum:\n");
    for (int a : {0, 1, 2, 3}) {
      const double t = get("BM_BoxQp/" + std::to_string(a));
      std::printf("  %d active: %8.1f ns   %5.2fx the unconstrained ua-DARE\n", a, t, t / fast5);
    }
  }

 private:
  std::map<std::string, double> ns_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
