#!/usr/bin/python3
"""`skelpipe ik` smoke test (issue 13): the verb's flags, its printout and exit codes on PAB_Walk
(41 frames), checked with the independent sampler tests/acceptance/gltf_reference.py. The
acceptance measurements (skated clips, pops, limits against scipy) are test_ik_acceptance.py's.

- Both feet locked with --root.adjust-height: exit 0, one summary line per constraint with the
  slide before -> after; sampled independently, the left ankle drifts less than 1 mm horizontally
  over the clip's first contact, and every joint outside the two legs (the hips too, which only
  move in height) has the input's local rotations at every key.
- --max-speed-mps / --max-height-m / --min-duration-s reach every --lock's detection, and each
  constraint's line prints the thresholds used.
- The skinned-vertex error (issue 14): on PAB_Walk (skinned) `run --report` holds
  animations[0].vertex_error_max_m > 0 for the ik stage and the verb prints its "skinned vertices"
  line; on the same file with its mesh taken out, neither.
- A bad --lock, an unknown joint (with a did-you-mean), a chain root that is not an ancestor: exit
  2, 1, 1, each naming what is wrong, nothing written. --strict on an unreachable lock: exit 1.

    SKELPIPE_BIN=build/src/skelpipe /usr/bin/python3 tests/cli/test_ik_verb.py
"""

import json
import os
import pathlib
import re
import struct
import subprocess
import sys
import unittest

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "support"))
sys.path.insert(0, str(HERE.parent / "acceptance"))
import harness  # noqa: E402
import gltf_reference as R  # noqa: E402

BIN = os.environ.get("SKELPIPE_BIN", "")
CORPUS = pathlib.Path(os.environ.get("SKELPIPE_CORPUS_DIR", HERE.parent.parent.parent / "shared" / "corpus"))
PAB = CORPUS / "PAB_Walk" / "PAB_Walk.glb"
TMP = None
LEGS = {"LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"}


def run(args):
    return subprocess.run([BIN] + [str(a) for a in args], capture_output=True, text=True, timeout=300,
                          cwd=TMP)


class IkVerb(unittest.TestCase):
    def test_locking_prints_the_slide_and_moves_only_the_legs(self):
        out = pathlib.Path(TMP) / "locked.glb"
        r = run(["ik", PAB, out, "--lock", "LeftFoot:LeftUpLeg", "--lock", "RightFoot:RightUpLeg",
                 "--root.adjust-height"])
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = re.findall(r"constraints\[(\d)\] (\w+): \d+ contacts, slide ([\d.e+-]+) m -> ([\d.e+-]+) m, "
                           r"(\d+) frames out of reach", r.stdout)
        self.assertEqual([(c, name) for c, name, *_ in lines], [("0", "LeftFoot"), ("1", "RightFoot")], r.stdout)
        for _, _, before, after, unreachable in lines:
            self.assertGreater(float(before), 10 * float(after), r.stdout)
            self.assertEqual(unreachable, "0", r.stdout)
        src, dst = R.Gltf(str(PAB)), R.Gltf(str(out))
        times = src.key_times(0, "plain")
        joints = src.skins[0]["joints"]
        a, b = src.pose(0, times, joints), dst.pose(0, times, joints)
        for j in joints:
            name = src.nodes[j].get("name")
            if name in LEGS:
                continue
            qa, qb = np.asarray(a[j]["local_rotation"]), np.asarray(b[j]["local_rotation"])
            d = np.minimum(np.abs(qa - qb).max(axis=1), np.abs(qa + qb).max(axis=1)).max()
            self.assertLess(d, 1e-7, f"{name} turned")
        # The first left contact (t = 0.03 .. 0.17 s in the clean clip): the ankle holds still.
        foot = next(j for j in joints if src.nodes[j].get("name") == "LeftFoot")
        p = np.asarray(b[foot]["world_position"])
        inside = (times >= 0.05) & (times <= 0.15)
        drift = np.linalg.norm((p[inside] - p[inside][0])[:, [0, 2]], axis=1).max()
        self.assertLess(drift, 1e-3)

    def test_bad_locks_and_joints_are_refused(self):
        out = pathlib.Path(TMP) / "bad.glb"
        for lock, code, words in (("LeftFoot", 2, "expected EFFECTOR:CHAIN_ROOT"),
                                  ("LeftFot:LeftUpLeg", 1, 'did you mean "LeftFoot"'),
                                  ("LeftFoot:RightUpLeg", 1, "is not an ancestor of the effector")):
            r = run(["ik", PAB, out, "--lock", lock])
            self.assertEqual(r.returncode, code, (lock, r.stderr))
            self.assertIn(words, r.stderr)
            self.assertFalse(out.exists())
        r = run(["ik", PAB, out, "--lock", "LeftFoot:LeftUpLeg", "--solver.method", "two_bone", "--lock",
                 "Lefthand:Spine"])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("two_bone needs a hip-knee-ankle chain of 3 joints", r.stderr)

    def test_contact_thresholds_are_flags_and_printed(self):
        out = pathlib.Path(TMP) / "thresholds.glb"
        line = r"constraints\[0\] LeftFoot: .*; contacts below ([\d.e+-]+) m/s and ([\d.e+-]+) m"
        r = run(["ik", PAB, out, "--lock", "LeftFoot:LeftUpLeg"])
        self.assertEqual(r.returncode, 0, r.stderr)
        auto = re.search(line, r.stdout)
        self.assertIsNotNone(auto, r.stdout)
        out.unlink()
        r = run(["ik", PAB, out, "--lock", "LeftFoot:LeftUpLeg", "--max-speed-mps", "0.123",
                 "--max-height-m", "0.0456", "--min-duration-s", "0.05"])
        self.assertEqual(r.returncode, 0, r.stderr)
        given = re.search(line, r.stdout)
        self.assertIsNotNone(given, r.stdout)
        self.assertEqual((given.group(1), given.group(2)), ("0.123", "0.0456"), r.stdout)
        self.assertNotEqual(auto.groups(), given.groups())

    def test_strict_fails_where_a_warning_would_be_printed(self):
        out = pathlib.Path(TMP) / "strict.glb"
        # Only the knee may turn: the ankle stays on a sphere about it, and the held point, nearer
        # than the shin's length at some frames, is out of its reach there (a warning)...
        lock = ["ik", PAB, out, "--lock", "LeftFoot:LeftLeg", "--root.adjust-height"]
        r = run(lock)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stderr, r"warning: .*IK_UNREACHABLE at t=[\d.]+ s, animations\[0\]: effector LeftFoot, "
                                   r"[\d.]+ cm short")
        out.unlink()
        # ... and with --strict an error, nothing written.
        r = run(lock + ["--strict"])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("IK_UNREACHABLE at t=", r.stderr)
        self.assertIn("effector LeftFoot", r.stderr)
        self.assertIn("strict", r.stderr)
        self.assertFalse(out.exists())

