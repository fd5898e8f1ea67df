#!/usr/bin/python3
"""`skelpipe inspect` and the parts of `skelpipe sample` that the corpus comparison
(tests/acceptance/test_sample_vs_reference.py) cannot show (issue 10, items 4 and 7).

  - One meaning of duration: a clip whose keys start at 1/30 s lasts until its last key;
    `inspect` (text and --json), `sample` and `validate` give the same number, and a validate
    rule (min/max_duration_s) written from inspect's number passes while a tighter one fails.
  - inspect --channels: one row per channel of the file (target node name or
    KHR_animation_pointer pointer, path, keys, interpolation, bytes, key range); bytes per
    animation (each accessor once); --animation INDEX|NAME; a pointer-only animation
    (corpus AnimationPointer) shows its time range and validate checks its length.
  - sample --world-matrix under a non-uniform, negative ancestor scale: world_matrix is the
    product of the local matrices (computed here with numpy), world_rotation the product of the
    local rotations (as --help says), which there is not the rotation of the world matrix.
Expected values come from the files (numpy / gltf_reference.py), never from skelpipe.

Environment: SKELPIPE_BIN, SKELPIPE_SOURCE_DIR, SKELPIPE_CORPUS_DIR. `-k TEXT` selects tests.
Ends with "N passed, M failed".
"""

import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "support"))
sys.path.insert(0, str(HERE.parent / "acceptance"))
import gltf_reference as R  # noqa: E402
import harness  # noqa: E402
import test_bad_input as bad  # noqa: E402

SOURCE_DIR = Path(os.environ.get("SKELPIPE_SOURCE_DIR", HERE.parent.parent)).resolve()
BIN = Path(os.path.abspath(os.environ.get("SKELPIPE_BIN", SOURCE_DIR / "build" / "src" / "skelpipe")))
CORPUS = Path(os.environ.get("SKELPIPE_CORPUS_DIR", SOURCE_DIR.parent / "shared" / "corpus")).resolve()
TMP = Path(tempfile.mkdtemp(prefix="skelpipe_inspect_"))
TIMES = 6  # fixtures/two_bone_arm.gltf: the time accessor every sampler shares
ELEMENT = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
COMPONENT = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}


def run(args):
    p = subprocess.run([str(BIN)] + [str(a) for a in args], capture_output=True, text=True,
                       timeout=120, stdin=subprocess.DEVNULL)
    return p


def f32(x):
    return float(np.float32(x))


def accessor_bytes(doc, i):
    """count x element size, plus sparse indices and values (README: inspect --channels)."""
    a = doc["accessors"][i]
    element = ELEMENT[a["type"]] * COMPONENT[a["componentType"]]
    n = a["count"] * element if "bufferView" in a else 0
    if "sparse" in a:
        n += a["sparse"]["count"] * (element + COMPONENT[a["sparse"]["indices"]["componentType"]])
    return n


def late_arm():
    """fixtures/two_bone_arm.gltf with every key 1/30 s later: keys from 1/30 to 31/30 s."""
    doc, data = bad.load_base()
    anim = doc["animations"][0]
    assert {s["input"] for s in anim["samplers"]} == {TIMES}
    acc = doc["accessors"][TIMES]
    view = doc["bufferViews"][acc["bufferView"]]
    off = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    t = np.frombuffer(bytes(data[off:off + 4 * acc["count"]]), "<f4").astype(np.float64)
    assert t[0] == 0.0 and abs(t[-1] - 1.0) < 1e-6, t
    shifted = (t + 1.0 / 30).astype("<f4")
    data[off:off + 4 * acc["count"]] = shifted.tobytes()
    acc["min"], acc["max"] = [float(shifted[0])], [float(shifted[-1])]
    path = TMP / "late_arm.gltf"
    path.write_bytes(bad.gltf_text(doc, data))
    return path, float(shifted[0]), float(shifted[-1])


