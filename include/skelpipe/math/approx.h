// Named tolerances and comparison helpers. Conventions: math/conventions.h.
//
// Tolerances for data read from files or typed by users live here, so that every reader and
// validator applies the same ones. Thresholds internal to one algorithm (series branches,
// the gimbal-lock test) live beside that algorithm instead.
#pragma once

#include <cmath>

namespace skelpipe {

// A quaternion read from a file is accepted as a rotation when | |q| - 1 | <= this, and is then
// normalised (with a warning naming where). STYLE.md's value: float32 quaternions that an
// exporter normalised are within ~1e-7, so 1e-3 flags unnormalised or corrupt data. Caveat for
// io/: glTF normalized-integer rotations carry quantisation error (signed byte: up to
// sqrt(4) * 0.5/127 ~ 8e-3 in norm), which is expected, not corrupt; decode and normalise those
// before applying this test.
inline constexpr double kUnitNormTolerance = 1e-3;

// A 3x3 matrix is "orthonormal" when max_ij |(M^T M - I)_ij| <= this (orthonormality_error() in
// so3.h). float32 data that was orthonormal in double precision is within ~1e-7.
inline constexpr double kOrthonormalTolerance = 1e-5;

// decompose_trs(): the largest |cos| between two scaled basis columns still treated as
// perpendicular (no shear), and the largest |deviation| of the last row from (0 0 0 1) (absolute;
// not projective). float32 TRS matrices are well inside it.
inline constexpr double kTrsTolerance = 1e-5;

// |a - b| <= abs_tol.
inline bool near(double a, double b, double abs_tol) { return std::abs(a - b) <= abs_tol; }

}  // namespace skelpipe