def without_meshes(src, dst):
    """`src` (a GLB) with no mesh: the nodes' mesh and skin references and the meshes dropped, the
    skins (the joints) and the binary chunk kept as they are."""
    data = pathlib.Path(src).read_bytes()
    json_length, = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + json_length])
    for node in doc["nodes"]:
        if "mesh" in node:
            node.pop("mesh")
            node.pop("skin", None)
    doc.pop("meshes")
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    rest = data[20 + json_length:]
    pathlib.Path(dst).write_bytes(struct.pack("<4sII", b"glTF", 2, 20 + len(text) + len(rest))
                                  + struct.pack("<I4s", len(text), b"JSON") + text + rest)


class VertexError(unittest.TestCase):
    def run_report(self, source, name):
        cfg = pathlib.Path(TMP) / f"{name}.yaml"
        cfg.write_text(f"version: 1\ninputs: [{json.dumps(str(source))}]\noutput: {json.dumps(name + '_out.glb')}\n"
                       "stages:\n  - load: {}\n  - ik:\n      constraints:\n"
                       "        - lock_contacts: { effector: LeftFoot, chain_root: LeftUpLeg }\n  - write: {}\n")
        report = pathlib.Path(TMP) / f"{name}.json"
        r = run(["run", cfg, "--report", report])
        self.assertEqual(r.returncode, 0, r.stderr)
        stages = json.loads(report.read_text())["files"][0]["stages"]
        return next(s for s in stages if s["stage"] == "ik")["figures"]

    def test_ik_reports_the_skinned_vertex_error_when_there_is_a_mesh(self):
        bare = pathlib.Path(TMP) / "PAB_Walk_no_mesh.glb"
        without_meshes(PAB, bare)
        self.assertEqual(len(R.Gltf(str(bare)).json.get("meshes", [])), 0)
        skinned = self.run_report(PAB, "skinned")
        self.assertIn("animations[0].vertex_error_max_m", skinned)
        self.assertGreater(skinned["animations[0].vertex_error_max_m"], 0)
        self.assertIn("animations[0].vertex_error_mean_m", skinned)
        self.assertGreater(skinned["animations[0].constraints[0].slide_before_m"], 0, "the foot was locked")
        plain = self.run_report(bare, "bare")
        self.assertIn("animations[0].constraints[0].slide_before_m", plain)
        self.assertEqual([k for k in plain if "vertex_error" in k], [])
        line = r"^    skinned vertices: max ([\d.e+-]+) m, mean [\d.e+-]+ m, worst meshes\[0\]\.primitives\[0\] vertex \d+"
        r = run(["ik", PAB, pathlib.Path(TMP) / "v.glb", "--lock", "LeftFoot:LeftUpLeg"])
        self.assertEqual(r.returncode, 0, r.stderr)
        m = re.search(line, r.stdout, flags=re.M)
        self.assertIsNotNone(m, r.stdout)
        self.assertAlmostEqual(float(m.group(1)), skinned["animations[0].vertex_error_max_m"],
                               delta=1e-3 * float(m.group(1)))
        r = run(["ik", bare, pathlib.Path(TMP) / "b.glb", "--lock", "LeftFoot:LeftUpLeg"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("skinned vertices", r.stdout)


if __name__ == "__main__":
    sys.exit(harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_ik_verb_"))