class Duration(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.path, cls.first, cls.last = late_arm()

    def inspect_json(self, *extra):
        r = run(["inspect", self.path, "--json"] + list(extra))
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout)

    def validate(self, rules):
        f = TMP / "rules.yaml"
        f.write_text(rules)
        r = run(["validate", "--format", "json", "--rules", f, self.path])
        self.assertIn(r.returncode, (0, 1), r.stderr)
        codes = [x["code"] for x in json.loads(r.stdout)["files"][0]["findings"]]
        return r.returncode, codes

    def test_inspect_gives_the_last_key_time_and_where_keys_start(self):
        a = self.inspect_json()["animations"][0]
        self.assertEqual(a["start"], self.first)
        self.assertEqual(a["end"], self.last)
        self.assertEqual(a["duration"], self.last, "duration = last key time, not end - start")
        r = run(["inspect", self.path])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn(f'animation 0 "wave": {self.last:.4f} s (keys from {self.first:.4f}), 4 channels',
                      r.stdout)

    def test_sample_gives_the_same_duration(self):
        d = self.inspect_json()["animations"][0]["duration"]
        r = run(["sample", self.path, "--fps", "30"])
        self.assertEqual(r.returncode, 0, r.stderr)
        a = json.loads(r.stdout)["animations"][0]
        self.assertEqual(a["duration"], d)
        self.assertEqual(a["start"], self.first)
        self.assertEqual(a["times"][0], 0.0, "sampling starts at t = 0")
        self.assertEqual(a["times"][-1], d, "and ends at the duration")

    def test_a_rule_written_from_inspects_number_passes(self):
        r = run(["inspect", self.path])
        printed = r.stdout.split('"wave": ')[1].split(" s ")[0]  # what a user copies
        for rules in (f"max_duration_s: {printed}\n", f"min_duration_s: {printed}\n",
                      f"min_duration_s: {printed}\nmax_duration_s: {printed}\n"):
            rc, codes = self.validate(rules)
            self.assertNotIn("ANIMATION_TOO_LONG", codes, rules)
            self.assertNotIn("ANIMATION_TOO_SHORT", codes, rules)
        # end - start (1.0 s here) is not the duration: a rule written from it fails
        rc, codes = self.validate(f"max_duration_s: {self.last - self.first:.4f}\n")
        self.assertEqual((rc, codes.count("ANIMATION_TOO_LONG")), (1, 1), codes)
        rc, codes = self.validate(f"min_duration_s: {self.last + 0.01:.4f}\n")
        self.assertEqual((rc, codes.count("ANIMATION_TOO_SHORT")), (1, 1), codes)


