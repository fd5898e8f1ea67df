#!/usr/bin/python3
"""`skelpipe twists export` and the `twists` stage against Debian's numpy and the independent glTF
sampler tests/acceptance/gltf_reference.py (issue 12, acceptance 4, and acceptance 1 from the file).

- The .npz loads with numpy.load(allow_pickle=False): every key, dtype and shape as the issue's
  table says. Values against the reference's forward kinematics of CMU_01_01: `poses` with
  reference identity are the local rotations (A_parent^-1 A_joint from the reference's world
  rotations), the root sits at J0 + trans (J0 the reference's rest position of the root), the
  product of exponentials of `spatial_twists` (SE(3) exp written here in numpy) times the rest
  world transforms gives the reference's world positions, `twists` rebuild the local transforms.
- With --up z the root turns by +90 deg about X and nothing else does.
- The pipeline stage with an `export:` template: one file per animation of Fox, figures in the
  run report; an export that would replace the input is refused; several animations without
  {animation} are refused naming them.
- In a batch no two inputs write one export file (equal stems in two folders, x.glb and x.gltf,
  with -j 4 too), and no export replaces another input or the --report file: the second claim is
  refused naming both inputs and the file; a template without {stem} or {name} is refused.
- Bad options (unknown reference, fps < 0, a bad template) are refused naming the option.
"""

import json
import os
import re
import pathlib
import shutil
import subprocess
import sys
import unittest

import numpy as np
from scipy.spatial.transform import Rotation

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
sys.path.insert(0, str(HERE.parent / "acceptance"))
import harness  # noqa: E402
import gltf_reference as R  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN", "")
CORPUS = pathlib.Path(os.environ.get("SKELPIPE_CORPUS_DIR", HERE.parent.parent.parent / "shared" / "corpus"))
CMU = CORPUS / "CMU_01_01" / "CMU_01_01.glb"
FOX = CORPUS / "Fox" / "Fox.glb"
TMP = None
RX = Rotation.from_rotvec([np.pi / 2, 0, 0])


def run(args, cwd=None):
    return subprocess.run([BIN] + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=600)


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def se3_exp(xi):
    """exp of the twist (v, w) as a 4x4 matrix (Murray-Li-Sastry 2.36 for |w| != 1)."""
    v, w = np.asarray(xi[:3]), np.asarray(xi[3:])
    t = np.linalg.norm(w)
    m = np.eye(4)
    m[:3, :3] = Rotation.from_rotvec(w).as_matrix()
    if t < 1e-9:
        V = np.eye(3) + 0.5 * hat(w)
    else:
        V = np.eye(3) + (1 - np.cos(t)) / t**2 * hat(w) + (t - np.sin(t)) / t**3 * hat(w) @ hat(w)
    m[:3, 3] = V @ v
    return m


def joint_parents(g, joints):
    """Nearest ancestor of each joint that is a joint of the skin, as an index; -1 for none."""
    index = {n: j for j, n in enumerate(joints)}
    out = []
    for n in joints:
        p = g.parent.get(n)
        while p is not None and p not in index:
            p = g.parent.get(p)
        out.append(-1 if p is None else index[p])
    return out


class Reference:
    """The reference's view of CMU_01_01's clip at its key times, made once."""

    def __init__(self):
        self.g = R.Gltf(str(CMU))
        self.joints = self.g.skins[0]["joints"]
        self.times = self.g.key_times(0)
        self.pose = self.g.pose(0, self.times, self.joints)
        self.rest = self.g.pose(None, np.zeros(1), self.joints)
        self.parents = joint_parents(self.g, self.joints)
        self.height = self.g.skeleton_height(0)

    def world_rotation(self, j):
        return Rotation.from_quat(self.pose[self.joints[j]]["world_rotation"])

    def local_rotation(self, j):
        p = self.parents[j]
        return self.world_rotation(j) if p < 0 else self.world_rotation(p).inv() * self.world_rotation(j)


REF = None


