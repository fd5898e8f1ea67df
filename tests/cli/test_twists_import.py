#!/usr/bin/python3
"""Acceptance for `skelpipe twists import` (issue 12, acceptance 3): AMASS files onto a SMPL rig.

Small files in the exact AMASS layouts are written here with numpy from a known motion (seeded
random rotation vectors of moderate size, a smooth root trajectory):
  SMPL    poses [N, 72] (SMPL's own 24 joints, hands included), trans, mocap_framerate;
  SMPL-H  *_poses.npz: poses [N, 156], trans, mocap_framerate, betas [16], gender (bytes),
          dmpls [N, 8]; float64;
  SMPL-X  *_stageii.npz: poses [N, 165], trans, mocap_frame_rate, betas, gender (unicode),
          surface_model_type; float32;
  SMPL-X  the split arrays root_orient, pose_body, pose_jaw, pose_eye, pose_hand (no `poses`).
Each is imported onto fixtures/smpl_skeleton.gltf (SMPL's 24 joints, world-aligned rest frames),
and the imported clip's joint world positions, sampled by the independent reference
(tests/acceptance/gltf_reference.py), and their world rotations, are compared with SMPL's joint
forward kinematics computed here: G_j = G_p exp(r_j), position_j = G_p (J_j - J_p) + position_p, the root at J0 + trans, then
AMASS's Z-up world turned into glTF's Y-up by -90 deg about X. Tolerance 1e-6 m and 1e-6 rad.
Also: the joints each side lacks are listed; a pose width of 150 is refused naming the width and
the layouts; a joint map drives a rig whose joints have other names; a file without a frame rate
is refused unless --fps is given; a pickled extra array (AMASS SMPL-X markers_latent_vids) is
listed as ignored while pickled `poses` are refused naming them; --up y leaves the world
unturned; an --out that would replace an input is refused; the output passes the Khronos
validator.

Run by ctest as `/usr/bin/python3 test_twists_import.py`; environment: SKELPIPE_BIN,
SKELPIPE_SOURCE_DIR, SKELPIPE_TOOLS_DIR. Ends with "N passed, M failed".
"""

import json
import os
import subprocess
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "acceptance"))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
TOOLS = os.path.abspath(os.environ.get("SKELPIPE_TOOLS_DIR") or os.path.join(SOURCE_DIR, "tests", "tools"))
FIXTURE = os.path.join(SOURCE_DIR, "fixtures", "smpl_skeleton.gltf")
TMP = None  # set by harness.run_module_in_tmp
TOL_M = 1e-6
TOL_RAD = 1e-6
FRAMES = 12

# SMPL's joint names and parents (../shared/DEPENDENCIES.md), as the fixture's script has them.
sys.path.insert(0, os.path.join(SOURCE_DIR, "fixtures"))
from make_smpl_skeleton import SMPL_JOINTS as SMPL_NAMES, SMPL_PARENTS  # noqa: E402


def rodrigues(r):
    """Rotation matrix of rotation vector r (Rodrigues' formula)."""
    theta = np.linalg.norm(r)
    if theta < 1e-12:
        return np.eye(3)
    k = r / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K


# AMASS's Z-up world -> glTF's Y-up: -90 deg about X, (x, y, z) -> (x, z, -y).
FROM_Z_UP = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])


def rest_joints(doc):
    """SMPL's J (24 x 3): the fixture's joint rest world positions (identity rest rotations)."""
    nodes = doc["nodes"]
    joints = doc["skins"][0]["joints"]
    J = np.zeros((24, 3))
    for j, n in enumerate(joints):
        assert nodes[n].get("rotation", [0, 0, 0, 1]) == [0, 0, 0, 1]
        p = SMPL_PARENTS[j]
        J[j] = np.array(nodes[n]["translation"]) + (J[p] if p >= 0 else 0.0)
    return J


