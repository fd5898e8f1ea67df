// Skinning as span functions (ozz-animation's SkinningJob is the model): joint matrices, bind-space
// positions, normals and influences in; posed positions and normals out. No OpenMesh, no Scene:
// any caller can use them. Conventions: math/conventions.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/math/quat.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// glTF's joint matrix (glTF 2.0 section 3.7.3.3): model_T_joint(pose) x inverse bind matrix, per
// joint of the skin. Both spans have the skin's joint count; `out` too. The node that draws the
// mesh does not enter: glTF ignores its transform.
void joint_matrices(std::span<const Mat4> model_T_joint, std::span<const Mat4> inverse_bind_matrices,
                    std::span<Mat4> out);

// One skinning call. Vertex v has `sets` groups of four influences, at [v * 4 * sets, ...) of
// `joints` (indices into `matrices`) and `weights` (model/mesh.h Influences). Preconditions
// (checked where the data is read, io/mesh_reader.h): every joint index < matrices.size(),
// spans sized by the vertex count; out_normals is empty or as large as normals.
struct SkinningJob {
  std::span<const Mat4> matrices;           // joint_matrices()
  std::span<const Vec3> positions;          // bind space
  std::span<const Vec3> normals;            // bind space; may be empty
  int sets = 1;
  std::span<const std::uint16_t> joints;
  std::span<const double> weights;
  std::span<Vec3> out_positions;            // model space
  std::span<Vec3> out_normals;              // unit length (zero where the blend is singular)
};

// Linear blend skinning exactly as glTF defines it: M = sum_i w_i * joint_matrix(j_i), position
// M p, weights as given (not renormalised; a vertex whose weights are all 0 goes to the origin).
// Normals by the inverse transpose of M's 3x3 part, through its cofactor matrix (the inverse
// transpose times det M, sign kept: no division, defined where M is singular), then normalised.
// A zero weight costs nothing.
void skin_lbs(const SkinningJob& job);

// A joint matrix split for dual-quaternion skinning: M = [R S | t] with R a rotation (the polar
// factor of M's 3x3 part: nearest_rotation()) and S symmetric (scale and shear).
struct DqsJoint {
  Quat real;    // R
  Quat dual;    // (t, 0) * R / 2
  Mat3 stretch; // S = R^T * M3
};

// The DqsJoint of each joint matrix into `out`. Returns the first joint whose matrix's 3x3 part
// mirrors or is singular (det <= 0: no rotation represents it, so dual quaternions cannot pose
// it; LBS can), nullopt when every joint is fine.
std::optional<std::size_t> prepare_dqs(std::span<const Mat4> matrices, std::vector<DqsJoint>& out);

// Dual-quaternion skinning (Kavan, Collins, Zara and O'Sullivan, "Geometric skinning with
// approximate dual quaternion blending", ACM TOG 27(4), 2008), with scale and shear handled apart
// from the rigid part as their section 4.3 does: the vertex is first stretched by the linear
// blend of the S_i (divided by the weights' sum, as normalising divides the rigid part: weights
// that do not sum to 1 still move a rigid rig's vertex rigidly), then moved by the normalised
// blend of the rigid dual quaternions, each
// taken in the hemisphere of the vertex's first influence (q and -q are one rotation, and their
// blend must not cancel). Rigid single-influence vertices get exactly what LBS gives. `dqs`:
// prepare_dqs() of job.matrices. A vertex whose blended rotation part is zero (all weights 0)
// goes to the origin, as LBS's does.
void skin_dqs(const SkinningJob& job, std::span<const DqsJoint> dqs);

}  // namespace skelpipe
