// The controller kinds an experiment file may name: kind -> parameter table and factory.
// Adding a kind is one file in controllers/ that declares its settings (a struct and its
// ParamTable, controllers/params.hpp) and defines `ControllerKind <kind>_kind()` with
// define_kind, and one line in registry.cpp; the config layer reads, checks and dumps the
// kind's keys from its parameter table, so no other file changes.
#pragma once

#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "controllers/controller.hpp"
#include "controllers/spec.hpp"
#include "robot/robot.hpp"
#include "solvers/horizon.hpp"
#include "world/human.hpp"

namespace uampc {

enum class ParamType {
  real,     // a finite number in [min, max]
  integer,  // an integer in [min, max]
  boolean,  // true | false
  choice,   // one of `choices`
  belief,   // model | none | online | {mu: [3 numbers], stddev: [3 numbers] | covariance: 3x3} | {online: {...}}
};

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::real;
  ParamValue fallback;               // the default, of the type's alternative
  std::vector<std::string> choices;  // ParamType::choice only
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string doc;                   // one line, for messages and `uampc validate`
};

// What a factory may use besides the controller's own parameters: the settings of the
// grid point it runs on.
struct ControllerContext {
  Weights weights;     // controller.Q, controller.R
  int horizon = 5;     // controller.horizon, H
  double tau = 0.1;    // simulation.tau
  HumanBelief model;   // the human section's mu and q Sigma (at step 0, before any segment)
  HumanProcess process = HumanProcess::random_walk;  // what an online belief takes its samples from
  PlantLimits limits;  // the robot's input and joint-position limits (whether or not enforced)
};

using ControllerFactory = std::function<std::unique_ptr<Controller>(const ControllerSpec&, const ControllerContext&)>;
using ParamList = std::vector<std::pair<std::string, ParamValue>>;

// Made by define_kind (controllers/params.hpp) from the kind's declaration.
struct ControllerKind {
  std::string kind;     // the value of `kind:`
  std::string summary;  // one line
  std::vector<ParamSpec> params;
  ControllerFactory make;
  // The spec's parameters read into the kind's typed settings and written back: the
  // identity when every row of the declaration reads and writes its own member.
  std::function<ParamList(const ControllerSpec&)> reread;
};

// Every kind, in registration order: the built-in ones, then those added by
// register_controller_kind.
const std::deque<ControllerKind>& controller_kinds();
const ControllerKind* find_controller_kind(std::string_view kind);

// Adds a kind defined outside the library (the Python module's kinds, whose decision is a
// Python callable), to be named in `controllers:` like any other. Additions must not run
// concurrently with reading an experiment (controller_kinds() is iterated unlocked); they
// may run while a run is under way. A kind of that name already registered is a usage Error.
const ControllerKind& register_controller_kind(ControllerKind kind);
// Replaces the summary and parameter table of a kind added by register_controller_kind (a
// Python kind registered again with other parameters); its factory stays. Experiments read
// afterwards read the new table. Not concurrently with reading an experiment.
void redeclare_controller_kind(const std::string& kind, std::string summary, std::vector<ParamSpec> params);

// The belief a controller holds at a grid point whose human model is `model`. An online
// belief changes every step: kinds hold it in a BeliefTracker (controllers/online_belief.hpp),
// and resolve_belief refuses it.
HumanBelief resolve_belief(const BeliefSpec& spec, const HumanBelief& model);

// The default pair when an experiment names no controllers: the paper's BHU and N-BHU,
// baseline nbhu. Parameters filled from the ua_dare kind's table.
std::vector<ControllerSpec> default_controllers();
inline constexpr std::string_view kDefaultBaseline = "nbhu";

// A spec with every parameter of `kind` at its default (the config layer overwrites what
// the file gives).
ControllerSpec spec_with_defaults(const ControllerKind& kind, std::string name);

std::unique_ptr<Controller> make_controller(const ControllerSpec& spec, const ControllerContext& context);

}  // namespace uampc
