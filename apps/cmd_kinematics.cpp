// uampc kinematics: the tip pose and the Jacobian ds/du of one configuration, as JSON.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "error.hpp"
#include "numbers.hpp"
#include "robot/robot.hpp"
#include "world/data_dir.hpp"

namespace uampc::app {

namespace {

struct KinematicsOptions {
  std::string robot;  // empty: fetch.urdf of the data directory
  std::string joints;
  std::string base = "0,0";
  std::string base_model = "differential_drive";
  std::string root = RobotSpec{}.root;
  std::string tip = RobotSpec{}.tip;
  std::vector<std::string> locks;
  double track_width = RobotSpec{}.track_width;
};

double parse_number(const std::string& text, const std::string& what) {
  std::string_view s = text;
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);  // "--joints '0, 0.1, ...'"
  const auto value = parse_real(s);
  if (!value) throw usage_error("{} '{}' is not a number", what, text);
  if (!std::isfinite(*value)) throw usage_error("{} is {}; values must be finite", what, text);
  if (underflows(s, *value))
    throw usage_error("{} is {}: {} (it would be read as {})", what, text, kRealMagnitudes, *value);
  return *value;
}

std::vector<double> parse_list(const std::string& text, const std::string& option,
                               std::size_t expected, const char* layout) {
  std::vector<std::string> items;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    items.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (items.size() != expected) {
    throw usage_error("{} needs {} comma-separated values ({}), got {}", option, expected, layout,
                      items.size());
  }
  std::vector<double> values;
  for (std::size_t i = 0; i < items.size(); ++i) {
    values.push_back(parse_number(items[i], fmt::format("{} value {}", option, i + 1)));
  }
  return values;
}

LockedJoint parse_lock(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw usage_error("--lock '{}' must be NAME=VALUE (or 'none')", text);
  }
  return {text.substr(0, eq), parse_number(text.substr(eq + 1), "--lock " + text.substr(0, eq))};
}

std::string json_number(double v) { return fmt::format("{:.17g}", v); }

int run_kinematics(const KinematicsOptions& o) {
  RobotSpec spec;
  spec.urdf = o.robot.empty() ? data_file("fetch.urdf") : std::filesystem::path(o.robot);
  spec.root = o.root;
  spec.tip = o.tip;
  spec.base_model = parse_base_model(o.base_model);
  spec.track_width = o.track_width;
  if (!o.locks.empty()) {
    spec.locked.clear();
    for (const auto& l : o.locks) {
      if (l != "none") spec.locked.push_back(parse_lock(l));
    }
  }
  if (!std::isfinite(o.track_width)) {
    throw usage_error("--track-width is {}; values must be finite", o.track_width);
  }
  const bool fixed = spec.base_model == BaseModel::fixed;
  if (o.joints.empty()) throw usage_error("--joints is required: {}", fixed ? "q1,...,qn" : "psi,q1,...,qn");
  const std::vector<double> base = parse_list(o.base, "--base", 2, "x,y");

  const Robot robot = Robot::load(spec);
  // A fixed base has no heading: --joints gives the joints alone.
  const int n = robot.dims().joints;
  const std::string layout = fixed ? fmt::format("q1,...,q{}", n) : fmt::format("psi,q1,...,q{}", n);
  const std::vector<double> theta =
      parse_list(o.joints, "--joints", static_cast<std::size_t>(fixed ? n : n + 1), layout.c_str());
  RobotState x = robot.rest_state();
  for (std::size_t i = 0; i < theta.size(); ++i) x.theta[static_cast<Eigen::Index>(i + (fixed ? 1 : 0))] = theta[i];
  x.base << base[0], base[1];

  Vec6 s;
  Mat6U jac;
  robot.pose_and_jacobian(x, s, jac);

  std::string out = "{\"pose\": [";
  for (int i = 0; i < kPose; ++i) out += (i ? ", " : "") + json_number(s[i]);
  out += "], \"jacobian\": [";
  for (int r = 0; r < kPose; ++r) {
    out += r ? ", [" : "[";
    for (int c = 0; c < jac.cols(); ++c) out += (c ? ", " : "") + json_number(jac(r, c));
    out += "]";
  }
  out += "]}\n";
  std::fputs(out.c_str(), stdout);
  return 0;
}

}  // namespace

Command add_kinematics(CLI::App& root) {
  auto options = std::make_shared<KinematicsOptions>();
  auto* sub = root.add_subcommand(
      "kinematics", "Print the tip pose and the Jacobian ds/du of one configuration as JSON");
  sub->add_option("--robot", options->robot, "Robot URDF file (default: fetch.urdf of the data directory)");
  sub->add_option("--joints", options->joints,
                  "theta = psi,q1,...,qn (rad; prismatic joints in m); q1,...,qn for --base-model fixed")
      ->required();
  sub->add_option("--base", options->base, "Base position x,y in the world (m)")
      ->capture_default_str();
  sub->add_option("--base-model", options->base_model,
                  "differential_drive | unicycle | heading_only | fixed | holonomic")
      ->capture_default_str();
  sub->add_option("--root", options->root, "Root link of the arm chain")->capture_default_str();
  sub->add_option("--tip", options->tip, "Tip link of the arm chain")->capture_default_str();
  sub->add_option("--lock", options->locks,
                  "Locked joint NAME=VALUE, repeatable; replaces the default "
                  "torso_lift_joint=0 ('none' locks nothing)");
  sub->add_option("--track-width", options->track_width, "Wheel track W (m)")->capture_default_str();
  return {sub, [options] { return run_kinematics(*options); }};
}

}  // namespace uampc::app
