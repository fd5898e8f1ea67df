#!/usr/bin/python3
"""Acceptance 2 of issue 12: export -> import reproduces every skinned corpus clip, and a
world_aligned clip transfers onto a second rig with the same rest pose but other joint axes.

For every animation A of every skinned corpus character IN (../shared/corpus, manifest.json;
UnassignedSkeleton, invalid on purpose, left out):
  1. for R in identity, rest, world_aligned:
       skelpipe twists export IN X.npz --reference R --animation A
       skelpipe twists import X.npz --skeleton IN --out Y.glb --name NAME
     Y holds IN's animations plus exactly one new one, NAME; the world position of every joint
     of IN's skin in NAME, at every time of X's `times`, equals IN's animation A at that time
     (both sampled by tests/acceptance/gltf_reference.py, not by skelpipe) to 1e-6 of the rig's
     height. X's `times` are the key times of the channels that move the skin's joints (or the
     clip's own keys when none does), computed here from the file. KHR_animation_pointer
     channels, an extension skelpipe does not implement, count on neither side (AnimationPointer's
     one clip has no other channel: it is no clip for skelpipe and is left out).
  2. IN' = tests/tools/turn_joint_frames.py IN (every joint's rest axes turned, children, IBMs
     compensated, animations dropped; checked by test_turned_rig.py); the world_aligned X of 1
     imported onto IN' gives every joint the world rotation of IN's A times its turn T_j (1e-6
     rad), and the same world joint positions as IN's A, to 1e-6 of rig height (animated
     non-root offsets included: Fox's hips, the float jitter of CMU's and PAB's joints).
Prints the worst error of each clip (the figures of the issue note).

Environment as the other Python tests (SKELPIPE_BIN, SKELPIPE_CORPUS_DIR, SKELPIPE_SOURCE_DIR).
`-k NAME` runs the tests whose name contains NAME (e.g. -k CesiumMan). Ends with
"N passed, M failed".
"""

import json
import os
import re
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

BIN = os.environ.get("SKELPIPE_BIN") or os.path.join(SOURCE_DIR, "build", "src", "skelpipe")
CORPUS = os.path.abspath(os.environ.get("SKELPIPE_CORPUS_DIR")
                         or os.path.join(SOURCE_DIR, "..", "shared", "corpus"))
TURN = os.path.join(SOURCE_DIR, "tests", "tools", "turn_joint_frames.py")
INVALID_ASSETS = {"UnassignedSkeleton"}
REFERENCES = ("identity", "rest", "world_aligned")
TOL = 1e-6  # of rig height
ROT_TOL = 1e-6  # rad, world rotations on the turned rig (float32 keys along a chain)
TMP = None
FIGURES = []


def skinned_clips():
    with open(os.path.join(CORPUS, "manifest.json")) as f:
        m = json.load(f)
    out = []
    for a in m["assets"]:
        path = os.path.join(CORPUS, a["name"], a["main_file"])
        if a["name"] in INVALID_ASSETS:
            continue
        g = R.Gltf(path)
        if g.skins:
            # An animation made only of KHR_animation_pointer channels has no keys for skelpipe,
            # which does not implement that extension (the export writes nothing, and says so).
            out += [(a["name"], path, i, anim.get("name", str(i))) for i, anim in enumerate(g.animations)
                    if g.key_times(i, "plain").size]
    return out


def skelpipe(*args):
    p = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        raise AssertionError(f"skelpipe {' '.join(map(str, args))} exited {p.returncode}:\n{p.stderr}")
    return p


def moving_key_times(g, anim, joints):
    """The key times of the channels that move a joint (its own or an ancestor's), or the clip's
    own key times when none does."""
    movers = set()
    for j in joints:
        movers.update(g.chain(j))
    inputs = {c.sampler["input"] for c in g.channels(anim, pointer=False)
              if c.node in movers and c.path in ("translation", "rotation", "scale")}
    if not inputs:
        return g.key_times(anim, "plain")
    return np.unique(np.concatenate([g.accessor(i)[:, 0] for i in sorted(inputs)]))


def imported(test, out_path, name, before):
    """The index of the one new animation `name` in out_path (after `before` others)."""
    h = R.Gltf(out_path)
    names = [a.get("name") for a in h.animations]
    test.assertEqual(len(names), before + 1, f"{out_path}: animations {names}")
    test.assertEqual(names.count(name), 1, f"{out_path}: animations {names}")
    return h, names.index(name)


