#include "experiment/fingerprint.hpp"

#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "uampc/version.hpp"

namespace uampc {

namespace {

class Canon {
 public:
  std::string out;

  void put(std::string_view key, std::string_view value) { fmt::format_to(std::back_inserter(out), "{}={}\n", key, value); }
  void real(std::string_view key, double v) { put(key, fmt::format("{:a}", v)); }
  template <typename M>
  void matrix(std::string_view key, const M& m) {
    std::string s;
    for (Eigen::Index i = 0; i < m.size(); ++i) s += fmt::format("{}{:a}", i ? " " : "", m.data()[i]);
    put(key, s);
  }
  // A file by the hash of its bytes (where it lies does not decide the numbers), each
  // file read once.
  void file(std::string_view key, const std::filesystem::path& p) {
    auto it = files_.find(p.string());
    if (it == files_.end()) {
      std::ifstream in(p, std::ios::binary);
      std::ostringstream s;
      s << in.rdbuf();
      it = files_.emplace(p.string(), fingerprint(s.str())).first;
    }
    put(key, fmt::format("{:016x}", it->second));
  }

 private:
  std::map<std::string, std::uint64_t> files_;
};

void put_param(Canon& c, const std::string& key, const ParamValue& v) {
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>) c.real(key, x);
        else if constexpr (std::is_same_v<T, long long>) c.put(key, fmt::format("{}", x));
        else if constexpr (std::is_same_v<T, bool>) c.put(key, x ? "true" : "false");
        else if constexpr (std::is_same_v<T, std::string>) c.put(key, x);
        else {
          c.put(key, fmt::format("belief {}", static_cast<int>(x.source)));
          c.matrix(key + ".mu", x.given.mu);
          c.matrix(key + ".sigma", x.given.sigma);
          if (x.source == BeliefSpec::Source::online) {
            const OnlineBeliefSpec& o = x.online;
            c.put(key + ".online.prior", fmt::format("{}", static_cast<int>(o.prior)));
            c.matrix(key + ".online.mu", o.given.mu);
            c.matrix(key + ".online.sigma", o.given.sigma);
            c.real(key + ".online.strength", o.strength);
            c.real(key + ".online.forgetting", o.forgetting);
          }
        }
      },
      v);
}

}  // namespace

std::uint64_t fingerprint(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : text) h = (h ^ ch) * 0x100000001b3ULL;
  return h;
}

std::string canonical_experiment(const Experiment& e) {
  Canon c;
  c.put("uampc", kVersion);  // another version may compute other numbers
  c.put("seed", fmt::format("{}", e.seed));
  c.put("trials", fmt::format("{}", e.trials));
  for (const auto& a : e.axes) c.put("axis " + a.key, fmt::format("{}", fmt::join(a.values, "\x1f")));
  for (const auto& n : e.controller_names) c.put("controller", n);
  c.put("baseline", fmt::format("{}", e.baseline));
  for (const auto& gp : e.grid) {
    const RunSettings& s = gp.settings;
    c.put("point", fmt::format("{}", gp.index));
    c.file("robot.urdf", s.robot.urdf);
    c.put("robot.root", s.robot.root);
    c.put("robot.tip", s.robot.tip);
    for (const auto& l : s.robot.locked) c.real("robot.locked." + l.name, l.value);
    c.put("robot.base_model", to_string(s.robot.base_model));
    c.real("robot.track_width", s.robot.track_width);
    c.put("robot.limits", s.robot.enforce_limits ? "enforce" : "ignore");
    c.real("robot.max_wheel_speed", s.robot.max_wheel_speed);
    c.matrix("initial.theta", s.initial.theta);
    c.matrix("initial.base", s.initial.base);
    c.put("simulation.steps", fmt::format("{}", s.simulation.steps));
    c.real("simulation.tau", s.simulation.tau);
    c.real("simulation.unreachable_error", s.simulation.unreachable_error);
    c.put("simulation.unreachable_steps", fmt::format("{}", s.simulation.unreachable_steps));
    c.put("controller.horizon", fmt::format("{}", s.controller.horizon));
    c.matrix("controller.Q", s.controller.weights.Q);
    c.matrix("controller.R", s.controller.weights.R);
    for (const auto& spec : s.controllers) {
      c.put("controllers." + spec.name + ".kind", spec.kind);
      // The pose parameters decide nothing while no pose is chosen: leaving them out keeps
      // the fingerprints of experiments written before they existed.
      const ParamValue* score = spec.find("pose.score");
      const bool pose = score && std::get<std::string>(*score) != "none";
      for (const auto& [k, v] : spec.params) {
        if (!pose && k.rfind("pose.", 0) == 0) continue;
        put_param(c, "controllers." + spec.name + "." + k, v);
      }
    }
    c.put("human.process", to_string(s.human.process));
    c.matrix("human.mu", s.human.mu);
    c.matrix("human.covariance", s.human.covariance);
    c.real("human.scale", s.human.scale);
    for (const auto& seg : s.human.segments) {  // none: the text of a run without segments
      const std::string key = fmt::format("human.segments.{}", seg.from_step);
      c.matrix(key + ".mu", seg.mu);
      c.matrix(key + ".covariance", seg.sigma);
    }
    if (s.human.replay) c.file("human.replay", *s.human.replay);
    c.put("trajectory", s.trajectory);
    c.file("trajectory.file", s.trajectory_file);
  }
  return c.out;
}

std::uint64_t experiment_fingerprint(const Experiment& e) { return fingerprint(canonical_experiment(e)); }

}  // namespace uampc