def reference():
    global REF
    if REF is None:
        REF = Reference()
    return REF


def export(name, *flags, source=CMU):
    out = pathlib.Path(TMP) / name
    r = run(["twists", "export", source, out, *flags])
    if r.returncode != 0:
        raise AssertionError(f"exit {r.returncode}: {r.stderr}")
    return out, r


class NpzAgainstReference(unittest.TestCase):
    EXPECTED = {  # key: (dtype, shape with F frames, J joints)
        "poses": ("<f8", ("F", "3J")), "trans": ("<f8", ("F", 3)), "times": ("<f8", ("F",)),
        "mocap_framerate": ("<f8", ()), "joint_names": ("<U", ("J",)), "parents": ("<i8", ("J",)),
        "reference": ("<U", ()), "up": ("<U", ()), "twists": ("<f8", ("F", "J", 6)),
        "spatial_twists": ("<f8", ("F", "J", 6)), "rest_translations": ("<f8", ("J", 3)),
        "offsets": ("<f8", ("F", "J", 3)),
    }

    @classmethod
    def setUpClass(cls):
        cls.path, cls.run_y = export("cmu_identity.npz", "--reference", "identity")
        cls.d = dict(np.load(cls.path, allow_pickle=False))

    def test_keys_dtypes_shapes(self):
        ref = reference()
        F, J = len(ref.times), len(ref.joints)
        sizes = {"F": F, "J": J, "3J": 3 * J}
        self.assertEqual(sorted(self.d), sorted(self.EXPECTED))
        for key, (dtype, shape) in self.EXPECTED.items():
            a = self.d[key]
            self.assertTrue(a.dtype.str.startswith(dtype), f"{key}: {a.dtype.str}")
            self.assertEqual(a.shape, tuple(sizes.get(s, s) for s in shape), key)
        self.assertEqual(str(self.d["reference"]), "identity")
        self.assertEqual(str(self.d["up"]), "y")
        self.assertEqual(float(self.d["mocap_framerate"]), 120.0)
        np.testing.assert_array_equal(self.d["times"], ref.times)
        self.assertEqual(list(self.d["joint_names"]), [ref.g.nodes[n]["name"] for n in ref.joints])
        self.assertEqual(list(self.d["parents"]), ref.parents)
        self.assertIn("wrote", self.run_y.stdout)
        self.assertIn("2752 frames x 31 joints", self.run_y.stdout)

    def test_speed_and_large_steps_match_the_reference(self):
        ref = reference()
        names = [ref.g.nodes[n]["name"] for n in ref.joints]
        speeds, steps = [], 0
        for j in range(len(ref.joints)):
            local = ref.local_rotation(j)
            step = np.degrees((local[:-1].inv() * local[1:]).magnitude())
            speeds.append(float(np.max(step / np.diff(ref.times))))
            steps += int(np.sum(step > 45))
        fastest = int(np.argmax(speeds))
        m = re.search(r"max speed ([0-9.e+]+) deg/s \(([^)]*)\)", self.run_y.stdout)
        self.assertIsNotNone(m, self.run_y.stdout)
        self.assertAlmostEqual(float(m.group(1)) / speeds[fastest], 1, delta=1e-3)
        self.assertEqual(m.group(2), names[fastest])
        self.assertIn(f", {steps} steps over max_step_deg", self.run_y.stdout)

    def test_hemisphere_flips_are_the_source_keys_sign_changes(self):
        ref = reference()
        g = ref.g
        flips = 0
        joints = set(ref.joints)
        for ch in g.channels(0):
            if ch.node in joints and ch.path == "rotation":
                q = g.accessor(ch.sampler["output"])
                flips += int(np.sum(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0))
        self.assertGreater(flips, 0)
        self.assertIn(f", {flips} source hemisphere flips,", self.run_y.stdout)

    def test_poses_are_the_local_rotations(self):
        ref = reference()
        poses = self.d["poses"]
        worst = 0.0
        for j in range(len(ref.joints)):
            exported = Rotation.from_rotvec(poses[:, 3 * j:3 * j + 3])
            worst = max(worst, float(np.max((exported.inv() * ref.local_rotation(j)).magnitude())))
        self.assertLess(worst, 1e-9)

    def test_root_sits_at_j0_plus_trans(self):
        ref = reference()
        root = ref.joints[0]
        self.assertEqual(ref.parents[0], -1)
        j0 = self.d["rest_translations"][0]
        np.testing.assert_allclose(j0, ref.rest[root]["world_position"][0], atol=1e-12)
        np.testing.assert_allclose(j0 + self.d["trans"], ref.pose[root]["world_position"], atol=1e-9 * ref.height)

    def test_spatial_twists_chain_to_the_world_transforms(self):
        ref = reference()
        st = self.d["spatial_twists"]
        worst = 0.0
        for t in range(0, len(ref.times), 25):
            motion = {}
            for j in range(len(ref.joints)):  # skin.joints of CMU lists parents first
                p = ref.parents[j]
                self.assertLess(p, j)
                motion[j] = (np.eye(4) if p < 0 else motion[p]) @ se3_exp(st[t, j])
                world = motion[j] @ ref.rest[ref.joints[j]]["world_matrix"][0]
                worst = max(worst, float(np.linalg.norm(world[:3, 3] - ref.pose[ref.joints[j]]["world_position"][t])))
        self.assertLess(worst, 1e-9 * ref.height)

    def test_local_twists_rebuild_the_local_transforms(self):
        ref = reference()
        tw, off = self.d["twists"], self.d["offsets"]
        for t in range(0, len(ref.times), 100):
            for j in range(len(ref.joints)):
                p = ref.parents[j]
                m = se3_exp(tw[t, j])
                m[:3, 3] += m[:3, :3] @ off[t, j]  # exp(hat(xi)) [[I, t_j], [0, 1]]
                c = ref.pose[ref.joints[j]]["world_position"][t]
                expected = c if p < 0 else ref.world_rotation(p)[t].inv().apply(c - ref.pose[ref.joints[p]]["world_position"][t])
                np.testing.assert_allclose(m[:3, 3], expected, atol=1e-9 * ref.height)
                np.testing.assert_allclose(m[:3, :3], ref.local_rotation(j)[t].as_matrix(), atol=1e-9)