def smpl_fk(J, rotvecs, trans, turn=True):
    """SMPL's joint forward kinematics: (world positions [F, 24, 3], world rotations [F, 24, 3, 3]).
    rotvecs [F, 24, 3] (zero for a joint the file lacks), trans [F, 3]; the root at J0 + trans;
    then Z-up -> Y-up when `turn`. The fixture's rest rotations are the identity, so G_j is also
    the glTF joint's world rotation (world_aligned poses)."""
    F = rotvecs.shape[0]
    out = np.zeros((F, 24, 3))
    rot = np.zeros((F, 24, 3, 3))
    for f in range(F):
        G = [None] * 24
        for j in range(24):
            p = SMPL_PARENTS[j]
            R_j = rodrigues(rotvecs[f, j])
            if p < 0:
                G[j] = R_j
                out[f, j] = J[0] + trans[f]
            else:
                G[j] = G[p] @ R_j
                out[f, j] = G[p] @ (J[j] - J[p]) + out[f, p]
            rot[f, j] = G[j]
    if turn:
        return out @ FROM_Z_UP.T, FROM_Z_UP @ rot
    return out, rot


def motion(width, seed):
    """poses [F, width] (moderate seeded rotation vectors) and a smooth root trajectory (Z-up)."""
    rng = np.random.default_rng(seed)
    poses = rng.normal(scale=0.25, size=(FRAMES, width))
    t = np.arange(FRAMES) / 30.0
    trans = np.stack([0.3 * np.sin(2 * t), 0.5 * t, 0.9 + 0.05 * np.cos(3 * t)], axis=1)
    return poses, trans


def smpl_rotvecs(poses, layout):
    """The 24 SMPL joints' rotation vectors out of an AMASS pose vector: the first 22 joints
    (root + 21 body) are the first 66 numbers in both layouts; SMPL's hands are not in either."""
    F = poses.shape[0]
    if layout == "smpl":  # SMPL's own 24 joints, hands included
        return poses.reshape(F, 24, 3)
    r = np.zeros((F, 24, 3))
    r[:, :22] = poses[:, :66].reshape(F, 22, 3)
    return r


def run(*args):
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, timeout=300)


