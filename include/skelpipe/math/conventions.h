// skelpipe conventions. Every other header refers here instead of restating them.
// The full derivations are in KINEMATICS.md; this is the part code must agree on.
//
// - Right-handed, +Y up, +Z forward, as glTF. Lengths in metres, time in seconds,
//   angles in radians. Config keys and CLI flags carry their unit when it is not SI:
//   `max_angle_deg`, `--degrees`.
// - Quaternions are Hamilton (i*j = k), unit length, active rotations. In memory and
//   on disk the order is (x, y, z, w), same as glTF (`Quat`, never a bare glm::dquat).
//   q and -q are the same rotation: compare with same_rotation(), interpolate with slerp().
//   Rotation by angle theta about unit axis n: q = (sin(theta/2) n, cos(theta/2)).
//   The product a * b applies b first, then a; rotate(q, v) = q v q*.
// - Rotations are active: they move the point, the frame stays. R's columns are the
//   rotated frame's axes expressed in the parent frame.
// - Matrices are column-major (glTF and GLM agree: m[column][row]), act on column
//   vectors: p' = M * p. "row-major" appears only at text surfaces and is named so.
// - Frame names: `a_T_b` maps coordinates in frame b to frame a, so
//   model_T_joint = model_T_parent * parent_T_joint. The inverse bind matrix is joint_T_model
//   at bind.
// - Local transform L = T * R * S (glTF). A matrix that is not decomposable into T*R*S is
//   rejected, not approximated (transform.h).
// - hat(w) is the skew matrix with hat(w) * p == cross(w, p); vee is its inverse.
//   A rotation vector (exponential coordinates) is r = theta * n; So3::exp(r) is Rodrigues'
//   formula; So3::log() returns |r| <= pi.
// - A twist is xi = (v, w) in R^6, linear part first; hat(xi) = [[hat(w), v], [0, 0]] and
//   Se3::exp(xi) is the rigid motion exp(hat(xi)). A revolute joint with unit axis w through
//   point q has xi = (-w x q, w). Ad_g = [[R, hat(p) R], [0, R]] acting on (v, w).
//   "Twist" never means the twist half of a swing-twist split; that one is `SwingTwist`.
// - Euler angles: a sequence is always named with its frame. Upper case ("XYZ") is intrinsic
//   (about the moving axes), lower case ("xyz") extrinsic (about the fixed axes), as scipy.
//   Intrinsic XYZ (a, b, c) is R = Rx(a) Ry(b) Rz(c), which equals extrinsic zyx (c, b, a).
//   First and third angles in (-pi, pi]; middle in [-pi/2, pi/2] (Tait-Bryan) or [0, pi]
//   (proper). In gimbal lock the third angle as written is 0 (euler.h).
//   Euler angles live at the config/report edge only, never inside solvers.
// - Math is double. glTF floats become doubles in io/ and go back to floats in io/.
#pragma once