class SelectedJoints(unittest.TestCase):
    def test_a_leg_hangs_from_its_own_root_at_j0_plus_trans(self):
        # CMU's Hips rest at the origin; a leg alone has a root that does not, so J0 matters.
        ref = reference()
        names = [ref.g.nodes[n]["name"] for n in ref.joints]
        picked = [names.index(n) for n in ("LeftUpLeg", "LeftLeg", "LeftFoot")]
        path, _ = export("leg.npz", "--joints", "LeftUpLeg,LeftLeg,3,LeftFoot", "--reference", "identity", "--up", "z")
        d = np.load(path, allow_pickle=False)
        self.assertEqual(list(d["joint_names"]), ["LeftUpLeg", "LeftLeg", "LeftFoot"])
        self.assertEqual(list(d["parents"]), [-1, 0, 1])
        root = ref.joints[picked[0]]
        j0 = ref.rest[root]["world_position"][0]
        self.assertGreater(float(np.linalg.norm(j0)), 0.05)
        np.testing.assert_allclose(d["rest_translations"][0], j0, atol=1e-12)
        np.testing.assert_allclose(j0 + d["trans"], RX.apply(ref.pose[root]["world_position"]), atol=1e-9 * ref.height)
        # identity root: Rx times its world rotation; the others: local to the picked parent
        root_rot = Rotation.from_rotvec(d["poses"][:, :3])
        self.assertLess(float(np.max((root_rot.inv() * RX * ref.world_rotation(picked[0])).magnitude())), 1e-9)
        foot = Rotation.from_rotvec(d["poses"][:, 6:9])
        expected = ref.world_rotation(picked[1]).inv() * ref.world_rotation(picked[2])
        self.assertLess(float(np.max((foot.inv() * expected).magnitude())), 1e-9)


