// human: the process of the offset h and the model BHU holds of it.
#include "config/sections/sections.hpp"

#include <algorithm>
#include <optional>

#include "solvers/ua_dare.hpp"
#include "suggest.hpp"
#include "world/human.hpp"

namespace uampc::config {

namespace {

constexpr std::string_view kSegmentForm =
    "a list of {from_step: an integer in [1, simulation.steps], mu: [3 numbers], stddev: [3 numbers >= 0] | "
    "covariance: a 3x3 list of lists}, from_step strictly increasing; what a segment leaves out carries over "
    "from the stretch before it";

Vec3 vector_node(const Reader& r, const std::string& shown, const YAML::Node& n, bool nonnegative) {
  const std::string accepted = fmt::format("a list of 3 {}numbers", nonnegative ? "non-negative " : "");
  if (!n.IsSequence() || n.size() != 3) r.fail("human.segments", n, "{} must be {}, got {}", shown, accepted, value_text(n));
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const auto at = fmt::format("{}[{}]", shown, i);
    v(i) = r.real("human.segments", n[i], at, nonnegative ? "a number >= 0" : "a number");
    if (nonnegative && v(i) < 0) r.fail("human.segments", n[i], "{} must be a number >= 0, got {}", at, value_text(n[i]));
  }
  return v;
}

Mat3 matrix_node(const Reader& r, const std::string& shown, const YAML::Node& n) {
  if (!n.IsSequence() || n.size() != 3 || !n[0].IsSequence())
    r.fail("human.segments", n, "{} must be a 3x3 list of lists, got {}", shown, value_text(n));
  Mat3 m;
  for (int i = 0; i < 3; ++i) {
    const YAML::Node row = n[i];
    if (!row.IsSequence() || row.size() != 3)
      r.fail("human.segments", row, "{}[{}] must be a row of 3 numbers, got {}", shown, i, value_text(row));
    for (int j = 0; j < 3; ++j) m(i, j) = r.real("human.segments", row[j], fmt::format("{}[{}][{}]", shown, i, j), "a number");
  }
  return m;
}

// human.segments: each stretch's mu and covariance (before scaling) from its from_step on.
std::vector<HumanSegment> read_segments(const Reader& r, const RunSettings& s) {
  std::vector<HumanSegment> out;
  const auto n = r.get("human.segments");
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) r.fail("human.segments", n, "human.segments must be {}, got {}", kSegmentForm, value_text(n));
  if (r.given("human.replay"))
    r.fail("human.segments", n,
           "human.segments cannot be combined with human.replay (at {}): a replayed human has no law to change",
           r.where("human.replay"));
  const int T = s.simulation.steps;
  Vec3 mu = s.human.mu;
  Mat3 covariance = s.human.covariance;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node seg = n[i];
    const std::string at = fmt::format("human.segments[{}]", i);
    if (!seg.IsMap()) r.fail("human.segments", seg, "{} must be a map {{from_step, mu, stddev | covariance}}, got {}", at, value_text(seg));
    const std::vector<std::string> keys = {"from_step", "mu", "stddev", "covariance"};
    for (auto it = seg.begin(); it != seg.end(); ++it) {
      const std::string name = r.text("human.segments", it->first, fmt::format("a key of {}", at));
      if (std::find(keys.begin(), keys.end(), name) == keys.end()) {
        const auto near = nearest(name, keys);
        r.fail("human.segments", it->first, "unknown key '{}.{}'{} (keys of a segment: from_step, mu, stddev, covariance)",
               at, name, near ? fmt::format("; did you mean '{}.{}'?", at, *near) : "");
      }
    }
    const auto from = seg["from_step"];
    if (!from) r.fail("human.segments", seg, "{}.from_step is required: the first step of the segment, an integer in [1, {}]", at, T);
    std::optional<long long> step;
    if (from.IsScalar() && from.Tag() != "!") step = parse_integer<long long>(from.Scalar());
    if (!step || *step < 1 || *step > T)
      r.fail("human.segments", from,
             "{}.from_step must be an integer in [1, {}] (simulation.steps; steps before the first segment use "
             "human.mu and human.stddev/covariance), got {}{}",
             at, T, value_text(from), quoted_note(from, "the number"));
    if (!out.empty() && *step <= out.back().from_step)
      r.fail("human.segments", from, "{}.from_step must be greater than the segment before it ({}), got {}", at,
             out.back().from_step, *step);
    const bool has_mu = seg["mu"].IsDefined(), has_sd = seg["stddev"].IsDefined(), has_cov = seg["covariance"].IsDefined();
    if (has_sd && has_cov) r.fail("human.segments", seg["covariance"], "give either {0}.stddev or {0}.covariance, not both", at);
    if (!has_mu && !has_sd && !has_cov)
      r.fail("human.segments", seg, "{0} must change something: give {0}.mu, {0}.stddev or {0}.covariance", at);
    if (has_mu) mu = vector_node(r, at + ".mu", seg["mu"], false);
    if (has_sd) {
      const Vec3 sd = vector_node(r, at + ".stddev", seg["stddev"], true);
      covariance = sd.array().square().matrix().asDiagonal();
    }
    if (has_cov) covariance = matrix_node(r, at + ".covariance", seg["covariance"]);
    HumanBelief b;
    b.mu = mu;
    b.sigma = s.human.scale * covariance;
    try {
      validate_belief(b);
    } catch (const InputError& ex) {
      const char* key = ex.subject() == "mu" ? "mu" : has_sd ? "stddev" : "covariance";
      r.fail("human.segments", seg[key] ? seg[key] : seg, "{}.{}: {} {}", at, key, ex.subject(), ex.problem());
    }
    out.push_back(HumanSegment{static_cast<int>(*step), mu, covariance});
  }
  return out;
}

std::string segments_text(const std::vector<HumanSegment>& segments) {
  std::string out = "[";
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const auto& g = segments[i];
    out += fmt::format("{}{{from_step: {}, mu: {}, covariance: {}}}", i ? ", " : "", g.from_step, list_text(g.mu),
                       matrix_text(g.sigma, false));
  }
  return out + "]";
}

}  // namespace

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
  h.segments = read_segments(r, s);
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
  } else if (key == "human.segments") {
    // Left out when there are none, so that the dump of a run without segments is unchanged.
    if (!s.human.segments.empty() || r.given("human.segments") || d.swept("human.segments"))
      d.line("human.segments", segments_text(s.human.segments));
  } else if (key == "human.replay") {
    d.line("human.replay", s.human.replay ? yaml_string(s.human.replay->string()) : "null");
  }
}

void identify_human(Identity& id, std::string_view key, const Experiment&, const RunSettings& s) {
  const HumanSettings& h = s.human;
  if (key == "human.mu") {
    id.matrix(h.mu);
  } else if (key == "human.stddev" || key == "human.covariance") {  // two ways to write one setting
    id.matrix(h.covariance);
  } else if (key == "human.segments") {
    id.integer(static_cast<long long>(h.segments.size()));
    for (const auto& g : h.segments) id.integer(g.from_step).matrix(g.mu).matrix(g.sigma);
  } else if (key == "human.replay") {
    if (h.replay) id.file(*h.replay);
    else id.text("null");
  }
}

}  // namespace uampc::config
