// Exponential coordinates over time. So3::log() returns the rotation vector with angle in
// [0, pi]; a joint turning steadily through pi then jumps from pi n to -pi n, and a q / -q flip in
// the source changes nothing (log sees the rotation, not the quaternion). Exported poses (SMPL,
// AMASS, optimisers) want the track continuous: each frame takes the representative of its rotation
// nearest the previous frame's vector, so the angle may pass pi when the motion does.
#pragma once

#include "skelpipe/math/so3.h"
#include "skelpipe/math/types.h"

namespace skelpipe {

// The rotation vector of `r` nearest to `previous` (Euclidean) among all of r's representatives
// (theta + 2 pi k) n, k any integer, with theta n = r.log() (the set also holds every vector along
// -n, as (theta - 2 pi) n). For the identity the representatives are 2 pi k m for every unit m;
// the nearest lies along `previous`. exp(result) is r to rounding.
//
// What a continuous track gains: for a joint turning about a fixed axis, consecutive vectors
// differ by exactly the rotation's step, through pi and beyond, whatever the quaternions' signs.
// When the axis moves too, a step of angle d changes the vector by about |J_l(r)^-1 d| (so3.h),
// which exceeds d by up to (theta / 2) / sin(theta / 2) for the part perpendicular to the axis,
// that is up to pi / 2 times at theta = pi: the coordinates are continuous, not isometric.
Vec3 nearest_rotation_vector(const So3& r, const Vec3& previous);

}  // namespace skelpipe