class Channels(unittest.TestCase):
    def test_channel_table_of_the_arm(self):
        fixture = SOURCE_DIR / "fixtures" / "two_bone_arm.gltf"
        doc = json.loads(fixture.read_text())
        r = run(["inspect", fixture, "--json", "--channels"])
        self.assertEqual(r.returncode, 0, r.stderr)
        a = json.loads(r.stdout)["animations"][0]
        src = doc["animations"][0]
        want = []
        for ci, ch in enumerate(src["channels"]):
            s = src["samplers"][ch["sampler"]]
            node = ch["target"]["node"]
            want.append({"channel": ci, "node": node, "target": doc["nodes"][node]["name"],
                         "path": ch["target"]["path"], "passthrough": False,
                         "keys": doc["accessors"][s["input"]]["count"],
                         "interpolation": s.get("interpolation", "LINEAR"),
                         "bytes": accessor_bytes(doc, s["input"]) + accessor_bytes(doc, s["output"])})
        got = [{k: c[k] for k in want[0]} for c in a["channel_list"]]
        self.assertEqual(got, want)
        used = {s[k] for s in src["samplers"] for k in ("input", "output")}
        self.assertEqual(a["bytes"], sum(accessor_bytes(doc, i) for i in used),
                         "each accessor once per animation")
        self.assertNotIn("channel_list", self.plain_json(fixture)["animations"][0],
                         "the table only on request")
        text = run(["inspect", fixture, "--channels"]).stdout
        row = want[0]
        line = [ln for ln in text.splitlines() if f'"{row["target"]}"' in ln and row["path"] in ln]
        self.assertEqual(len(line), 1, text)
        self.assertEqual(line[0].split()[0], "0")
        self.assertIn(str(row["bytes"]), line[0].split())
        self.assertIn(f"{a['bytes']} bytes", text)

    def plain_json(self, path):
        r = run(["inspect", path, "--json"])
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout)

    def test_pointer_only_animation_shows_its_time_range(self):
        path = CORPUS / "AnimationPointer" / "24_animation_pointer.gltf"
        g = R.Gltf(str(path))
        inputs = {s["input"] for s in g.animations[0]["samplers"]}
        times = np.concatenate([g.accessor(i)[:, 0] for i in inputs])
        r = run(["inspect", path, "--json", "--channels"])
        self.assertEqual(r.returncode, 0, r.stderr)
        a = json.loads(r.stdout)["animations"][0]
        self.assertEqual((a["channels"], a["passthrough_channels"]), (0, len(g.animations[0]["channels"])))
        self.assertEqual(a["start"], float(times.min()))
        self.assertEqual(a["end"], float(times.max()))
        self.assertEqual(a["duration"], float(times.max()))
        self.assertGreater(a["duration"], 10)
        rows = a["channel_list"]
        self.assertEqual(len(rows), len(g.animations[0]["channels"]))
        for ci, (row, ch) in enumerate(zip(rows, g.animations[0]["channels"])):
            s = g.animations[0]["samplers"][ch["sampler"]]
            t = g.accessor(s["input"])[:, 0]
            self.assertEqual(row["target"], ch["target"]["extensions"]["KHR_animation_pointer"]["pointer"])
            self.assertEqual((row["channel"], row["path"], row["passthrough"], row["node"]),
                             (ci, "pointer", True, None))
            self.assertEqual((row["keys"], row["start"], row["end"]), (t.size, float(t.min()), float(t.max())))
            self.assertEqual(row["bytes"], accessor_bytes(g.json, s["input"]) + accessor_bytes(g.json, s["output"]))
        text = run(["inspect", path]).stdout
        self.assertIn(f"{times.max():.4f} s (keys from {times.min():.4f}), 0 channels + "
                      f"{len(rows)} passed through", text)
        # validate checks the length of a pointer-only clip like any other
        f = TMP / "pointer_rules.yaml"
        f.write_text(f"max_duration_s: {math.floor(times.max()) - 1}\n")
        v = run(["validate", "--format", "json", "--rules", f, path])
        codes = [x["code"] for x in json.loads(v.stdout)["files"][0]["findings"]]
        self.assertEqual(codes.count("ANIMATION_TOO_LONG"), 1, v.stdout)
        f.write_text(f"max_duration_s: {a['duration']}\n")
        v = run(["validate", "--format", "json", "--rules", f, path])
        codes = [x["code"] for x in json.loads(v.stdout)["files"][0]["findings"]]
        self.assertNotIn("ANIMATION_TOO_LONG", codes)

    def test_animation_by_index_and_name(self):
        path = CORPUS / "InterpolationTest" / "interpolation_test.gltf"
        names = [a.get("name") for a in json.loads(path.read_text())["animations"]]
        self.assertGreater(len(names), 3)
        for which, index in ((str(2), 2), (names[3], 3)):
            r = run(["inspect", path, "--json", "--animation", which])
            self.assertEqual(r.returncode, 0, r.stderr)
            d = json.loads(r.stdout)
            self.assertEqual([(a["index"], a["name"]) for a in d["animations"]], [(index, names[index])])
            self.assertEqual(d["animation_count"], len(names))
            text = run(["inspect", path, "--animation", which]).stdout
            self.assertEqual(text.count("\nanimation "), 1, text)
            self.assertIn(f'animation {index} "{names[index]}"', text)
        r = run(["inspect", path, "--animation", "no such clip"])
        self.assertEqual(r.returncode, 1)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn("no animation no such clip", r.stderr)
        self.assertIn(f'"{names[0]}"', r.stderr)


def quat_z(deg):
    a = math.radians(deg) / 2
    return [0.0, 0.0, math.sin(a), math.cos(a)]


