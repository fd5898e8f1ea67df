#!/usr/bin/python3
"""Makes a second rig from a skinned character: the same rest pose, different joint axes.

    /usr/bin/python3 turn_joint_frames.py IN.gltf|IN.glb OUT.glb [--seed N] [--turns TURNS.json]

Every joint j of every skin gets a fixed pseudo-random turn T_j (a rotation of at least 20 deg
about a random axis, drawn from numpy's default_rng(seed); see below for scaled joints), and the rig is rewritten so that
nothing in the world moves:
  - the joint's rest rotation becomes R_j' = T_p^-1 R_j T_j (T_p: its parent's turn, identity
    when the parent is not a joint), its translation t_j' = T_p^-1 t_j; so its rest world
    transform is W_j' = W_j T_j: the same origin, axes turned by T_j;
  - every other child of a joint (a mesh node, an attachment) is compensated the same way with
    T = identity, so its world transform is unchanged;
  - inverse bind matrices IBM_j' = T_j^-1 IBM_j (T_j as a 4x4 rotation; a skin without IBMs gets
    them), so that the skinning matrices W_j' IBM_j' = W_j IBM_j, and the mesh is untouched;
  - the animations are dropped (they were written for the old axes); so are the extension names
    only animations used (KHR_animation_pointer).
A joint whose rest scale S is not uniform (even by float32 rounding, as in most corpus rigs)
turns by a half turn about its x, y or z axis instead (drawn the same way): only those keep
T^-1 S T a scale (S itself), so its rest pose stays exact. A joint or compensated child given as a `matrix` is
rewritten as translation / rotation / scale. The rest values are written to the JSON in float64;
the new IBMs are float32, as glTF requires.

The output is one .glb: every buffer of the input in its BIN chunk (the buffer views moved,
images embedded). --turns writes {"seed": N, "turns": {"NODE": [x, y, z, w], ...}} for
the tests (tests/cli/test_turned_rig.py). Reads glTF with tests/acceptance/gltf_reference.py.
"""

import argparse
import json
import math
import mimetypes
import os
import struct
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "acceptance"))
import gltf_reference as R  # noqa: E402

MIN_TURN_DEG = 20.0
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def random_turns(count, seed):
    """`count` pairs: a unit quaternion turning by at least MIN_TURN_DEG about a random axis, and
    a half turn about a random coordinate axis (for joints of non-uniform scale)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        if q[3] < 0:
            q = -q
        half = np.zeros(4)
        half[rng.integers(3)] = 1.0
        if 2.0 * math.degrees(math.acos(min(1.0, q[3]))) >= MIN_TURN_DEG:
            out.append((q, half))
    return out


def rotate(q, v):
    return R.quat_to_matrix(q) @ np.asarray(v, dtype=np.float64)


def pad(data, align, fill=b"\0"):
    return data + fill * ((-len(data)) % align)


class GlbBuilder:
    """The input's buffers merged into one BIN chunk, with room for new data."""

    def __init__(self, g):
        self.g = g
        self.doc = json.loads(json.dumps(g.json))  # a deep copy
        self.bin = bytearray()
        base = []
        for i in range(len(self.doc.get("buffers", []))):
            self.bin = bytearray(pad(bytes(self.bin), 16))
            base.append(len(self.bin))
            self.bin += g.buffer(i)
        for bv in self.doc.get("bufferViews", []):
            bv["byteOffset"] = bv.get("byteOffset", 0) + base[bv["buffer"]]
            bv["buffer"] = 0
        for img in self.doc.get("images", []):
            uri = img.get("uri")
            if uri is not None:  # into the BIN chunk: a GLB should hold no URIs, data: ones neither
                data = g.resource_bytes(uri)
                img["bufferView"] = self.add_view(data)
                guess = uri[5:].split(";")[0].split(",")[0] if uri.startswith("data:") else mimetypes.guess_type(uri)[0]
                img["mimeType"] = img.get("mimeType") or guess or "image/png"
                del img["uri"]

    def add_view(self, data):
        self.bin = bytearray(pad(bytes(self.bin), 16))
        self.doc.setdefault("bufferViews", []).append(
            {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)})
        self.bin += data
        return len(self.doc["bufferViews"]) - 1

    def add_mat4_accessor(self, matrices):
        data = np.asarray(matrices, dtype="<f4").transpose(0, 2, 1).tobytes()  # column-major
        view = self.add_view(data)
        self.doc.setdefault("accessors", []).append(
            {"bufferView": view, "componentType": 5126, "count": len(matrices), "type": "MAT4"})
        return len(self.doc["accessors"]) - 1

    def glb(self):
        self.doc["buffers"] = [{"byteLength": len(self.bin)}] if self.bin else []
        if not self.bin:
            self.doc.pop("buffers")
        text = pad(json.dumps(self.doc, separators=(",", ":")).encode("utf-8"), 4, b" ")
        body = pad(bytes(self.bin), 4)
        chunks = struct.pack("<II", len(text), R.GLB_CHUNK_JSON) + text
        if self.bin:
            chunks += struct.pack("<II", len(body), R.GLB_CHUNK_BIN) + body
        return struct.pack("<III", R.GLB_MAGIC, 2, 12 + len(chunks)) + chunks


