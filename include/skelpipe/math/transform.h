// glTF local transforms: L = T * R * S (glTF 2.0 spec, 3.5.3 "Transformations"), composed and
// decomposed. Conventions: math/conventions.h.
#pragma once

#include <optional>

#include "skelpipe/math/approx.h"
#include "skelpipe/math/quat.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// A node's translation, rotation (unit quaternion, glTF order) and scale. Default: identity.
struct Trs {
  Vec3 translation{0.0};
  Quat rotation;
  Vec3 scale{1.0};
};

// T * R * S as one 4x4 matrix, built directly (column i = s_i * R e_i, column 3 = (t, 1)), no 4x4
// products. r is used as to_matrix(r) does: a non-unit r acts as r / |r|.
Mat4 compose_trs(const Vec3& t, const Quat& r, const Vec3& s);
Mat4 compose_trs(const Trs& trs);

// Splits m into T * R * S, or nullopt when m is not of that form:
// - the last row differs from (0, 0, 0, 1) by more than `tolerance` (projective);
// - a basis column has length < kMinDecomposableScale (zero scale: the rotation is undefined);
// - two scaled basis columns have |cos(angle)| > `tolerance` (shear or non-axis-aligned scale).
// A negative determinant (a mirror) is represented by a negative scale.x, the other scales
// positive: m == compose_trs(*decompose_trs(m)) within tolerance. The rotation is
// re-orthonormalised and returned with the canonical sign (w >= 0).
std::optional<Trs> decompose_trs(const Mat4& m, double tolerance = kTrsTolerance);

// Columns shorter than this (absolute, in the matrix's units) count as zero scale.
inline constexpr double kMinDecomposableScale = 1e-12;

}  // namespace skelpipe
