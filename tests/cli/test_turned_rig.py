#!/usr/bin/python3
"""tests/tools/turn_joint_frames.py, the maker of acceptance 2's second rig, checked on every
skinned corpus character with the independent sampler (tests/acceptance/gltf_reference.py).

For each character C and its turned rig C' (turns T_j from --turns):
  - every joint's rest world position in C' equals C's to 1e-9 of the rig's height;
  - every joint's rest world rotation in C' is C's times T_j (to 1e-9 rad), every T_j is a real
    turn (>= 20 deg, or a half turn about a coordinate axis for joints of non-uniform scale);
  - the skinning matrices W_j' IBM_j' equal W_j IBM_j (to float32 rounding: glTF's IBMs are
    float32), so the skinned mesh does not move; the mesh accessors decode to the same values;
  - C' has no animation, the input's bytes are unchanged, the same seed gives the same bytes
    and another seed other turns, and the Khronos validator finds no error or warning code in
    C' that C did not have.

Environment as the other Python tests (SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR,
SKELPIPE_TOOLS_DIR). Ends with "N passed, M failed".
"""

import hashlib
import json
import math
import os
import subprocess
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True
SOURCE_DIR = os.environ.get("SKELPIPE_SOURCE_DIR") or os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "acceptance"))
sys.path.insert(0, os.path.join(SOURCE_DIR, "tests", "support"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402

CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
TOOLS = os.path.abspath(os.environ.get("SKELPIPE_TOOLS_DIR") or os.path.join(SOURCE_DIR, "tests", "tools"))
TURN = os.path.join(SOURCE_DIR, "tests", "tools", "turn_joint_frames.py")
INVALID_ASSETS = {"UnassignedSkeleton"}
POS_TOL = 1e-9     # of rig height
ROT_TOL = 1e-9     # rad
F32 = 2.0 ** -23
TMP = None


def skinned_characters():
    with open(os.path.join(CORPUS, "manifest.json")) as f:
        m = json.load(f)
    out = []
    for a in m["assets"]:
        path = os.path.join(CORPUS, a["name"], a["main_file"])
        if a["name"] not in INVALID_ASSETS and R.Gltf(path).skins:
            out.append((a["name"], path))
    return out


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def turn(src, out, seed=12):
    turns = out + ".turns.json"
    p = subprocess.run([sys.executable, TURN, src, out, "--seed", str(seed), "--turns", turns],
                       capture_output=True, text=True, timeout=300)
    if p.returncode != 0:
        raise AssertionError(f"turn_joint_frames failed on {src}: {p.stderr}")
    with open(turns) as f:
        return {int(k): np.array(v) for k, v in json.load(f)["turns"].items()}


def ibms(g, skin):
    s = g.skins[skin]
    if "inverseBindMatrices" not in s:
        return np.broadcast_to(np.eye(4), (len(s["joints"]), 4, 4))
    return g.accessor(s["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)


class TurnedRig(unittest.TestCase):
    made = {}

    @classmethod
    def setUpClass(cls):
        cls.characters = skinned_characters()
        if len(cls.characters) < 10:
            raise AssertionError(f"only {len(cls.characters)} skinned characters in {CORPUS}")
        for name, path in cls.characters:
            before = sha(path)
            out = os.path.join(TMP, name + "_turned.glb")
            cls.made[name] = (path, out, turn(path, out), before)

    def each(self):
        for name, (path, out, turns, before) in self.made.items():
            with self.subTest(character=name):
                yield name, R.Gltf(path), R.Gltf(out), turns

    def test_rest_world_positions_are_unchanged(self):
        worst = 0.0
        for name, g, h, _ in self.each():
            for si, skin in enumerate(g.skins):
                joints = skin["joints"]
                a = g.pose(None, np.zeros(1), joints)
                b = h.pose(None, np.zeros(1), joints)
                height = g.skeleton_height(si)
                err = max(float(np.abs(a[j]["world_position"] - b[j]["world_position"]).max()) for j in joints)
                worst = max(worst, err / height)
                self.assertLessEqual(err, POS_TOL * height, f"skin {si}")
        print(f"\n  rest world positions: worst {worst:.2e} of rig height")

    def test_world_rotations_differ_by_the_turns(self):
        counts = [0, 0]
        for name, g, h, turns in self.each():
            joints = sorted({j for s in g.skins for j in s["joints"]})
            self.assertEqual(sorted(turns), joints)
            a = g.pose(None, np.zeros(1), joints)
            b = h.pose(None, np.zeros(1), joints)
            for j in joints:
                t = turns[j]
                angle = math.degrees(2 * math.atan2(np.linalg.norm(t[:3]), abs(t[3])))
                s = g.rest_trs(j)[2]
                if np.ptp(s) == 0:
                    self.assertGreaterEqual(angle, 20.0 - 1e-9, f"joint {j}")
                    counts[0] += 1
                else:  # a half turn about x, y or z keeps the non-uniform scale exact
                    self.assertAlmostEqual(angle, 180.0, delta=1e-9, msg=f"joint {j}")
                    self.assertEqual(sorted(np.abs(t)), [0.0, 0.0, 0.0, 1.0], f"joint {j}")
                    counts[1] += 1
                want = R.qmul(a[j]["world_rotation"], t)
                self.assertLess(float(R.qangle(want, b[j]["world_rotation"])[0]), ROT_TOL, f"joint {j}")
                self.assertGreater(float(R.qangle(a[j]["world_rotation"], b[j]["world_rotation"])[0]),
                                   math.radians(19.0), f"joint {j}: the axes did not turn")
        print(f"\n  joints turned freely: {counts[0]}, by a half turn (non-uniform scale): {counts[1]}")

    def test_skinning_matrices_and_mesh_are_unchanged(self):
        for name, g, h, _ in self.each():
            for si, skin in enumerate(g.skins):
                joints = skin["joints"]
                a = g.pose(None, np.zeros(1), joints)
                b = h.pose(None, np.zeros(1), joints)
                ia, ib = ibms(g, si), ibms(h, si)
                for k, j in enumerate(joints):
                    m0 = a[j]["world_matrix"][0] @ ia[k]
                    m1 = b[j]["world_matrix"][0] @ ib[k]
                    scale = max(1.0, float(np.abs(m0).max()), float(np.abs(ia[k]).max()) *
                                float(np.abs(a[j]["world_matrix"][0]).max()))
                    self.assertLessEqual(float(np.abs(m0 - m1).max()), 8 * F32 * scale, f"skin {si} joint {j}")
                    # and the IBM really changed (unless the turn were the identity)
                    self.assertGreater(float(np.abs(ia[k] - ib[k]).max()), 1e-3, f"skin {si} joint {j}")
            da, db = R.data_accessors(g), R.data_accessors(h)
            self.assertEqual(set(da), set(db))
            for where, acc in da.items():
                if where.endswith("inverseBindMatrices"):
                    continue
                self.assertTrue(np.array_equal(g.accessor_raw(acc), h.accessor_raw(db[where])), where)
            self.assertEqual(len(h.nodes), len(g.nodes))
            self.assertEqual(h.animations, [])

    def test_inputs_unchanged_and_output_deterministic(self):
        name, (path, out, turns, before) = next(iter(self.made.items()))
        for n, (p, _, _, b) in self.made.items():
            self.assertEqual(sha(p), b, n)
        again = os.path.join(TMP, "again.glb")
        self.assertEqual(set(map(tuple, turn(path, again).values())), set(map(tuple, turns.values())))
        self.assertEqual(sha(again), sha(out))
        other = turn(path, os.path.join(TMP, "other.glb"), seed=13)
        self.assertTrue(all(not np.allclose(other[j], turns[j]) for j in turns if np.ptp(R.Gltf(path).rest_trs(j)[2]) == 0))

    def test_validator_finds_nothing_new(self):
        files = []
        for path, out, _, _ in self.made.values():
            files += [path, out]
        reports = harness.run_validator(files, TOOLS)
        for name, (path, out, _, _) in self.made.items():
            with self.subTest(character=name):
                rin, rout = reports[os.path.abspath(path)], reports[os.path.abspath(out)]
                self.assertNotIn("fatal", rout)
                new = harness.serious_codes(rout) - harness.serious_codes(rin)
                self.assertEqual(new, set(), rout.get("messages", [])[:5])


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_turned_"))