class TwistsImport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(FIXTURE) as f:
            cls.J = rest_joints(json.load(f))

    def path(self, name):
        return os.path.join(TMP, name)

    def imported_positions(self, out, name):
        """Joint world positions [F, 24, 3] and rotation matrices [F, 24, 3, 3] of the animation
        `name` of `out`, at its key times."""
        g = R.Gltf(out)
        index = [i for i, a in enumerate(g.animations) if a.get("name") == name]
        self.assertEqual(len(index), 1, [a.get("name") for a in g.animations])
        times = g.key_times(index[0], "plain")
        self.assertEqual(len(times), FRAMES)
        joints = g.skins[0]["joints"]
        pose = g.pose(index[0], times, joints)
        return (times, np.stack([pose[n]["world_position"] for n in joints], axis=1),
                np.stack([R.quat_to_matrix(pose[n]["world_rotation"]) for n in joints], axis=1))

    def check_import(self, npz, expected, extra=(), name=None):
        out = self.path(os.path.basename(npz).replace(".npz", ".glb"))
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", out, *extra)
        self.assertEqual(p.returncode, 0, p.stderr)
        times, got, got_rot = self.imported_positions(out, name or os.path.splitext(os.path.basename(npz))[0])
        err = np.abs(got - expected[0]).max()
        # |R_got - R_want|_F / sqrt(2) is the angle between them, to first order.
        rot_err = (np.linalg.norm(got_rot - expected[1], axis=(-2, -1)) / np.sqrt(2)).max()
        print(f"  {os.path.basename(npz)} {' '.join(extra)}: max |world position - SMPL FK| = {err:.3g} m, "
              f"world rotation {rot_err:.3g} rad over {FRAMES} frames x 24 joints")
        self.assertLess(err, TOL_M)
        self.assertLess(rot_err, TOL_RAD)
        return p, out, times

    def test_smplh_poses(self):
        poses, trans = motion(156, 1)
        npz = self.path("walk_poses.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_framerate=np.array(30.0), betas=np.zeros(16),
                 gender=np.array(b"female"), dmpls=np.zeros((FRAMES, 8)))
        expected = smpl_fk(self.J, smpl_rotvecs(poses, "smplh"), trans)
        p, out, times = self.check_import(npz, expected)
        np.testing.assert_allclose(times, np.arange(FRAMES, dtype=np.float32) / np.float32(30.0), rtol=0, atol=1e-7)
        self.assertIn("SMPL-H", p.stdout)
        self.assertIn("file joints without a rig joint (30): left_index1, left_index2", p.stdout)
        self.assertIn("rig joints without a file joint, kept at rest (2): left_hand, right_hand", p.stdout)
        ignored = [line for line in p.stdout.splitlines() if line.startswith("ignored arrays: ")]
        self.assertEqual(len(ignored), 1, p.stdout)
        self.assertEqual(sorted(ignored[0][len("ignored arrays: "):].split(", ")), ["betas", "dmpls", "gender"])
        # The character is kept: its mesh and skin are still there, and validators are content.
        g = R.Gltf(out)
        self.assertEqual(len(g.json["meshes"]), 1)
        self.assertEqual(len(g.skins[0]["joints"]), 24)
        report = harness.run_validator([out], TOOLS)[os.path.abspath(out)]
        bad = {c: s for c, s in report.get("codes", {}).items() if s in ("error", "warning")}
        self.assertEqual(bad, {}, report.get("messages"))

    def test_smpl_poses_72(self):
        poses, trans = motion(72, 13)
        npz = self.path("smpl_poses.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_framerate=np.array(30.0))
        expected = smpl_fk(self.J, smpl_rotvecs(poses, "smpl"), trans)
        p, _, _ = self.check_import(npz, expected)
        self.assertIn(": SMPL, ", p.stdout)
        self.assertIn("rig joints without a file joint, kept at rest (0)", p.stdout)

    def test_smplh_up_y_turns_nothing(self):
        poses, trans = motion(156, 2)
        npz = self.path("upright_poses.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_framerate=np.array(30.0))
        expected = smpl_fk(self.J, smpl_rotvecs(poses, "smplh"), trans, turn=False)
        self.check_import(npz, expected, extra=("--up", "y"))

    def test_smplx_poses_float32(self):
        poses, trans = motion(165, 3)
        poses, trans = poses.astype(np.float32), trans.astype(np.float32)
        npz = self.path("dance_stageii.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_frame_rate=np.array(30.0, dtype=np.float32),
                 betas=np.zeros(16, dtype=np.float32), gender=np.array("male"),
                 surface_model_type=np.array("smplx"))
        expected = smpl_fk(self.J, smpl_rotvecs(poses.astype(np.float64), "smplx"), trans.astype(np.float64))
        p, _, _ = self.check_import(npz, expected)
        self.assertIn("SMPL-X", p.stdout)
        self.assertIn("file joints without a rig joint (33): jaw, left_eye_smplhf, right_eye_smplhf", p.stdout)

    def test_smplx_split_arrays(self):
        poses, trans = motion(165, 4)
        npz = self.path("split_stageii.npz")
        np.savez(npz, root_orient=poses[:, :3], pose_body=poses[:, 3:66], pose_jaw=poses[:, 66:69],
                 pose_eye=poses[:, 69:75], pose_hand=poses[:, 75:], trans=trans,
                 mocap_frame_rate=np.array(30.0), betas=np.zeros(16), gender=np.array("neutral"))
        expected = smpl_fk(self.J, smpl_rotvecs(poses, "smplx"), trans)
        self.check_import(npz, expected, extra=("--name", "split"), name="split")

    def test_width_of_no_layout_is_refused(self):
        npz = self.path("odd_poses.npz")
        np.savez(npz, poses=np.zeros((FRAMES, 150)), trans=np.zeros((FRAMES, 3)), mocap_framerate=np.array(30.0))
        out = self.path("odd.glb")
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", out)
        self.assertEqual(p.returncode, 1, p.stderr)
        errors = harness.error_lines(p.stderr)
        self.assertEqual(len(errors), 1, p.stderr)
        for text in ("odd_poses.npz", "150", "SMPL 72", "SMPL-H 156", "SMPL-X 165"):
            self.assertIn(text, errors[0])
        self.assertFalse(os.path.exists(out))

    def test_missing_frame_rate_needs_fps(self):
        poses, trans = motion(156, 5)
        npz = self.path("norate_poses.npz")
        np.savez(npz, poses=poses, trans=trans)
        out = self.path("norate.glb")
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", out)
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("--fps", p.stderr)
        self.assertFalse(os.path.exists(out))
        expected = smpl_fk(self.J, smpl_rotvecs(poses, "smplh"), trans)
        _, _, times = self.check_import(npz, expected, extra=("--fps", "60"))
        self.assertAlmostEqual(float(times[-1]), (FRAMES - 1) / 60.0, places=6)

    def test_pickled_extra_array_is_ignored(self):
        # AMASS SMPL-X *_stageii.npz files carry pickled members (markers_latent_vids): they open.
        poses, trans = motion(156, 12)
        npz = self.path("pickled_extra.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_framerate=np.array(30.0),
                 markers_latent_vids=np.array([{"C7": 3832}], dtype=object))
        expected = smpl_fk(self.J, smpl_rotvecs(poses, "smplh"), trans)
        p, _, _ = self.check_import(npz, expected)
        ignored = [line for line in p.stdout.splitlines() if line.startswith("ignored arrays: ")]
        self.assertEqual(ignored, ["ignored arrays: markers_latent_vids (not read: dtype |O)"], p.stdout)

    def test_object_poses_are_refused(self):
        npz = self.path("pickled_poses.npz")
        np.savez(npz, poses=np.zeros((FRAMES, 156)).astype(object),
                 mocap_framerate=np.array(30.0))
        out = self.path("pickled.glb")
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", out)
        self.assertEqual(p.returncode, 1, p.stderr)
        errors = harness.error_lines(p.stderr)
        self.assertEqual(len(errors), 1, p.stderr)
        self.assertIn("pickled_poses.npz", errors[0])
        self.assertIn("`poses` cannot be read: holds Python objects, which need pickle", errors[0])
        self.assertFalse(os.path.exists(out))

    def test_joint_map_onto_other_names(self):
        # The fixture with every joint renamed, and a map back (one entry by node index).
        with open(FIXTURE) as f:
            doc = json.load(f)
        joints = doc["skins"][0]["joints"]
        for j, n in enumerate(joints):
            doc["nodes"][n]["name"] = f"Bone{j:02d}"
        rig = self.path("renamed.gltf")
        with open(rig, "w") as f:
            json.dump(doc, f)
        lines = [f"{name}: Bone{j:02d}" for j, name in enumerate(SMPL_NAMES[:22]) if j != 5]
        lines.append(f"right_knee: {joints[5]}")
        mapping = self.path("bones.yaml")
        with open(mapping, "w") as f:
            f.write("\n".join(lines) + "\n")
        poses, trans = motion(156, 6)
        npz = self.path("mapped_poses.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_framerate=np.array(30.0))
        out = self.path("mapped.glb")
        p = run("twists", "import", npz, "--skeleton", rig, "--joint-map", mapping, "--out", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("pelvis -> Bone00", p.stdout)
        self.assertIn("right_knee -> Bone05", p.stdout)
        _, got, _ = self.imported_positions(out, "mapped_poses")
        err = np.abs(got - smpl_fk(self.J, smpl_rotvecs(poses, "smplh"), trans)[0]).max()
        print(f"  joint map onto renamed joints: max |world position - SMPL FK| = {err:.3g} m")
        self.assertLess(err, TOL_M)
        # Without the map nothing matches; a typo in the map is named with a suggestion.
        p = run("twists", "import", npz, "--skeleton", rig, "--out", self.path("nomap.glb"))
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("none of the pose file's 52 joints", p.stderr)
        with open(mapping, "a") as f:
            f.write("left_hnad: Bone22\n")
        p = run("twists", "import", npz, "--skeleton", rig, "--joint-map", mapping, "--out", self.path("typo.glb"))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("bones.yaml:23:1", p.stderr)
        self.assertIn("left_hnad", p.stderr)

    def test_out_replacing_an_input_is_refused(self):
        poses, trans = motion(156, 7)
        npz = self.path("safe_poses.npz")
        np.savez(npz, poses=poses, trans=trans, mocap_framerate=np.array(30.0))
        with open(npz, "rb") as f:
            before = f.read()
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", npz)
        self.assertEqual(p.returncode, 2, p.stderr)
        with open(npz, "rb") as f:
            self.assertEqual(f.read(), before)
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", FIXTURE)
        self.assertEqual(p.returncode, 2, p.stderr)
        p = run("twists", "import", npz, "--skeleton", FIXTURE, "--out", self.path("x.glb"), "--up", "x")
        self.assertEqual(p.returncode, 2, p.stderr)


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_twists_import_"))
