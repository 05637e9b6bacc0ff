#include <algorithm>

#include <fmt/format.h>

#include "error.hpp"
#include "plants/plant.hpp"

namespace uampc {

namespace {
std::vector<std::string> names_of(const DiagnosticList& list) {
  std::vector<std::string> out;
  for (const auto& d : list) out.push_back(d.name);
  return out;
}
}  // namespace

// One line per kind: its file defines the function.
PlantKind kinematic_plant_kind();  // plants/kinematic.cpp
PlantKind mujoco_plant_kind();     // plants/mujoco.cpp

const std::vector<PlantKind>& plant_kinds() {
  static const std::vector<PlantKind> kinds = {
      kinematic_plant_kind(),
      mujoco_plant_kind(),
  };
  return kinds;
}

const PlantKind* find_plant_kind(std::string_view kind) {
  for (const auto& k : plant_kinds())
    if (k.kind == kind) return &k;
  return nullptr;
}

std::vector<std::string> plant_kind_names() {
  std::vector<std::string> names;
  for (const auto& k : plant_kinds()) names.push_back(k.kind);
  return names;
}

std::unique_ptr<Plant> make_plant(const Robot& kinematics, const RobotSpec& settings) {
  const PlantKind* kind = find_plant_kind(settings.plant);
  if (!kind) {
    throw usage_error("robot.plant: unknown plant kind '{}': expected {}", settings.plant,
                      fmt::join(plant_kind_names(), ", "));
  }
  auto plant = kind->make(kinematics, settings);
  if (plant->diagnostics().size() > kMaxDiagnostics || plant->diagnostics().size() != plant_step_columns(settings)) {
    throw run_error("plant kind '{}' declares {} diagnostics, not the {} its kind says (at most {})", kind->kind,
                    plant->diagnostics().size(), plant_step_columns(settings), kMaxDiagnostics);
  }
  // The outputs are laid out from the kind's list before any plant exists: the plant must
  // fill exactly those.
  const DiagnosticList declared = plant_measures(settings);
  const DiagnosticList& filled = plant->measures();
  const bool same = declared.size() == filled.size() &&
                    std::equal(declared.begin(), declared.end(), filled.begin(),
                               [](const DiagnosticSpec& a, const DiagnosticSpec& b) { return a.name == b.name; });
  if (!same || filled.size() > kMaxMeasures) {
    throw run_error("plant kind '{}' fills the per-trial measures [{}], not the [{}] it declares (at most {})",
                    kind->kind, fmt::join(names_of(filled), ", "), fmt::join(names_of(declared), ", "), kMaxMeasures);
  }
  return plant;
}

DiagnosticList plant_measures(const RobotSpec& settings) {
  const PlantKind* kind = find_plant_kind(settings.plant);
  return kind && kind->measures ? kind->measures(settings) : DiagnosticList{};
}

std::size_t plant_step_columns(const RobotSpec& settings) {
  const PlantKind* kind = find_plant_kind(settings.plant);
  return kind && kind->step_columns ? kind->step_columns(settings) : 0;
}

double plant_physics_steps(const RobotSpec& settings, double tau) {
  const PlantKind* kind = find_plant_kind(settings.plant);
  return kind && kind->physics_steps ? kind->physics_steps(settings, tau) : 0.0;
}

}  // namespace uampc
