// The skinned-vertex error of a stage's edit (mesh/vertex_error.h), for the stages that change
// animations (resample, reduce, ik): taken before the stage runs, reported after it.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/mesh/posed_mesh.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

class VertexErrorProbe {
 public:
  // Before the stage: the asset's skinned meshes and a copy of the animations `selected` (indices
  // into the scene's). An asset without a skinned mesh makes an empty probe, which copies nothing
  // and reports nothing; so does one whose meshes cannot be read (a primitive without JOINTS_0,
  // say), with the warning VERTEX_ERROR_NOT_MEASURED in `report`: the stage itself needs no mesh.
  static VertexErrorProbe before(const io::Asset& asset, std::span<const std::size_t> selected, StageReport& report);

  // After the stage: per copied animation i whose keys changed, the figures
  // "animations[i].vertex_error_max_m", "vertex_error_mean_m", "vertex_error_worst_time_s", and
  // "vertex_error_worst_vertex" (label: "meshes[0].primitives[0] vertex 17, joint LeftHand"),
  // measured at error_times() of the copy against the scene's animation now (sample/
  // error_metric.h: every key of both, midpoints, CUBICSPLINE interiors). An unchanged animation
  // reports 0 without measuring.
  Status report(const io::Asset& asset, StageReport& out) const;

  bool active() const { return !before_.empty(); }
  // The asset's skinned meshes (empty when it has none).
  const std::vector<SkinnedMesh>& meshes() const { return meshes_; }

 private:
  std::vector<SkinnedMesh> meshes_;
  std::vector<std::pair<std::size_t, Animation>> before_;
};

}  // namespace skelpipe