def world_rotation_error(g, anim, h, new, times, joints, turns):
    """The largest angle (rad) between a joint's world rotation on the turned rig and the
    source's times the joint's turn T_j."""
    a = g.pose(anim, times, joints, pointer=False)
    b = h.pose(new, times, joints, pointer=False)
    return max(float(R.qangle(R.qmul(a[j]["world_rotation"], turns[j]), b[j]["world_rotation"]).max())
               for j in joints)


def world_positions(g, anim, times, joints):
    p = g.pose(anim, times, joints, pointer=False)
    return np.stack([p[j]["world_position"] for j in joints], axis=1)  # (F, J, 3)


class Roundtrip(unittest.TestCase):
    turned = {}
    turns = {}

    @classmethod
    def tearDownClass(cls):
        print("\n" + "\n".join(FIGURES), flush=True)

    def turned_rig(self, asset, path):
        if asset not in self.turned:
            out = os.path.join(TMP, f"{asset}_turned.glb")
            turns = out + ".turns.json"
            p = subprocess.run([sys.executable, TURN, path, out, "--turns", turns], capture_output=True, text=True,
                               timeout=300)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.turned[asset] = out
            with open(turns) as f:
                self.turns[asset] = {int(k): np.array(v) for k, v in json.load(f)["turns"].items()}
        return self.turned[asset]

    def check_clip(self, asset, path, anim, anim_name):
        g = R.Gltf(path)
        joints = g.skins[0]["joints"]
        height = g.skeleton_height(0)
        folder = harness.fresh_dir(TMP, f"{asset}_{anim}")
        worst = {}
        for ref in REFERENCES + ("turned",):
            with self.subTest(reference=ref):
                x = folder / f"{'world_aligned' if ref == 'turned' else ref}.npz"
                if ref != "turned":
                    skelpipe("twists", "export", path, x, "--reference", ref, "--animation", anim)
                with np.load(x, allow_pickle=False) as z:
                    times = np.array(z["times"], dtype=np.float64)
                    self.assertEqual(str(z["reference"]), "world_aligned" if ref == "turned" else ref)
                self.assertTrue(np.array_equal(times, moving_key_times(g, anim, joints)),
                                f"times {times[:5]}... are not the key times of the clip")
                skeleton = self.turned_rig(asset, path) if ref == "turned" else path
                y = folder / f"{ref}_imported.glb"
                name = f"roundtrip_{ref}"
                skelpipe("twists", "import", x, "--skeleton", skeleton, "--out", y, "--name", name)
                before = len(R.Gltf(skeleton).animations)
                h, new = imported(self, y, name, before)
                want = world_positions(g, anim, times, joints)
                got = world_positions(h, new, times, joints)
                err = np.linalg.norm(got - want, axis=-1) / height  # (F, J)
                f, j = np.unravel_index(int(np.argmax(err)), err.shape)
                worst[ref] = float(err[f, j])
                message = (f"joint {joints[j]} ({g.nodes[joints[j]].get('name')}) at t = {times[f]}: "
                           f"{got[f, j]} vs {want[f, j]} (rig height {height:.4g})")
                self.assertLessEqual(worst[ref], TOL, message)
                if ref == "turned":  # every joint's world rotation: the source's times its turn T_j
                    rot = world_rotation_error(g, anim, h, new, times, joints, self.turns[asset])
                    worst["turned rotations (rad)"] = rot
                    self.assertLessEqual(rot, ROT_TOL)
        FIGURES.append(f"{asset} / {anim_name}: {len(times)} keys x {len(joints)} joints, worst error of "
                       f"rig height: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))


def two_root_rig(path):
    """A skin of two joint chains under no common joint (root_a -> a1, root_b -> b1), animated:
    rotations on all four joints, translations on both roots; 5 keys. Written by hand (.gltf,
    buffer in a data URI)."""
    import base64
    t = np.arange(5, dtype=np.float32) * np.float32(0.25)
    def quats(axis, scale):
        ang = scale * np.sin(2.0 * t.astype(np.float64) + 0.3)
        axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
        return np.concatenate([np.sin(ang / 2)[:, None] * axis, np.cos(ang / 2)[:, None]], axis=1).astype(np.float32)
    rots = [quats([1, 0.2, 0], 0.6), quats([0, 1, 0.3], 0.8), quats([0.3, 0, 1], 0.5), quats([1, 1, 0], 0.7)]
    moves = [np.stack([0.2 * t, 1 + 0.1 * np.sin(3 * t), 0.05 * t], 1).astype(np.float32),
             np.stack([0.6 - 0.1 * t, 1.1 + 0.05 * t, 0.3 * np.cos(t)], 1).astype(np.float32)]
    blobs = [t] + rots + moves
    data, views, accessors = b"", [], []
    for b in blobs:
        views.append({"buffer": 0, "byteOffset": len(data), "byteLength": b.nbytes})
        acc = {"bufferView": len(views) - 1, "componentType": 5126, "count": len(b),
               "type": "SCALAR" if b.ndim == 1 else {3: "VEC3", 4: "VEC4"}[b.shape[1]]}
        if b.ndim == 1:
            acc.update(min=[float(b.min())], max=[float(b.max())])
        accessors.append(acc)
        data += b.tobytes()
    samplers = [{"input": 0, "output": 1 + i, "interpolation": "LINEAR"} for i in range(6)]
    targets = [(0, "rotation"), (1, "rotation"), (2, "rotation"), (3, "rotation"), (0, "translation"),
               (2, "translation")]
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 2]}],
        "nodes": [{"name": "root_a", "translation": [0, 1, 0], "children": [1]},
                  {"name": "a1", "translation": [0, 0.5, 0]},
                  {"name": "root_b", "translation": [0.5, 1, 0], "rotation": [0, 0.38268343, 0, 0.92387953],
                   "children": [3]},
                  {"name": "b1", "translation": [0.1, 0.4, 0]}],
        "skins": [{"joints": [0, 1, 2, 3]}],
        "animations": [{"name": "two", "samplers": samplers,
                        "channels": [{"sampler": i, "target": {"node": n, "path": pth}}
                                     for i, (n, pth) in enumerate(targets)]}],
        "buffers": [{"byteLength": len(data),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
        "bufferViews": views, "accessors": accessors,
    }
    with open(path, "w") as f:
        json.dump(doc, f)
    return path


class TwoRoots(unittest.TestCase):
    def test_up_z_round_trip_of_a_skin_with_two_roots(self):
        # Export turns every root for up z and writes each root's position into `offsets`; the
        # import turns every root back and gives root_b its translation from `offsets`.
        folder = harness.fresh_dir(TMP, "two_roots")
        rig = two_root_rig(str(folder / "two_roots.gltf"))
        g = R.Gltf(rig)
        joints = g.skins[0]["joints"]
        for ref in REFERENCES:
            with self.subTest(reference=ref):
                x = folder / f"{ref}.npz"
                skelpipe("twists", "export", rig, x, "--reference", ref, "--up", "z")
                with np.load(x, allow_pickle=False) as z:
                    self.assertEqual(str(z["up"]), "z")
                    self.assertEqual(z["parents"].tolist(), [-1, 0, -1, 2])
                    times = np.array(z["times"], dtype=np.float64)
                y = folder / f"{ref}.glb"
                skelpipe("twists", "import", x, "--skeleton", rig, "--out", y, "--name", "back")
                h, new = imported(self, y, "back", 1)
                pos = np.abs(world_positions(h, new, times, joints) - world_positions(g, 0, times, joints)).max()
                a = g.pose(0, times, joints, pointer=False)
                b = h.pose(new, times, joints, pointer=False)
                rot = max(float(R.qangle(a[j]["world_rotation"], b[j]["world_rotation"]).max()) for j in joints)
                print(f"  two roots, --up z, {ref}: worst world position error {pos:.2e} m, "
                      f"world rotation {rot:.2e} rad", flush=True)
                self.assertLessEqual(pos, TOL)
                self.assertLessEqual(rot, ROT_TOL)


def add_tests():
    try:
        clips = skinned_clips()
    except Exception as e:  # a missing corpus is a failure, not a skip
        def test_corpus(self, e=e):
            self.fail(f"corpus not readable in {CORPUS}: {e}")
        Roundtrip.test_corpus = test_corpus
        return
    for asset, path, anim, anim_name in clips:
        def test(self, asset=asset, path=path, anim=anim, anim_name=anim_name):
            self.check_clip(asset, path, anim, anim_name)
        setattr(Roundtrip, f"test_{asset}_{anim}_{re.sub(r'[^A-Za-z0-9]', '_', anim_name)}", test)


add_tests()


def main():
    if not os.access(BIN, os.X_OK):
        print(f"SKELPIPE_BIN must name the skelpipe executable (got {BIN!r})", file=sys.stderr)
        return 2
    return harness.run_module_in_tmp(sys.modules[__name__], sys.argv, "skelpipe_twists_rt_")


if __name__ == "__main__":
    sys.exit(main())
