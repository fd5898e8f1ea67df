#include "skelpipe/stages/stage.h"

#include <cstdio>

#include "skelpipe/stages/ik.h"
#include "skelpipe/stages/pose_mesh.h"
#include "skelpipe/stages/report.h"

namespace skelpipe {

std::string StageWarning::text() const {
  std::string out = code;
  if (time_s) {
    char at[48];
    std::snprintf(at, sizeof at, " at t=%.6g s", *time_s);
    out += at;
  }
  if (!path.empty()) out += ", " + path;
  return out + ": " + message;
}

void StageReport::warn(std::string code, std::string path, std::string message, std::optional<double> time_s) {
  warnings.push_back({std::move(code), Severity::warning, std::move(path), time_s, std::move(message)});
}

std::string report_node_name(const Scene& scene, NodeId node) {
  if (!node.valid() || static_cast<std::size_t>(node.value) >= scene.nodes.size()) return {};
  const std::string& name = scene.nodes[static_cast<std::size_t>(node.value)].name;
  return name.empty() ? "node " + std::to_string(node.value) : name;
}

void StageRegistry::add(StageInfo info) { stages_.push_back(std::move(info)); }

const StageInfo* StageRegistry::find(std::string_view name) const {
  for (const StageInfo& s : stages_)
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> StageRegistry::names() const {
  std::vector<std::string> out;
  for (const StageInfo& s : stages_) out.emplace_back(s.name);
  return out;
}

void register_builtin_stages(StageRegistry& registry) {
  for (StageInfo info : {load_stage_info(), validate_stage_info(), resample_stage_info(),
                         reduce_stage_info(), twists_stage_info(), ik_stage_info(),
                         pose_mesh_stage_info(), report_stage_info(), passthrough_stage_info(), write_stage_info()})
    registry.add(std::move(info));
}

}  // namespace skelpipe
