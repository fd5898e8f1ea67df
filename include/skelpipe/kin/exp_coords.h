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
// (theta + 2 pi k) n, k any integer, with theta n = r.log() (k < 0 gives the vectors along -n,
// of length 2 pi |k| - theta). For the identity the representatives are 2 pi k m for every unit m;
// the nearest lies along `previous`. exp(result) is r to rounding.
//
// What a continuous track gains: for a joint turning about a fixed axis, consecutive vectors
// differ by exactly the rotation's step, through pi and any number of turns, whatever the
// quaternions' signs. When the axis moves too, a step of angle d changes the vector by about
// |J_l(r)^-1 d| (so3.h): the part perpendicular to r grows by (t / 2) / |sin(t / 2)|, t = |r|,
// which is pi / 2 at t = pi and without bound near t = 2 pi k, where the coordinates themselves
// are singular (a spinning joint whose axis drifts jumps there by up to 2 pi): continuous in
// angle about a fixed axis, never isometric.
Vec3 nearest_rotation_vector(const So3& r, const Vec3& previous);
// The same from r's principal rotation vector (r.log(), |principal| <= pi), for a caller that
// needs that vector anyway (pose_coordinates: the spatial twist is its SE(3) logarithm).
Vec3 nearest_representative(const Vec3& principal, const Vec3& previous);

}  // namespace skelpipe
