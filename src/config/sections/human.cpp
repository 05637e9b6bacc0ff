// human: the process of the offset h and the model BHU holds of it.
#include "config/sections/sections.hpp"

#include "solvers/ua_dare.hpp"
#include "world/human.hpp"

namespace uampc::config {

void read_human(const Reader& r, Caches& c, RunSettings& s) {
  HumanSettings& h = s.human;
  h.mu = r.vector_at<3>("human.mu", h.mu, "metres per step");
  const bool has_sd = r.given("human.stddev"), has_cov = r.given("human.covariance");
  if (has_sd && has_cov)
    r.fail("human.covariance", r.get("human.covariance"),
           "give either human.stddev or human.covariance, not both (human.stddev is at {})",
           r.where("human.stddev"));
  if (has_sd) {
    const Vec3 sd = r.vector_at<3>("human.stddev", Vec3::Zero(), "standard deviations in metres", true);
    h.covariance = sd.array().square().matrix().asDiagonal();
  } else if (has_cov) {
    h.covariance = r.weight_at<kHuman>("human.covariance", false);
  }
  HumanBelief b;
  b.mu = h.mu;
  b.sigma = h.sigma();
  try {
    validate_belief(b);
  } catch (const InputError& ex) {
    const char* at = ex.subject() == "mu" ? "human.mu" : has_sd ? "human.stddev" : has_cov ? "human.covariance" : "human.scale";
    r.fail(at, r.get(at), "{}: human.{} {} (Sigma = human.scale * {})", at, ex.subject(), ex.problem(),
           has_sd ? "diag(human.stddev^2)" : "human.covariance");
  }
  h.replay = r.path_at("human.replay");
  if (h.replay) {
    const auto n = r.get("human.replay");
    r.require_file("human.replay", n, "human.replay", *h.replay);
    std::size_t rows = 0;
    if (auto it = c.replay_rows.find(h.replay->string()); it != c.replay_rows.end()) {
      rows = it->second;
    } else {
      try {
        rows = read_human_path(*h.replay).h.size();
      } catch (const Error& ex) {
        r.fail("human.replay", n, "human.replay: {}", ex.what());
      }
      c.replay_rows[h.replay->string()] = rows;
    }
    const auto want = static_cast<std::size_t>(s.simulation.steps) + 1;
    if (rows != want)
      r.fail("human.replay", n,
             "human.replay {} holds h(0..{}), {} rows, but simulation.steps is {}: it must hold h(0..T), {} rows",
             h.replay->string(), static_cast<long long>(rows) - 1, rows, s.simulation.steps, want);
  }
}

void dump_human(Dump& d, std::string_view key, const Experiment& e) {
  const RunSettings& s = e.grid.front().settings;
  const Reader& r = d.reader;
  // Sigma as it was given: stddev when the file gives it, else the covariance.
  const bool by_stddev = r.given("human.stddev");
  if (key == "human.mu") {
    d.line("human.mu", list_text(s.human.mu));
  } else if (key == "human.stddev" && by_stddev) {
    d.line("human.stddev", list_text(r.vector_at<3>("human.stddev", Vec3::Zero(), "", true)));
  } else if (key == "human.covariance" && !by_stddev) {
    d.line("human.covariance", matrix_text(s.human.covariance, false));
  } else if (key == "human.replay") {
    d.line("human.replay", s.human.replay ? yaml_string(s.human.replay->string()) : "null");
  }
}

}  // namespace uampc::config