class WorldMatrix(unittest.TestCase):
    """root (scale (2, 1, -1), turned 30 deg about z) -> joint (turned 40 deg about z, moved)."""

    def test_world_matrix_under_non_uniform_negative_scale(self):
        doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
               "nodes": [{"name": "root", "scale": [2, 1, -1], "rotation": quat_z(30), "children": [1]},
                         {"name": "joint", "rotation": quat_z(40), "translation": [1, 0.5, 0.25]}],
               "skins": [{"joints": [0, 1]}]}
        times = struct.pack("<2f", 0, 1)
        rots = struct.pack("<8f", *quat_z(40), *quat_z(80))
        buf = times + rots
        doc["buffers"] = [{"byteLength": len(buf), "uri": bad.data_uri(buf)}]
        doc["bufferViews"] = [{"buffer": 0, "byteOffset": 0, "byteLength": 8},
                              {"buffer": 0, "byteOffset": 8, "byteLength": 32}]
        doc["accessors"] = [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR",
                             "min": [0], "max": [1]},
                            {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC4"}]
        doc["animations"] = [{"name": "turn", "samplers": [{"input": 0, "output": 1}],
                              "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}]
        path = TMP / "sheared.gltf"
        path.write_text(json.dumps(doc))
        r = run(["sample", path, "--times", "0,0.5", "--world-matrix"])
        self.assertEqual(r.returncode, 0, r.stderr)
        joint = json.loads(r.stdout)["animations"][0]["skins"][0]["joints"][1]

        def trs(t, q, s):
            m = np.eye(4)
            m[:3, :3] = R.quat_to_matrix(np.array(q)) @ np.diag(s)
            m[:3, 3] = t
            return m
        root = trs([0, 0, 0], quat_z(30), [2, 1, -1])
        for i, deg in enumerate((40, 60)):
            want = root @ trs([1, 0.5, 0.25], quat_z(deg), [1, 1, 1])
            got = np.array(joint["world_matrix"][i]).reshape(4, 4).T  # column-major
            # 1e-6: the animated keys are float32
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
            np.testing.assert_allclose(joint["world_position"][i], want[:3, 3], rtol=0, atol=1e-6)
            # world_rotation: the product of the local rotations (30 + deg about z) ...
            product = np.array(quat_z(30 + deg))
            self.assertLess(float(R.qangle(np.array(joint["world_rotation"][i]), product)), 1e-6)
            # ... which is not the rotation part of this world matrix (shear and a reflection)
            u, _, vt = np.linalg.svd(want[:3, :3])
            polar = u @ vt
            self.assertGreater(np.abs(polar - R.quat_to_matrix(product)).max(), 0.1)

    def test_world_matrix_is_opt_in(self):
        r = run(["sample", SOURCE_DIR / "fixtures" / "two_bone_arm.gltf", "--times", "0"])
        self.assertEqual(r.returncode, 0, r.stderr)
        joint = json.loads(r.stdout)["animations"][0]["skins"][0]["joints"][0]
        self.assertNotIn("world_matrix", joint)
        self.assertIn("world_rotation", joint)


class NoSkins(unittest.TestCase):
    def test_sample_warns_and_gives_the_animated_nodes(self):
        path = CORPUS / "BoxAnimated" / "box_animated.gltf"
        doc = json.loads(path.read_text())
        self.assertNotIn("skins", doc)
        targets = sorted({c["target"]["node"] for a in doc["animations"] for c in a["channels"]})
        r = run(["sample", path, "--times", "0,1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        warnings = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
        self.assertEqual(len(warnings), 1, r.stderr)
        self.assertIn("no skins", warnings[0])
        self.assertIn(str(path), warnings[0])
        out = json.loads(r.stdout)
        self.assertEqual([n["node"] for n in out["nodes"]], targets)
        self.assertEqual(len(out["animations"][0]["nodes"]), len(targets))
        self.assertEqual(len(out["animations"][0]["nodes"][0]["world_position"]), 2)


def main(argv):
    try:
        return harness.run_module(sys.modules[__name__], argv)
    finally:
        harness.remove_tmp(TMP)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
