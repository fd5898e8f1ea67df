// The vertex error of a stage's edit (stages/vertex_error_report.h).
#include "skelpipe/stages/vertex_error_report.h"

#include "skelpipe/io/mesh_reader.h"
#include "skelpipe/mesh/vertex_error.h"
#include "skelpipe/sample/error_metric.h"

namespace skelpipe {

VertexErrorProbe VertexErrorProbe::before(const io::Asset& asset, std::span<const std::size_t> selected,
                                          StageReport& report) {
  VertexErrorProbe probe;
  auto meshes = io::read_skinned_meshes(asset);
  if (!meshes) {
    // The stage's own work needs no mesh: a mesh that cannot be read costs the figure only.
    report.warn("VERTEX_ERROR_NOT_MEASURED", "", "the skinned meshes cannot be read: " + meshes.error().message());
    return probe;
  }
  if (meshes->empty()) return probe;
  probe.meshes_ = std::move(*meshes);
  for (std::size_t a : selected) probe.before_.emplace_back(a, asset.scene.animations[a]);
  return probe;
}

Status VertexErrorProbe::report(const io::Asset& asset, StageReport& out) const {
  if (before_.empty()) return Status::ok();
  const Scene& scene = asset.scene;
  MeshPoser poser(scene, meshes_, SkinningMethod::lbs);
  for (const auto& [a, clip] : before_) {
    const Animation& now = scene.animations[a];
    const std::string at = "animations[" + std::to_string(a) + "].";
    VertexError e;
    if (!(now == clip)) {
      const std::vector<double> keys = now.key_times();
      const std::vector<double> times = error_times(clip, keys);
      auto measured = measure_vertex_error(poser, &clip, &now, times);
      if (!measured) return measured.error().at(at + "vertex error");
      e = std::move(*measured);
    }
    out.figures.push_back({at + "vertex_error_max_m", e.max_m, "m"});
    out.figures.push_back({at + "vertex_error_mean_m", e.mean_m, "m"});
    out.figures.push_back({at + "vertex_error_worst_time_s", e.worst_time_s, "s"});
    out.figures.push_back({at + "vertex_error_worst_vertex", static_cast<double>(e.worst_vertex), "",
                           poser.vertex_path(e.worst_vertex) +
                               (e.worst_joint.valid() ? ", joint " + report_node_name(scene, e.worst_joint) : "")});
  }
  return Status::ok();
}

}  // namespace skelpipe