class UpZ(unittest.TestCase):
    def test_only_the_root_turns(self):
        ref = reference()
        y, _ = export("cmu_wa_y.npz", "--reference", "world_aligned")
        z, _ = export("cmu_wa_z.npz", "--reference", "world_aligned", "--up", "z")
        dy, dz = np.load(y, allow_pickle=False), np.load(z, allow_pickle=False)
        self.assertEqual(str(dz["up"]), "z")
        root = ref.joints[0]
        np.testing.assert_allclose(dz["rest_translations"][0] + dz["trans"],
                                   RX.apply(ref.pose[root]["world_position"]), atol=1e-9 * ref.height)
        # world_aligned root: Rx times the glTF value
        turned = RX * Rotation.from_rotvec(dy["poses"][:, :3])
        self.assertLess(float(np.max((turned.inv() * Rotation.from_rotvec(dz["poses"][:, :3])).magnitude())), 1e-12)
        np.testing.assert_array_equal(dz["poses"][:, 3:], dy["poses"][:, 3:])
        np.testing.assert_array_equal(dz["spatial_twists"][:, 1:], dy["spatial_twists"][:, 1:])
        np.testing.assert_array_equal(dz["rest_translations"], dy["rest_translations"])


class StageAndVerb(unittest.TestCase):
    def test_pipeline_exports_one_file_per_animation_with_figures(self):
        d = harness.fresh_dir(TMP, "pipe")
        shutil.copy(FOX, d / "fox.glb")
        (d / "p.yaml").write_text(
            "version: 1\ninputs: [fox.glb]\nstages:\n  - load: {}\n"
            "  - twists: { export: 'out/{stem}_{animation}.npz', reference: rest, fps: 30 }\n")
        r = run(["run", d / "p.yaml", "--report", d / "r.json"], cwd=d)
        self.assertEqual(r.returncode, 0, r.stderr)
        g = R.Gltf(str(FOX))
        names = [a["name"] for a in g.animations]
        self.assertEqual(sorted(p.name for p in (d / "out").iterdir()), sorted(f"fox_{n}.npz" for n in names))
        for i, n in enumerate(names):
            f = np.load(d / "out" / f"fox_{n}.npz", allow_pickle=False)
            self.assertEqual(str(f["reference"]), "rest")
            end = float(g.key_times(i).max())
            grid = np.arange(int(np.floor(end * 30 + 1e-3)) + 1) / 30  # uniform, up to the end
            np.testing.assert_allclose(f["times"], grid.astype(np.float32), atol=0)
            self.assertEqual(float(f["mocap_framerate"]), 30.0)
        rep = json.loads((d / "r.json").read_text())
        stage = [s for s in rep["files"][0]["stages"] if s["stage"] == "twists"][0]
        figures = stage["figures"]
        for i in range(len(names)):
            for key in ("frames", "joints", "max_angle_range_deg", "max_speed_deg_s", "hemisphere_flips",
                        "steps_over_max_step", "joints[0].max_speed_deg_s", "joints[0].angle_range_deg"):
                self.assertIn(f"animations[{i}].{key}", figures)
            self.assertEqual(figures[f"animations[{i}].joints"], 24)
        # One warning per clip and joint whose offset is animated: a joint below the skin's root
        # with a translation channel in the source (b_Hip_01 of every clip of Fox), naming it.
        js = g.json
        root = js["skins"][0]["joints"][0]
        for i, a in enumerate(js["animations"]):
            moved = sorted({js["nodes"][c["target"]["node"]]["name"] for c in a["channels"]
                            if c["target"]["path"] == "translation" and c["target"]["node"] != root})
            self.assertEqual(moved, ["b_Hip_01"])
            got = [w for w in stage["warnings"] if w["path"] == f"animations[{i}]"]
            self.assertEqual(len(got), 1, stage["warnings"])
            self.assertEqual((got[0]["code"], got[0]["severity"], got[0]["time_s"]),
                             ("TWISTS_TRANSLATED_JOINT", "warning", None))
            self.assertIn(f'"{a["name"]}"', got[0]["message"])
            self.assertIn('"b_Hip_01"', got[0]["message"])
            self.assertIn("offset from its parent joint is animated", got[0]["message"])
            self.assertEqual(got[0]["text"], f'TWISTS_TRANSLATED_JOINT, animations[{i}]: {got[0]["message"]}')
            # `run` prints it too (every stage's warnings, not only validate's findings).
            self.assertIn(f'{d / "fox.glb"}: warning: {got[0]["text"]}', r.stderr)

    def test_export_that_would_replace_the_input_is_refused(self):
        d = harness.fresh_dir(TMP, "clash")
        shutil.copy(FOX, d / "fox.json")  # a glTF binary under a .json name: it is the input
        before = (d / "fox.json").read_bytes()
        r = run(["twists", "export", d / "fox.json", d / "{stem}.json", "--animation", "0"])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("would replace", r.stderr)
        (d / "p.yaml").write_text(
            "version: 1\ninputs: [fox.json]\nstages:\n  - load: {}\n"
            "  - twists: { export: '{stem}.json', animations: [Walk] }\n")
        r = run(["run", d / "p.yaml"], cwd=d)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("would replace", r.stderr)
        self.assertEqual((d / "fox.json").read_bytes(), before)
        self.assertEqual(harness.temporaries(d), [])

    def batch(self, name, files, tpl, *flags, jobs=1):
        """A run of `inputs: [files]` (copies of Fox) exporting Walk to `tpl`, -j 1."""
        d = harness.fresh_dir(TMP, name)
        for f in files:
            (d / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(FOX, d / f)
        (d / "p.yaml").write_text(
            f"version: 1\ninputs: [{', '.join(files)}]\nstages:\n  - load: {{}}\n"
            f"  - twists: {{ export: '{tpl}', animations: [Walk], fps: 10 }}\n")
        return d, run(["run", d / "p.yaml", "-j", str(jobs), *flags], cwd=d)

    def test_export_needs_the_inputs_name(self):
        d = harness.fresh_dir(TMP, "dironly")
        (d / "p.yaml").write_text(
            "version: 1\ninputs: [clips/*.glb]\nstages:\n  - load: {}\n"
            "  - twists: { export: 'out/{dir}/{animation}.npz' }\n")
        r = run(["check", d / "p.yaml"])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("'export'", r.stderr)
        self.assertIn("{stem} or {name}", r.stderr)

    def assert_one_claim_refused(self, r, d, first, second, file):
        self.assertEqual(r.returncode, 1, r.stderr)
        line = [l for l in r.stderr.splitlines() if "is also written by input" in l]
        self.assertEqual(len(line), 1, r.stderr)
        for name in (first, second, file):
            self.assertIn(name, line[0])
        self.assertEqual(harness.temporaries(d), [])

    def test_equal_stems_in_two_folders_are_refused(self):
        d, r = self.batch("stems", ["a/x.glb", "b/x.glb"], "out/{stem}.npz")
        self.assert_one_claim_refused(r, d, "a/x.glb", "b/x.glb", "x.npz")
        self.assertEqual(sorted(p.name for p in (d / "out").iterdir()), ["x.npz"])

    def test_equal_stems_side_by_side_are_refused(self):
        d, r = self.batch("sides", ["x.glb", "x.gltf"], "out/{stem}.npz")
        self.assert_one_claim_refused(r, d, "x.glb", "x.gltf", "x.npz")

    def test_equal_stems_with_several_jobs_are_refused(self):
        d, r = self.batch("racing", [f"{c}/x.glb" for c in "abcd"], "out/{stem}.npz", jobs=4)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertGreaterEqual(len([l for l in r.stderr.splitlines() if "is also written by input" in l]), 1, r.stderr)
        self.assertEqual(len([l for l in r.stderr.splitlines() if l.startswith("ok ")]), 1, r.stderr)

    def test_export_may_not_replace_another_input(self):
        d, r = self.batch("otherinput", ["a.glb", "a.json"], "{stem}.json")
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertEqual((d / "a.json").read_bytes(), FOX.read_bytes())
        self.assertIn("would replace", r.stderr)
        self.assertEqual(harness.temporaries(d), [])

    def test_export_may_not_replace_the_report(self):
        d, r = self.batch("report", ["fox.glb"], "out/{stem}.json", "--report", "out/fox.json")
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("would replace", r.stderr)
        self.assertIn("--report", r.stderr)
        rep = json.loads((d / "out" / "fox.json").read_text())  # the report, not an export
        self.assertEqual(rep["format"], "skelpipe-run-report/1")

    def test_a_clip_that_fails_late_leaves_no_file(self):
        d = harness.fresh_dir(TMP, "late")
        shutil.copy(FOX, d / "fox.glb")
        (d / "out").mkdir()
        (d / "out" / "Run").write_text("a file where the last clip's folder would be\n")
        (d / "p.yaml").write_text(
            "version: 1\ninputs: [fox.glb]\nstages:\n  - load: {}\n"
            "  - twists: { export: 'out/{animation}/{stem}.npz', fps: 10 }\n")
        r = run(["run", d / "p.yaml"], cwd=d)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("Run", r.stderr)
        self.assertEqual([p for p in (d / "out").rglob("*.npz")], [])  # Survey's and Walk's neither
        self.assertEqual(harness.temporaries(d / "out"), [])

    def test_several_animations_need_the_placeholder(self):
        d = harness.fresh_dir(TMP, "many")
        r = run(["twists", "export", FOX, d / "fox.npz"])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("{animation}", r.stderr)
        for name in ("Survey", "Walk", "Run"):
            self.assertIn(f'"{name}"', r.stderr)
        self.assertFalse((d / "fox.npz").exists())
        r = run(["twists", "export", FOX, d / "fox.npz", "--animation", "Run"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue((d / "fox.npz").exists())

    def test_bad_options_name_the_option(self):
        d = harness.fresh_dir(TMP, "bad")
        for flags, option in ((["--reference", "bind"], "--reference"), (["--fps", "-1"], "--fps"),
                              (["--up", "x"], "--up"), (["--max-step-deg", "0"], "--max-step-deg"),
                              (["--max-step-deg", "180.5"], "--max-step-deg")):  # no turn is above 180 deg
            r = run(["twists", "export", CMU, d / "x.npz", *flags])
            self.assertEqual(r.returncode, 2, (flags, r.stderr))
            self.assertIn(option, r.stderr)
        for out in ("x.txt", "x_{take}.npz"):
            r = run(["twists", "export", CMU, d / out])
            self.assertEqual(r.returncode, 2, (out, r.stderr))
            self.assertIn("OUT", r.stderr)
        for options, option in (("{ reference: bind }", "reference"), ("{ fps: -1 }", "fps"),
                                ("{ export: 'a.txt' }", "export"), ("{ export: '{take}.npz' }", "export"),
                                ("{ export: 'out/{animation}.npz' }", "export")):
            (d / "p.yaml").write_text(f"version: 1\ninputs: [{CMU}]\nstages:\n  - load: {{}}\n  - twists: {options}\n")
            r = run(["check", d / "p.yaml"])
            self.assertEqual(r.returncode, 2, (options, r.stderr))
            self.assertIn(f"'{option}'", r.stderr)
        self.assertEqual(list(d.glob("*.npz")), [])

    def test_stage_is_described(self):
        r = run(["stages", "twists"])
        self.assertEqual(r.returncode, 0, r.stderr)
        for option in ("skin", "joints", "animations", "fps", "reference", "up", "max_step_deg", "export"):
            self.assertIn(option, r.stdout)


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_twists_export_"))
