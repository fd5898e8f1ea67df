// Stage `pose_mesh`: the asset's skinned meshes posed at chosen times, written as mesh files.
//
//   - pose_mesh: { times: [0.5], every_n_frames: 10, rest: true, format: obj,
//                  output: "{stem}_{animation}_{time}.{format}", skinning: lbs }
//
// Each file holds every skinned primitive of the asset (every node with a mesh and a skin, in
// node order, primitives in file order: their vertices one after the other) posed in world space
// by glTF's skinning (mesh/skinning.h: the joint matrices of the node's skin; the node's own
// transform does not enter). Poses: each time of `times` (seconds on the clip's timeline), every
// n-th frame of the clip's key times from the first (`every_n_frames`), and with `rest` the rest
// pose (the nodes' own TRS, no animation), per selected animation. The output template is filled
// as the pipeline's `output` is, plus {animation} (the animation's name as a file name part, or
// its index), {time} (seconds, "0.500": milliseconds, or as many more decimals as keep the clip's
// times apart; "rest" for the rest pose, whose {animation} is "rest" too) and {format}; relative paths resolve as `output`'s do. PLY files carry each vertex's
// distance (m) from where the file as read puts it at that time (io/source_scene.h) as the float
// vertex property `error`: 0 everywhere before any stage changed the clip; the rest pose has none. A file never replaces a file the run
// reads or another output (stages/side_files.h). The scene is not changed.
//
// Figures per animation ("animations[i].", and "rest." for the rest pose): meshes_written,
// vertices, triangles; warnings: POSE_MESH_NO_SKINNED_MESH (the file has none: nothing written),
// POSE_MESH_MORPH_TARGETS_IGNORED (a skinned primitive has morph targets: the base mesh is posed),
// POSE_MESH_VERTICES_DUPLICATED (triangles OpenMesh could only add with copies of their vertices:
// mesh/mesh_file.h).
#pragma once

#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/mesh/mesh_file.h"
#include "skelpipe/mesh/posed_mesh.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

struct PoseMeshOptions {
  std::vector<double> times_s;          // clip times (s), >= 0
  int every_n_frames = 0;               // 0: none
  bool rest = false;
  MeshFormat format = MeshFormat::obj;
  std::string output = "{stem}_{animation}_{time}.{format}";
  SkinningMethod skinning = SkinningMethod::lbs;
  std::vector<std::string> animations;  // names or indices; empty: all
};

// The bytes a stage may hold for its mesh files before writing them (a fine every_n_frames over a
// long clip is refused, naming the count, rather than filling memory).
inline constexpr double kMaxPoseMeshBytes = 1 << 30;

Result<PoseMeshOptions> read_pose_mesh_options(OptionReader& in);
std::unique_ptr<Stage> make_pose_mesh_stage(PoseMeshOptions options);
StageInfo pose_mesh_stage_info();

}  // namespace skelpipe