def turn_rig(g, seed):
    """The turned rig's GLB bytes and {node: turn quaternion}."""
    b = GlbBuilder(g)
    nodes = b.doc.get("nodes", [])
    joints = sorted({j for s in g.skins for j in s["joints"]})
    turns = {}
    for j, (q, half) in zip(joints, random_turns(len(joints), seed)):
        turns[j] = q if np.ptp(g.rest_trs(j)[2]) == 0.0 else half

    # Every node that changes: the joints and the children of joints.
    changed = set(joints) | {c for j in joints for c in nodes[j].get("children", [])}
    for i in sorted(changed):
        t, q, s = g.rest_trs(i)
        tp = turns.get(g.parent.get(i), IDENTITY)
        ti = turns.get(i, IDENTITY)
        t2 = rotate(R.qconj(tp), t)
        q2 = R.qnormalize(R.qmul(R.qmul(R.qconj(tp), R.qnormalize(q)), ti))
        n = nodes[i]
        n.pop("matrix", None)
        n["translation"] = [float(x) for x in t2]
        n["rotation"] = [float(x) for x in q2]
        if np.any(s != 1.0):
            n["scale"] = [float(x) for x in s]
        else:
            n.pop("scale", None)

    for si, skin in enumerate(b.doc.get("skins", [])):
        if "inverseBindMatrices" in skin:
            ibm = g.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
        else:
            ibm = np.broadcast_to(np.eye(4), (len(skin["joints"]), 4, 4))
        new = []
        for j, m in zip(skin["joints"], ibm):
            inv = np.eye(4)
            inv[:3, :3] = R.quat_to_matrix(turns[j]).T
            new.append(inv @ m)
        skin["inverseBindMatrices"] = b.add_mat4_accessor(new)

    b.doc.pop("animations", None)
    for key in ("extensionsUsed", "extensionsRequired"):
        if key in b.doc:
            b.doc[key] = [e for e in b.doc[key] if e != "KHR_animation_pointer"]
            if not b.doc[key]:
                del b.doc[key]
    return b.glb(), turns


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--turns", help="write the turns as JSON to this file")
    a = ap.parse_args(argv)
    if os.path.abspath(a.input) == os.path.abspath(a.output):
        print("turn_joint_frames: the output would replace the input", file=sys.stderr)
        return 2
    g = R.Gltf(a.input)
    if not g.skins:
        print(f"turn_joint_frames: {a.input} has no skin", file=sys.stderr)
        return 1
    data, turns = turn_rig(g, a.seed)
    tmp = a.output + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, a.output)
    if a.turns:
        names = {}
        for j, q in turns.items():
            names[str(j)] = [float(x) for x in q]
        with open(a.turns, "w") as f:
            json.dump({"seed": a.seed, "turns": names}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
